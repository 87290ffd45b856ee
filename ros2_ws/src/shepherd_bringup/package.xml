<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>shepherd_bringup</name>
  <version>0.2.0</version>
  <description>Launcher of the main job (world, herders, recorder over ROS 2) and the ROS/evaluator agreement check.</description>
  <maintainer email="shepherd@example.com">shepherd maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>shepherd_msgs</exec_depend>
  <exec_depend>shepherd_sim</exec_depend>
  <exec_depend>shepherd_herder</exec_depend>
  <exec_depend>shepherd_bag</exec_depend>
  <exec_depend>shepherd_core</exec_depend>
  <exec_depend>python3-domain-coordinator</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
