<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>vib_smoother_ros</name>
  <version>0.2.0</version>
  <description>Swing-free velocity commands for cranes, slung loads and flexible links: causal input
    shapers and command smoothers (Huang 2023) retuned live from the cable length, target moves
    and soft limits, simulated plants and MCAP bag replay.</description>
  <maintainer email="maintainers@vib-smoother.invalid">vib_smoother_ros maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-numba</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-pytest-xdist</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-websockets</test_depend>
  <test_depend>mcap-ros2-support</test_depend>

  <!-- Optional, pip only (no rosdep key): foxglove-sdk for `vib-smoother view`, dask[distributed]
       for `vib-smoother sweep -\-dask`; setup.py extras "view" and "sweep", README "Optional". -->

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
