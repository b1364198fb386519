"""``esc bag record``: subscribe to topics with their real types and write an MCAP bag.

Messages are taken as serialised CDR (``raw=True``) and written as they arrived, byte for
byte, stamped with their receive time. Graph topics (:mod:`esc.topics`) are subscribed at once,
reliable and with the durability their publishers offer; other topics are subscribed when
their first publisher is discovered, with QoS adapted to what the publishers offer.
"""

from __future__ import annotations

import shutil
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import rclpy
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions

from esc.bag import BagError, BagWriter
from esc.bag.io import to_bag_qos
from esc.launch import StopRequested
from esc.ros.msgtypes import UnknownTypeError, message_class
from esc.ros.qos import profile
from esc.topics import TOPICS, Durability, QosSpec, Reliability, topic, type_installed

# Reader history: deep enough that a burst of images is not overwritten before it is written.
READER_DEPTH = 200


def _spec_from_profile(p: QoSProfile) -> QosSpec:
    return QosSpec(
        Reliability.RELIABLE if p.reliability == ReliabilityPolicy.RELIABLE
        else Reliability.BEST_EFFORT,
        Durability.TRANSIENT_LOCAL if p.durability == DurabilityPolicy.TRANSIENT_LOCAL
        else Durability.VOLATILE,
        max(1, int(p.depth)),
    )


class Recorder(Node):
    """Records topics into a :class:`esc.bag.BagWriter`.

    :param writer: the open bag.
    :param topics: topic names; ``None`` for every graph topic.
    :param record_all: also record every other topic that appears (hidden ones excluded).
    """

    def __init__(self, writer: BagWriter, topics: Sequence[str] | None = None,
                 record_all: bool = False, **kwargs: object) -> None:
        super().__init__("esc_bag_recorder", **kwargs)  # type: ignore[arg-type]
        self.writer = writer
        self.record_all = record_all
        # Every graph topic whose type is installed here (no /tf without tf2_msgs).
        self.wanted = list(topics) if topics is not None else [
            t.name for t in TOPICS if type_installed(t.type)]
        self._subs: dict[str, object] = {}
        self.matched: set[str] = set()
        self.lost: dict[str, int] = {}  # messages the middleware reported lost, per topic
        self.pending: list[str] = []
        for name in self.wanted:
            try:
                spec = topic(name)
            except KeyError:
                self.pending.append(name)
                continue
            self._subscribe(name, spec.type, spec.publisher)
        self._discover()
        self.create_timer(0.25, self._discover)

    def _subscribe(self, name: str, type_name: str, offered: QosSpec) -> None:
        cls = message_class(type_name)
        self.writer.add_topic(name, type_name, [to_bag_qos(offered)])
        qos = profile(QosSpec(offered.reliability, offered.durability,
                              max(READER_DEPTH, offered.depth)))

        def on_msg(data: bytes, _name: str = name) -> None:
            self.writer.write(_name, time.time_ns(), data)

        def on_matched(info: Any, _name: str = name) -> None:
            # One line per topic, when its first publisher matches (rosbag2 says
            # "Subscribed to topic"): a user sees what is connected, a test waits for it.
            if info.current_count > 0 and _name not in self.matched:
                self.matched.add(_name)
                self.get_logger().info(f"publisher matched on {_name}")

        def on_lost(info: Any, _name: str = name) -> None:
            # The middleware says messages were lost before this reader took them (a reader
            # history overrun, or a best-effort gap): counted and said, never silent.
            first = _name not in self.lost
            self.lost[_name] = self.lost.get(_name, 0) + int(info.total_count_change)
            if first:
                self.get_logger().warning(f"{_name}: messages lost before recording; the "
                                          "total is printed at the end")

        self._subs[name] = self.create_subscription(
            cls, name, on_msg, qos, raw=True,
            event_callbacks=SubscriptionEventCallbacks(matched=on_matched,
                                                       message_lost=on_lost))

    def _discover(self) -> None:
        found = dict(self.get_topic_names_and_types())
        candidates = list(self.pending)
        if self.record_all:
            candidates += [n for n in found if n not in self._subs and n not in candidates
                           and "/_" not in n and n not in ("/rosout", "/parameter_events")]
        for name in candidates:
            if name not in found:
                continue
            types = found[name]
            if len(types) != 1:
                self.get_logger().error(f"topic {name} has several types {types}; skipped")
                if name in self.pending:
                    self.pending.remove(name)
                continue
            infos = self.get_publishers_info_by_topic(name)
            if not infos:
                continue
            specs = [_spec_from_profile(i.qos_profile) for i in infos]
            offered = QosSpec(
                Reliability.RELIABLE if all(s.reliability is Reliability.RELIABLE for s in specs)
                else Reliability.BEST_EFFORT,
                Durability.TRANSIENT_LOCAL
                if all(s.durability is Durability.TRANSIENT_LOCAL for s in specs)
                else Durability.VOLATILE,
                max(s.depth for s in specs))
            self._subscribe(name, types[0], offered)
            if name in self.pending:
                self.pending.remove(name)
            self.get_logger().info(f"recording {name} [{types[0]}]")


