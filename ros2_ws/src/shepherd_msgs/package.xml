<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>shepherd_msgs</name>
  <version>0.1.0</version>
  <description>
    Messages of the shepherd stack (decentralized shepherding of non-cohesive swarms):
    one atomic swarm-state snapshot per simulation step, the obstacle set and the episode status.
    Per-agent data are flat float64[] arrays (fast to decode); frame "world", goal at the origin,
    lengths in the paper's arbitrary units (a.u.), times in seconds of simulation time.
  </description>
  <maintainer email="shepherd@example.com">shepherd maintainers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>std_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>

  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
