<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>esc_sim_bridge</name>
  <version>0.1.0</version>
  <description>PyBullet bridge standing in for the robot: RGB-D camera, odometry, clock, cmd_vel.</description>
  <maintainer email="esc-ros@example.org">esc-ros developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>esc_interfaces</exec_depend>
  <!-- The ROS-free core (python package "esc", distribution "esc-ros") is pip-installed from
       the workspace root: see README.md. -->

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
