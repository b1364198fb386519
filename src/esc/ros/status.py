"""One call that logs a line and publishes it on ``/esc/status``."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any, TypeVar

from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from esc.decode import ConversionError
from esc.goals import GoalError, GoalState
from esc.ros.qos import pub_qos
from esc.stats import LineLimiter, NodeStats, StatsSnapshot, safe_line
from esc_interfaces.msg import Status

STATS_PERIOD_S = 5.0  # wall time between two statistics lines of a node
LINE_PERIOD_S = 5.0  # wall time: one WARN/ERROR line of a kind per period

T = TypeVar("T")


class StatusReporter:
    """Publishes :class:`esc_interfaces.msg.Status` and mirrors it to the node's log.

    WARN and ERROR lines are rate-limited per kind (:class:`esc.stats.LineLimiter`: one line
    per kind every 5 s, then a count of the ones held back), so a flood of bad input cannot
    flood the log, the topic or a recording; repeated identical lines are logged once.
    :attr:`stats` collects the node's rate, latency and drops; :meth:`start_stats` publishes
    them periodically.
    """

    def __init__(self, node: Node) -> None:
        self._node = node
        self._pub = node.create_publisher(Status, "/esc/status", pub_qos("/esc/status"))
        self._last: tuple[int, str, str] | None = None
        self._limiter = LineLimiter(LINE_PERIOD_S)
        self.phase = "starting"
        self.stats = NodeStats()
        self._stale: Callable[[], tuple[str, ...]] = tuple
        self.last_snapshot: StatsSnapshot | None = None

    def start_stats(self, stale: Callable[[], tuple[str, ...]] | None = None,
                    period_s: float = STATS_PERIOD_S) -> None:
        """Publish :attr:`stats` every ``period_s`` of wall time (a steady timer: it runs
        while a simulated clock stands still) and log it as one line.

        :param stale: returns the node's inputs that are stale now (topic names).
        """
        if stale is not None:
            self._stale = stale
        self._node.create_timer(period_s, self.publish_stats,
                                clock=Clock(clock_type=ClockType.STEADY_TIME))

    def publish_stats(self) -> None:
        """Publish and log the statistics of the period that ends now."""
        snap = self.stats.snapshot(time.monotonic(), self._stale())
        self.last_snapshot = snap
        msg = self._message(Status.WARN if snap.stale else Status.OK, f"stats: {snap.line()}")
        msg.stats = True
        msg.rate_hz = float(snap.rate_hz)
        msg.latency_ms_p50 = float(snap.latency_ms_p50)
        msg.latency_ms_p95 = float(snap.latency_ms_p95)
        msg.processed = min(int(snap.processed), 2**32 - 1)
        msg.drop_reasons = list(snap.drops)
        msg.drop_counts = [min(int(v), 2**32 - 1) for v in snap.drops.values()]
        msg.stale_inputs = list(snap.stale)
        self._pub.publish(msg)
        self._node.get_logger().info(f"[{self.phase}] stats: {snap.line()}")

    def _message(self, level: int, message: str) -> Status:
        msg = Status()
        msg.header.stamp = self._node.get_clock().now().to_msg()
        msg.node = self._node.get_fully_qualified_name()
        msg.level = level
        msg.phase = self.phase
        msg.message = message
        return msg

    def report(self, level: int, message: str, phase: str | None = None) -> None:
        """Publish a status line.

        :param level: ``Status.OK``, ``Status.WARN`` or ``Status.ERROR``.
        :param message: one line for humans; never a secret.
        :param phase: new phase, or None to keep the current one.
        """
        if phase is not None:
            self.phase = phase
        message = safe_line(message)
        if level != Status.OK:
            allowed = self._limiter.allow(message, time.monotonic())
            if allowed is None:
                self.stats.drop("status_lines_held")
                return
            message = allowed
        self._pub.publish(self._message(level, message))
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

    def decode(self, convert: Callable[[Any], T], msg: Any, what: str,
               drop: str | None = "bad_input") -> T | None:
        """``convert(msg)``, or None after an ERROR line ``"{what}: {why}"`` (and a drop
        counted under ``drop``, unless None) when the message fails its checks
        (:class:`esc.decode.ConversionError`): bad input is logged and the node goes on."""
        try:
            return convert(msg)
        except ConversionError as exc:
            if drop is not None:
                self.stats.drop(drop)
            self.error(f"{what}: {exc}")
            return None

    def offer_goal(self, state: GoalState, text: str, refused: str = "") -> str | None:
        """Offer a ``/esc/goal`` message's ``text`` to a node's goal rule
        (:meth:`esc.goals.GoalState.offer`): the goal when a new search starts, None when
        nothing changes (the running goal again) or the goal is refused, which is said as an
        ERROR line ``"ignored goal: {why}{refused}"`` (``refused``: what the node keeps, e.g.
        ``"; the maps stay"``)."""
        try:
            update = state.offer(text)
        except GoalError as exc:
            self.error(f"ignored goal: {exc}{refused}")
            return None
        return update.goal if update.new else None
