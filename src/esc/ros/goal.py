"""A tiny node that latches the goal on ``/esc/goal`` and watches ``/esc/status``."""

from __future__ import annotations

import threading
from collections.abc import Callable

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from std_msgs.msg import String

from esc.ros.qos import pub_qos, sub_qos
from esc_interfaces.msg import Status


class GoalPublisher:
    """Publishes the goal (transient local) and collects status lines, on its own thread.

    :param goal: object name; published once, latched for late subscribers.
    :param on_status: called with every ``Status`` message (from the spin thread).
    """

    def __init__(self, goal: str, on_status: Callable[[Status], None] | None = None) -> None:
        self.context = Context()
        rclpy.init(context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        self.node = Node("esc_launch", context=self.context)
        self._pub = self.node.create_publisher(String, "/esc/goal", pub_qos("/esc/goal"))
        self.last_status: dict[str, Status] = {}

        def on_msg(msg: Status) -> None:
            self.last_status[msg.node] = msg
            if on_status is not None:
                on_status(msg)

        self.node.create_subscription(Status, "/esc/status", on_msg, sub_qos("/esc/status"))
        self._executor = SingleThreadedExecutor(context=self.context)
        self._executor.add_node(self.node)
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()
        if goal:
            self._pub.publish(String(data=goal))

    def _spin(self) -> None:
        while self.context.ok():
            try:
                self._executor.spin_once(timeout_sec=0.1)
            except Exception:
                break

    def close(self) -> None:
        """Stop spinning and shut the context down."""
        self.context.try_shutdown()
        self._thread.join(timeout=2.0)
        self._executor.shutdown()
        self.node.destroy_node()
