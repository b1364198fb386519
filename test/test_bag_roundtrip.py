"""Record → read → play → record through the real ``esc bag`` processes: nothing is lost."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from helpers import Lines, spin_until
from rclpy.duration import Duration
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.serialization import deserialize_message, serialize_message
from std_msgs.msg import String

from esc.bag import BagReader
from esc.ros import convert
from esc.ros.qos import pub_qos
from esc_interfaces.msg import PriorTable

pytestmark = pytest.mark.ros  # ROS message types or rclpy at module level

TOPICS = ["/camera/color/image_raw", "/odom", "/esc/goal", "/esc/prior", "/esc/map"]
N_IMAGES = 30  # 3 s of 640x480 rgb8 at 10 Hz


def _recorder(bag: Path, env: dict[str, str]) -> Lines:
    """``esc bag record`` of TOPICS, once its subscriptions are matched with ours."""
    return Lines(subprocess.Popen([sys.executable, "-m", "esc.cli", "bag", "record", str(bag),
                                   "--topics", *TOPICS], env=env, text=True,
                                  stdout=subprocess.PIPE, stderr=subprocess.STDOUT))


def _all_matched(rec: Lines, timeout_s: float) -> bool:
    """The recorder says each topic has its publisher (its side of the match)."""
    return all(rec.wait_for(lambda ln, t=t: f"publisher matched on {t}" in ln, timeout_s)
               for t in TOPICS)


def _stop(rec: Lines) -> str:
    rec.proc.send_signal(signal.SIGINT)
    out = rec.finish()
    assert rec.proc.returncode == 0, out
    return out


def _read(bag: Path) -> dict[str, list[bytes]]:
    got: dict[str, list[bytes]] = {t: [] for t in TOPICS}
    with BagReader(bag) as r:
        for m in r.messages():
            got[m.topic].append(m.data)
    return got


def test_every_message_is_recorded_byte_for_byte_and_replays(
        tmp_path: Path, ros_context: Any, ros_env: dict[str, str]) -> None:
    bag1, bag2 = tmp_path / "first", tmp_path / "second"
    rec = _recorder(bag1, ros_env)
    node = Node("source", context=ros_context)
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(node)
    pubs = {
        "/camera/color/image_raw": node.create_publisher(
            type(convert.array_to_image(np.zeros((1, 1, 3), np.uint8), "rgb8",
                                        convert.ns_to_time(0), "c")),
            "/camera/color/image_raw", pub_qos("/camera/color/image_raw")),
        "/odom": node.create_publisher(type(convert.odometry_msg(0, 0, 0, 0, 0,
                                                                 convert.ns_to_time(0))),
                                       "/odom", pub_qos("/odom")),
        "/esc/goal": node.create_publisher(String, "/esc/goal", pub_qos("/esc/goal")),
        "/esc/prior": node.create_publisher(PriorTable, "/esc/prior", pub_qos("/esc/prior")),
    }
    from nav_msgs.msg import OccupancyGrid

    pubs["/esc/map"] = node.create_publisher(OccupancyGrid, "/esc/map", pub_qos("/esc/map"))
    sent: dict[str, list[Any]] = {t: [] for t in TOPICS}

    def publish(name: str, msg: object) -> None:
        pubs[name].publish(msg)
        sent[name].append(msg)

    try:
        # Both sides of every match: ours (the publishers see the recorder) and the
        # recorder's (it names each topic once its publisher matched).
        assert spin_until(ex, lambda: all(p.get_subscription_count() > 0 for p in pubs.values()),
                          30.0), "recorder did not subscribe"
        assert _all_matched(rec, 30.0), rec.text()
        publish("/esc/goal", String(data="toilet"))
        for kind in ("object", "room"):
            publish("/esc/prior", PriorTable(goal="toilet", kind=kind, labels=["a", "b"],
                                             scores=[0.25, 1.0]))
        rng = np.random.default_rng(0)
        t0 = time.monotonic()
        for i in range(N_IMAGES):
            stamp = convert.ns_to_time(i * 100_000_000)
            rgb = rng.integers(0, 255, (480, 640, 3), dtype=np.uint8)
            publish("/camera/color/image_raw", convert.array_to_image(rgb, "rgb8", stamp, "cam"))
            publish("/odom", convert.odometry_msg(0.1 * i, 0, 0, 1, 0, stamp))
            if i % 10 == 0:
                grid = np.full((100, 100), -1, np.int8)
                grid[:i + 1] = 0
                publish("/esc/map", convert.grid_to_msg(grid, 0.05, (0, 0), stamp))
            spin_until(ex, lambda: False, max(0.0, t0 + 0.1 * (i + 1) - time.monotonic()))
        # Every message is acknowledged by the recorder's reliable readers before it stops
        # (and on SIGINT it writes everything that has arrived).
        for name, pub in pubs.items():
            assert pub.wait_for_all_acked(Duration(seconds=10)), name
    finally:
        out = _stop(rec)
        ex.shutdown()
        node.destroy_node()

    first = _read(bag1)
    for name in TOPICS:
        # Every published message is in the bag, in order, with every field equal. (Raw bytes
        # can differ from a local serialize_message() in CDR padding, which is not data.)
        assert len(first[name]) == len(sent[name]), f"{name}\n{out}"
        cls = type(sent[name][0])
        as_sent = [deserialize_message(serialize_message(m), cls) for m in sent[name]]  # float32
        assert [deserialize_message(b, cls) for b in first[name]] == as_sent, name
    assert len(first["/camera/color/image_raw"]) == N_IMAGES

    # Round trip: play the bag into a second recorder.
    # The player starts once each of its topics has the recorder as subscriber and ends once
    # the recorder acknowledged every message.
    rec2 = _recorder(bag2, ros_env)
    play = subprocess.run([sys.executable, "-m", "esc.cli", "bag", "play", str(bag1),
                           "--wait-for-subscribers", "--delay", "60"], env=ros_env, text=True,
                          capture_output=True, timeout=120, check=False)
    assert play.returncode == 0, play.stderr
    assert "no subscriber" not in play.stdout and "acknowledged" not in play.stdout, play.stdout
    out2 = _stop(rec2)
    second = _read(bag2)
    for name in TOPICS:  # the replayed bytes are recorded again unchanged
        assert second[name] == first[name], (
            f"{name}: {len(second[name])}/{len(first[name])}\n{out2}")
