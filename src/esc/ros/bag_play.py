"""``esc bag play``: republish a bag with its original timing and a ``/clock``.

Messages go out as the recorded CDR bytes, on publishers that offer the QoS the original
publishers offered (so latched topics are latched again). ``/clock`` carries the recorded
receive time of each message, so nodes with ``use_sim_time`` replay deterministically.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from pathlib import Path

import rclpy
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rosbags.interfaces import Qos, QosDurability, QosReliability
from rosgraph_msgs.msg import Clock

from esc.bag import BagError, BagReader
from esc.launch import StopRequested
from esc.ros.convert import ns_to_time
from esc.ros.msgtypes import UnknownTypeError, message_class
from esc.ros.qos import pub_qos


def _profile(offered: list[Qos]) -> QoSProfile:
    q = offered[0] if offered else None
    reliable = q is None or q.reliability != QosReliability.BEST_EFFORT
    latched = q is not None and q.durability == QosDurability.TRANSIENT_LOCAL
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=max(10, q.depth if q is not None else 10),
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


def play(path: Path, topics: Sequence[str] | None = None, rate: float = 1.0,
         loop: bool = False, clock: bool = True, delay_s: float = 1.0,
         wait_for_subscribers: bool = False, ack_timeout_s: float = 5.0,
         log: Callable[[str], None] = print) -> dict[str, int]:
    """Replay a bag until its end (or forever with ``loop``) or SIGINT/SIGTERM.

    :param rate: time scale, 2.0 plays twice as fast.
    :param delay_s: wait after creating the publishers, so subscribers can match, s.
    :param wait_for_subscribers: start as soon as every played topic has a matched subscriber
        (``delay_s`` is then the longest wait; the topics still without one are named).
    :param ack_timeout_s: at the end, how long to wait for every reliable subscriber to
        acknowledge every message (rosbag2's ``--wait-for-all-acked``), s.
    :return: messages published per topic.
    :raises BagError: not a readable bag, an unknown topic selection or message type.
    """
    if not rate > 0:
        raise BagError(f"rate must be > 0, got {rate}")
    reader = BagReader(path)
    available = reader.topics
    selected = list(topics) if topics else list(available)
    missing = [t for t in selected if t not in available]
    if missing:
        reader.close()
        raise BagError(f"topic(s) {', '.join(missing)} not in the bag; it has "
                       f"{', '.join(sorted(available))}")
    if clock and "/clock" in selected:
        selected.remove("/clock")  # regenerated from the message times
    stop = StopRequested().__enter__()  # see bag_record: our flag, not rclpy's handler
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = Node("esc_bag_player")
    counts = {t: 0 for t in selected}
    try:
        try:
            pubs = {t: node.create_publisher(message_class(available[t]), t,
                                             _profile(reader.offered_qos(t)))
                    for t in selected}
        except UnknownTypeError as exc:
            raise BagError(str(exc)) from None
        clock_pub = node.create_publisher(Clock, "/clock", pub_qos("/clock")) if clock else None
        end_delay = time.monotonic() + delay_s
        while time.monotonic() < end_delay and not stop:
            if wait_for_subscribers and all(p.get_subscription_count() > 0
                                            for p in pubs.values()):
                break
            time.sleep(0.02)
        if wait_for_subscribers:
            alone = [t for t, p in pubs.items() if p.get_subscription_count() == 0]
            if alone:
                log(f"no subscriber after {delay_s:g} s on {', '.join(alone)}; playing anyway")
        while True:
            t0_bag: int | None = None
            t0_wall = time.monotonic()
            for m in reader.messages(selected):
                if t0_bag is None:
                    t0_bag = m.timestamp_ns
                due = t0_wall + (m.timestamp_ns - t0_bag) / 1e9 / rate
                while (wait := due - time.monotonic()) > 0 and not stop:
                    rclpy.spin_once(node, timeout_sec=min(wait, 0.05))
                if stop:
                    return counts
                if clock_pub is not None:
                    clock_pub.publish(Clock(clock=ns_to_time(m.timestamp_ns)))
                pubs[m.topic].publish(m.data)
                counts[m.topic] += 1
            if not loop or stop:
                break
            log("looping")
        # Every reliable reader has every message before the publishers go away.
        deadline = time.monotonic() + ack_timeout_s
        for name, pub in pubs.items():
            left = max(0.0, deadline - time.monotonic())
            if not pub.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9))):
                log(f"{name}: not every subscriber acknowledged within {ack_timeout_s:g} s")
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        reader.close()
        node.destroy_node()
        rclpy.try_shutdown()
        stop.__exit__()
    return counts
