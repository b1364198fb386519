"""A tiny node that latches the goal on ``/esc/goal``, watches ``/esc/status`` and, for a
simulated episode, takes the STOP to the simulator and collects ``/sim/episode_metrics``."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from std_msgs.msg import String

from esc.ros.qos import pub_qos, sub_qos
from esc_interfaces.msg import EpisodeMetrics, Status


class GoalPublisher:
    """Publishes the goal (transient local) and collects status lines, on its own thread.

    :param goal: object name; published once, latched for late subscribers.
    :param on_status: called with every ``Status`` message (from the spin thread).
    :param wait_for: publish only once this many subscribers of ``/esc/goal`` are matched
        (plus ``settle_s`` for the rest of the graph to match), so a fast lockstep run does not
        start before the nodes and the recorder see each other; at most ``timeout_s``.
    :param held: publish nothing until :meth:`release` (the managed nodes are still being
        brought up); ``timeout_s`` counts from then.
    """

    def __init__(self, goal: str, on_status: Callable[[Status], None] | None = None,
                 wait_for: int = 0, settle_s: float = 2.0, timeout_s: float = 30.0,
                 held: bool = False) -> None:
        self.context = Context()
        rclpy.init(context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        self.node = Node("esc_launch", context=self.context)
        self._pub = self.node.create_publisher(String, "/esc/goal", pub_qos("/esc/goal"))
        self.last_status: dict[str, Status] = {}

        self.stats: dict[str, list[Status]] = {}  # the statistics lines of each node

        def on_msg(msg: Status) -> None:
            if msg.stats:
                self.stats.setdefault(msg.node, []).append(msg)
                if msg.node in self.last_status:
                    return  # a node's last status stays its last event line
            self.last_status[msg.node] = msg
            if on_status is not None:
                on_status(msg)

        self.node.create_subscription(Status, "/esc/status", on_msg, sub_qos("/esc/status"))
        self.metrics: list[EpisodeMetrics] = []
        self.node.create_subscription(EpisodeMetrics, "/sim/episode_metrics",
                                      self.metrics.append, sub_qos("/sim/episode_metrics"))
        from std_srvs.srv import Trigger

        self._trigger = Trigger
        self._stop = self.node.create_client(Trigger, "/sim/stop")
        self._executor = SingleThreadedExecutor(context=self.context)
        self._executor.add_node(self.node)
        self._goal, self._wait_for = goal, wait_for
        self._settle_s, self._timeout_s = settle_s, timeout_s
        self._deadline = time.monotonic() + timeout_s
        self._released = threading.Event()
        if not held:
            self._released.set()
        self._ready_at: float | None = None
        self.published = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def release(self) -> None:
        """Start publishing (the goal of a ``held`` publisher)."""
        self._deadline = time.monotonic() + self._timeout_s
        self._released.set()

    def _maybe_publish(self) -> None:
        if self.published.is_set() or not self._goal or not self._released.is_set():
            return
        now = time.monotonic()
        if self._ready_at is None and (self._pub.get_subscription_count() >= self._wait_for
                                       or now > self._deadline):
            self._ready_at = now + (self._settle_s if self._wait_for else 0.0)
        if self._ready_at is not None and now >= self._ready_at:
            self._pub.publish(String(data=self._goal))
            self.published.set()

    def _spin(self) -> None:
        while self.context.ok():
            try:
                self._maybe_publish()
                self._executor.spin_once(timeout_sec=0.1)
            except Exception:  # the context was shut down under us: stop spinning
                break

    def stop_episode(self, timeout_s: float = 10.0) -> bool:
        """Call ``/sim/stop`` (the agent's STOP action in the benchmark) and wait for the
        episode's metrics; True when they came."""
        if self.metrics:
            return True
        if not self._stop.wait_for_service(timeout_sec=min(timeout_s, 5.0)):
            return False
        self._stop.call_async(self._trigger.Request())
        end = time.monotonic() + timeout_s
        while not self.metrics and time.monotonic() < end:
            time.sleep(0.05)
        return bool(self.metrics)

    def close(self) -> None:
        """Stop spinning and shut the context down."""
        self.context.try_shutdown()
        self._thread.join(timeout=2.0)
        self._executor.shutdown()
        self.node.destroy_node()