def record(path: Path, topics: Sequence[str] | None, record_all: bool, compression: str,
           discovery_timeout_s: float, duration_s: float | None,
           log: Callable[[str], None] = print,
           lost: dict[str, int] | None = None) -> dict[str, int]:
    """Record until SIGINT/SIGTERM (or ``duration_s``), then close the bag properly.

    :param lost: filled with the messages the middleware reported lost, per topic (the
        ``message_lost`` event: a reader overrun), when given.
    :return: messages written per topic.
    :raises BagError: unknown type, unknown topic (none appeared within the timeout), or a bag
        folder that cannot be created.
    """
    for name in topics or ():
        if not name.startswith("/"):
            raise BagError(f"topic {name!r} must be an absolute name like /esc/map")
    writer = BagWriter(path, compression)
    # Our own SIGINT/SIGTERM flag (not rclpy's handler, which shuts the context down under a
    # running spin): the loop sees it, stops, and the bag is closed properly.
    stop = StopRequested().__enter__()
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    executor = SingleThreadedExecutor()
    node: Recorder | None = None
    try:
        try:
            node = Recorder(writer, topics, record_all)
        except UnknownTypeError as exc:
            raise BagError(str(exc)) from None
        executor.add_node(node)
        log(f"recording to {path} (Ctrl-C to stop)")
        start = time.monotonic()
        while not stop:
            executor.spin_once(timeout_sec=0.1)
            elapsed = time.monotonic() - start
            if node.pending and elapsed > discovery_timeout_s:
                raise BagError(
                    f"unknown topic(s) {', '.join(node.pending)}: not part of the esc graph and "
                    f"no publisher appeared within {discovery_timeout_s:g} s")
            if duration_s is not None and elapsed >= duration_s:
                break
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except BagError:
        writer.close()
        if not any(writer.counts.values()):
            shutil.rmtree(path, ignore_errors=True)  # nothing recorded: leave no empty bag
        raise
    finally:
        if node is not None:
            _drain(executor, writer)
            if lost is not None:
                lost.update(node.lost)
            executor.remove_node(node)
            node.destroy_node()
        executor.shutdown()
        rclpy.try_shutdown()
        writer.close()
        stop.__exit__()
    return dict(writer.counts)


def _drain(executor: SingleThreadedExecutor, writer: BagWriter, idle_s: float = 0.2,
           limit_s: float = 3.0) -> None:
    """On stop, write what has already arrived: take messages until none came for ``idle_s``
    (at most ``limit_s``), so a stop right after the last publish loses nothing."""
    end = time.monotonic() + limit_s
    last_total, last_change = sum(writer.counts.values()), time.monotonic()
    while time.monotonic() < end and time.monotonic() - last_change < idle_s:
        try:
            executor.spin_once(timeout_sec=0.02)
        except (KeyboardInterrupt, ExternalShutdownException):
            return
        total = sum(writer.counts.values())
        if total != last_total:
            last_total, last_change = total, time.monotonic()
