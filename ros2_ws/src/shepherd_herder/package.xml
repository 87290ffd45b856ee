<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>shepherd_herder</name>
  <version>0.1.0</version>
  <description>
    Herder side of the shepherd stack: one decentralized herder per node, each driven by the
    deep-RL policy from its local observation of the swarm state, and the policy training code.
  </description>
  <maintainer email="shepherd@example.com">shepherd maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>shepherd_msgs</exec_depend>
  <exec_depend>shepherd_sim</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- PyTorch (pinned torch==2.13.0, CPU build) comes from requirements.txt in the venv. -->
  <exec_depend>python3-torch</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
