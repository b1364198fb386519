"""esc-ros core: ESC zero-shot object navigation (Zhou et al., ICML 2023) without ROS.

Everything under ``esc`` except :mod:`esc.ros` is ROS-free: it takes numpy arrays and
dataclasses and can be imported and tested without rclpy. :mod:`esc.ros` holds the small
amount of rclpy glue the node packages (``esc_perception``, ``esc_mapping``, ...) share.
"""

__version__ = "0.1.0"
