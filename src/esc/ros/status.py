"""One call that logs a line and publishes it on ``/esc/status``."""

from __future__ import annotations

from rclpy.node import Node

from esc.ros.qos import pub_qos
from esc_interfaces.msg import Status


class StatusReporter:
    """Publishes :class:`esc_interfaces.msg.Status` and mirrors it to the node's log.

    Repeated identical lines are logged once (the topic still gets every one), so a node that
    reports the same error every frame does not flood the console.
    """

    def __init__(self, node: Node) -> None:
        self._node = node
        self._pub = node.create_publisher(Status, "/esc/status", pub_qos("/esc/status"))
        self._last: tuple[int, str, str] | None = None
        self.phase = "starting"

    def report(self, level: int, message: str, phase: str | None = None) -> None:
        """Publish a status line.

        :param level: ``Status.OK``, ``Status.WARN`` or ``Status.ERROR``.
        :param message: one line for humans; never a secret.
        :param phase: new phase, or None to keep the current one.
        """
        if phase is not None:
            self.phase = phase
        msg = Status()
        msg.header.stamp = self._node.get_clock().now().to_msg()
        msg.node = self._node.get_fully_qualified_name()
        msg.level = level
        msg.phase = self.phase
        msg.message = message
        self._pub.publish(msg)
        key = (level, self.phase, message)
        if key != self._last:
            self._last = key
            # rclpy fixes a call site's severity on first use: one call site per level.
            logger, line = self._node.get_logger(), f"[{self.phase}] {message}"
            if level == Status.OK:
                logger.info(line)
            elif level == Status.WARN:
                logger.warning(line)
            else:
                logger.error(line)

    def ok(self, message: str, phase: str | None = None) -> None:
        """Publish an OK line."""
        self.report(Status.OK, message, phase)

    def warn(self, message: str, phase: str | None = None) -> None:
        """Publish a WARN line."""
        self.report(Status.WARN, message, phase)

    def error(self, message: str, phase: str | None = None) -> None:
        """Publish an ERROR line."""
        self.report(Status.ERROR, message, phase)
