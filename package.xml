<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>fws_planner</name>
  <version>0.2.0</version>
  <description>Force-Workspace (FW) motion planning for multi-limb robots that must push hard
    on their surroundings: constraint maps over the stance's configuration space, margin
    d*, margin-weighted paths, multi-stance gaits and design sweeps.</description>
  <maintainer email="fws-planner@example.invalid">fws_planner developers</maintainer>
  <license>Apache-2.0</license>

  <!-- ROS 2 client library and interfaces (the ROS layer and msg_adapters) -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>

  <!-- The library and the CLI. clarabel (reference LP), dask/distributed (fws sweep
       executor dask) and ompl's Python bindings (benchmark baseline) have no rosdep key:
       pip-install them where needed (README, "Dependencies"). -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-networkx</exec_depend>
  <exec_depend>python3-shapely</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-pytest-timeout</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-psutil</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
