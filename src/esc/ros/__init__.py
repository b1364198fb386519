"""rclpy glue shared by the esc node packages: QoS, parameters, conversions, node main.

This is the only part of :mod:`esc` that imports rclpy.
"""
