<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>shepherd_core</name>
  <version>0.2.0</version>
  <description>
    ROS-free core of shepherd: parameters, obstacle geometry, dynamics, scenarios, metrics,
    decentralized target selection, the closed-loop runner, controllers (TorchScript policy,
    vortex), the Gymnasium env, PPO training and the batch evaluation tools. No rclpy import.
  </description>
  <maintainer email="shepherd@example.com">shepherd maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <!-- PyTorch (pinned torch==2.13.0, CPU build), Gymnasium and PettingZoo come from requirements.txt. -->
  <exec_depend>python3-torch</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-gymnasium-pip</exec_depend>
  <exec_depend>python3-pettingzoo-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
