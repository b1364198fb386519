"""Hide ROS from Python: ``PYTHONPATH=test/no_ros`` makes every ROS import fail.

``make test`` runs the core tests (``-m "not ros"``) this way, in pytest and in every Python
process a test starts, so they are shown to need nothing of ROS: no rclpy, no message
packages, no ``esc.ros``.
"""

from __future__ import annotations

import importlib.abc
import sys

ROS_TOP = {
    "rclpy", "rcl_interfaces", "builtin_interfaces", "std_msgs", "std_srvs", "sensor_msgs",
    "nav_msgs", "geometry_msgs", "visualization_msgs", "vision_msgs", "rosgraph_msgs",
    "action_msgs", "unique_identifier_msgs", "service_msgs", "type_description_interfaces",
    "tf2_ros", "tf2_ros_py", "tf2_msgs", "tf2_py", "esc_interfaces", "launch", "launch_ros",
    "ros2cli", "rpyutils", "ament_index_python",
}


class _NoRos(importlib.abc.MetaPathFinder):
    def find_spec(self, name: str, path: object = None, target: object = None) -> None:
        top = name.split(".")[0]
        if top in ROS_TOP or top.startswith("rosidl") or name == "esc.ros" \
                or name.startswith("esc.ros."):
            raise ModuleNotFoundError(f"No module named {name!r} (ROS hidden by test/no_ros)",
                                      name=name)
        return None


sys.meta_path.insert(0, _NoRos())
