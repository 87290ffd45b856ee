<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>shepherd_herder</name>
  <version>0.2.0</version>
  <description>One decentralized herder per node: selects its target from the swarm state and drives it with the trained TorchScript policy (or the vortex heuristic) from shepherd_core.</description>
  <maintainer email="shepherd@example.com">shepherd maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>shepherd_msgs</exec_depend>
  <exec_depend>shepherd_sim</exec_depend>
  <exec_depend>shepherd_core</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-torch</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-llvmlite</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
