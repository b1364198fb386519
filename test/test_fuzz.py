"""Malformed input (esc.ros.fuzz, what esc bench fuzz sends): the generator reaches every
field of every graph type, and a live graph fed a few hundred such messages keeps every node
alive and finishes its episode afterwards."""

from __future__ import annotations

import math
import random
from pathlib import Path

import pytest
from helpers import small_params
from rclpy.serialization import serialize_message

from esc.commands.fuzz import fuzz_graph
from esc.ros.fuzz import FUZZED, malformed, targeted
from esc.ros.msgtypes import message_class
from esc.topics import topic, type_installed

pytestmark = pytest.mark.ros


@pytest.mark.parametrize("name", [t for t in FUZZED if type_installed(topic(t).type)])
def test_malformed_messages_of_every_fuzzed_topic_serialise(name: str) -> None:
    rng = random.Random(1)
    cls = message_class(topic(name).type)
    for _ in range(30):
        for msg in (malformed(cls, rng), targeted(topic(name).type, rng)):
            if msg is not None:
                assert isinstance(serialize_message(msg), bytes)


def test_the_generator_reaches_hostile_values() -> None:
    from nav_msgs.msg import Odometry

    rng = random.Random(0)
    odoms = [malformed(Odometry, rng) for _ in range(200)]
    xs = [o.pose.pose.orientation.x for o in odoms]
    assert any(math.isnan(x) for x in xs) and any(math.isinf(x) for x in xs)
    assert any(x == 1e308 for x in xs)
    assert any(len(o.pose.covariance) == 36 for o in odoms)  # fixed-size arrays stay valid
    assert {len(o.header.frame_id) for o in odoms} >= {0, 100_000}
    images = [targeted("sensor_msgs/msg/Image", rng) for _ in range(200)]
    assert any(i.width == 65536 for i in images) and any(i.width == 0 for i in images)
    assert any(len(i.data) != i.step * i.height for i in images)
    assert {i.encoding for i in images} >= {"rgb8", "yuv422", ""}


@pytest.mark.graph
def test_a_fuzzed_live_graph_keeps_every_node_and_finishes_its_episode(
        tmp_path: Path, domain_id: int) -> None:
    rec = fuzz_graph("smoke/901-1", "picture", small_params(tmp_path), domain_id, 600, 3,
                     300.0, tmp_path / "graph.log", keep_dir=tmp_path / "kept")
    log = (tmp_path / "graph.log").read_text()
    assert rec["crashes"] == 0, ({n: (v["exit_status"], v["cause"], v["last_lines"][-3:])
                                  for n, v in rec["nodes"].items()}, log[-3000:])
    assert not rec["ended_during_fuzz"], (rec["stopped_by"], log[-3000:])
    assert rec["completed"], log[-3000:]
    assert rec["sent_total"] >= 500 and all(rec["sent"].values()), rec["sent"]
    assert rec["steps_budget"] == 3000
    for name, n in rec["nodes"].items():  # each stopped with status 0 once the episode ended
        assert n["exit_status"] == 0 and n["recovered"] and not n["traceback"], (name, n)
        assert n["gone_at_s"] is not None and n["gone_at_s"] >= rec["graph_stopped_at_s"]
    assert rec["stopped_by"] in ("the episode ended", "the planner stopped")
    assert "Traceback" not in log
