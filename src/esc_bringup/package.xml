<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>esc_bringup</name>
  <version>0.1.0</version>
  <description>Parameter files, the FastDDS profile and the node graph of esc-ros.</description>
  <maintainer email="esc-ros@example.org">esc-ros developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>esc_sim_bridge</exec_depend>
  <exec_depend>esc_perception</exec_depend>
  <exec_depend>esc_mapping</exec_depend>
  <exec_depend>esc_reasoning</exec_depend>
  <exec_depend>esc_planner</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>esc_interfaces</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
