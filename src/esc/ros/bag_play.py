"""``esc bag play``: republish a bag with its original timing and a ``/clock``.

Messages go out as the recorded CDR bytes, on publishers that offer the QoS the original
publishers offered (so latched topics are latched again). ``/clock`` carries the recorded
receive time of each message, so nodes with ``use_sim_time`` replay deterministically.

**Paced** (``pace_by``, ``esc bag play --pace-by /esc/action``): a bag of a lockstep run holds
the graph's answers (the planner's commands) between the observations they answered. The
player then plays in lockstep with the graph it feeds: a message recorded after the bag's
n-th answer goes out only once the graph has published n answers of its own on that topic.
A graph that gives no answer within ``pace_timeout_s`` (its search ended sooner, a node died)
is said once, and the rest of the bag plays open-loop at its recorded timing. An open-loop
replay loses frames whenever a node is slower than the bag for a while (a subscriber's queue
overflows, a join's buffer evicts), and then answers another frame than the run did; a paced
one does not, on any machine load.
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


def _answer_profile(offered: list[Qos]) -> QoSProfile:
    """What the player reads the graph's answers with: reliable unless they were recorded best
    effort, volatile (it matches a latched publisher too, and wants no old answer)."""
    profile = _profile(offered)
    profile.durability = DurabilityPolicy.VOLATILE
    return profile


def _await(node: Node, done: Callable[[], bool], timeout_s: float,
           stop: StopRequested) -> bool:
    """Spin ``node`` until ``done()`` (True), ``timeout_s`` passed or a stop came (False)."""
    deadline = time.monotonic() + timeout_s
    while not done():
        left = deadline - time.monotonic()
        if left <= 0 or stop:
            return False
        rclpy.spin_once(node, timeout_sec=min(left, 0.05))
    return True


def play(path: Path, topics: Sequence[str] | None = None, rate: float = 1.0,
         loop: bool = False, clock: bool = True, delay_s: float = 1.0,
         wait_for_subscribers: bool = False, ack_timeout_s: float = 5.0,
         log: Callable[[str], None] = print, pace_by: str | None = None,
         pace_timeout_s: float = 60.0) -> dict[str, int]:
    """Replay a bag until its end (or forever with ``loop``) or SIGINT/SIGTERM.

    :param rate: time scale, 2.0 plays twice as fast.
    :param delay_s: wait after creating the publishers, so subscribers can match, s.
    :param wait_for_subscribers: start as soon as every played topic has a matched subscriber
        (``delay_s`` is then the longest wait; the topics still without one are named).
    :param ack_timeout_s: at the end, how long to wait for every reliable subscriber to
        acknowledge every message (rosbag2's ``--wait-for-all-acked``), s.
    :param pace_by: a topic of the bag that is not played (the graph's answers): play in
        lockstep with the graph's own messages on it (module docstring).
    :param pace_timeout_s: paced: the longest wait for one answer, s (then the player says so
        and plays the rest open-loop).
    :return: messages published per topic.
    :raises BagError: not a readable bag, an unknown topic selection or message type, a
        ``pace_by`` topic that is played or not in the bag.
    """
    if not rate > 0:
        raise BagError(f"rate must be > 0, got {rate}")
    if not pace_timeout_s > 0:
        raise BagError(f"the pace time-out must be > 0 s, got {pace_timeout_s}")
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
    if pace_by is not None and (pace_by not in available or pace_by in selected):
        reader.close()
        why = "is not in the bag" if pace_by not in available else (
            "is played: pace by a topic the graph answers on, and leave it out of --topics")
        raise BagError(f"cannot pace by {pace_by}: it {why}")
    # Paced: the bag times of the recorded answers (each one a gate).
    gates = [m.timestamp_ns for m in reader.messages([pace_by])] if pace_by else []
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
        answers = [0]  # the graph's messages on pace_by so far
        answer_sub = None if pace_by is None else node.create_subscription(
            message_class(available[pace_by]), pace_by,
            lambda _msg: answers.__setitem__(0, answers[0] + 1),
            _answer_profile(reader.offered_qos(pace_by)), raw=True)
        unpaced_at: int | None = None  # paced: the answer not given in time (then open loop)
        end_delay = time.monotonic() + delay_s
        while time.monotonic() < end_delay and not stop:
            if wait_for_subscribers and all(p.get_subscription_count() > 0
                                            for p in pubs.values()) and (
                    answer_sub is None or answer_sub.get_publisher_count() > 0):
                break
            time.sleep(0.02)
        if wait_for_subscribers:
            alone = [t for t, p in pubs.items() if p.get_subscription_count() == 0]
            if alone:
                log(f"no subscriber after {delay_s:g} s on {', '.join(alone)}; playing anyway")
            if answer_sub is not None and answer_sub.get_publisher_count() == 0:
                log(f"no publisher after {delay_s:g} s on {pace_by}; playing anyway")
        while True:
            t0_bag: int | None = None
            t0_wall = time.monotonic()
            gate, base = 0, answers[0]  # the next gate; answers before this pass
            for m in reader.messages(selected):
                if t0_bag is None:
                    t0_bag = m.timestamp_ns
                waited = False
                while (unpaced_at is None and gate < len(gates) and gates[gate] < m.timestamp_ns
                       and not stop):
                    waited = True
                    if not _await(node, lambda n=base + gate + 1: answers[0] >= n,
                                  pace_timeout_s, stop) and not stop:
                        # A graph that stopped answering (its search ended sooner than the
                        # recorded one, a node died): one time-out, not one per message.
                        unpaced_at = gate + 1
                        log(f"no answer {unpaced_at} of {len(gates)} on {pace_by} within "
                            f"{pace_timeout_s:g} s; the rest plays at the bag's timing")
                    gate += 1
                due = t0_wall + (m.timestamp_ns - t0_bag) / 1e9 / rate
                if waited and (lag := time.monotonic() - due) > 0:
                    t0_wall += lag  # the recorded spacing goes on from the answer
                    due += lag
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
        if pace_by is not None and not stop:
            log(f"paced by {pace_by}: {answers[0]} answers to {len(gates)} recorded"
                + (f"; open loop from answer {unpaced_at} on (none within "
                   f"{pace_timeout_s:g} s)" if unpaced_at is not None else ""))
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
