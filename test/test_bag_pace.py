"""``esc bag play --pace-by``: a replay in lockstep with the graph it feeds, through the real
player process and a real answering node."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from helpers import Lines, spin_until
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from std_msgs.msg import String

from esc.bag import BagWriter
from esc.bag.io import to_bag_qos
from esc.bag.types import typestore
from esc.topics import topic

pytestmark = pytest.mark.ros

N = 5  # observations in the bag, each with its recorded answer
ANSWER_DELAY_S = 0.4  # how long the "graph" takes per observation: 4x the bag's 0.1 s spacing


def _bag(path: Path) -> None:
    """/obs i at i * 0.1 s and the recorded /ans i 50 ms later, as a lockstep run has them."""
    store = typestore()
    reliable = [to_bag_qos(topic("/esc/action").publisher)]

    def string(text: str) -> bytes:
        msg = store.types["std_msgs/msg/String"](data=text)
        return bytes(store.serialize_cdr(msg, "std_msgs/msg/String"))

    with BagWriter(path) as w:
        w.add_topic("/obs", "std_msgs/msg/String", reliable)
        w.add_topic("/ans", "std_msgs/msg/String", reliable)
        for i in range(N):
            w.write("/obs", 10**9 + i * 10**8, string(f"obs {i}"))
            w.write("/ans", 10**9 + i * 10**8 + 5 * 10**7, string(f"ans {i}"))


def _play_beside(node: Node, ros_context: Any, bag: Path, env: dict[str, str],
                 done: Callable[[], bool], state: object, *extra: str) -> str:
    """``esc bag play BAG --topics /obs --pace-by /ans`` while ``node`` spins, until ``done()``
    and the player ended (0); the player's output. ``state`` shows in a failure."""
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(node)
    try:
        play = Lines(subprocess.Popen(
            [sys.executable, "-m", "esc.cli", "bag", "play", str(bag), "--topics", "/obs",
             "--pace-by", "/ans", "--wait-for-subscribers", "--delay", "30", *extra],
            env=env, text=True, stdout=subprocess.PIPE, stderr=subprocess.STDOUT))
        assert spin_until(ex, lambda: done() and play.proc.poll() is not None, 60.0), (
            state, play.text())
        out = play.finish()
    finally:
        ex.shutdown()
        node.destroy_node()
    assert play.proc.returncode == 0, out
    return out


def test_each_observation_waits_for_the_answer_to_the_last(
        tmp_path: Path, ros_context: Any, ros_env: dict[str, str]) -> None:
    _bag(tmp_path / "b")
    node = Node("slow_graph", context=ros_context)
    qos = 10
    pub = node.create_publisher(String, "/ans", qos)
    answered = [0]
    seen: list[tuple[str, int]] = []  # each observation with the answers given before it

    def answer() -> None:
        timer.cancel()
        answered[0] += 1
        pub.publish(String(data=f"ans {answered[0] - 1}"))

    def on_obs(msg: String) -> None:
        seen.append((msg.data, answered[0]))
        timer.reset()  # answer ANSWER_DELAY_S later (a slow graph)

    timer = node.create_timer(ANSWER_DELAY_S, answer)
    timer.cancel()
    node.create_subscription(String, "/obs", on_obs, qos)
    out = _play_beside(node, ros_context, tmp_path / "b", ros_env, lambda: answered[0] == N,
                       seen)
    # Open loop, all five would come within 0.4 s, before the first answer.
    assert seen == [(f"obs {i}", i) for i in range(N)], (seen, out)
    assert "no answer" not in out and "open loop" not in out, out


def test_a_graph_that_stops_answering_is_waited_for_once(
        tmp_path: Path, ros_context: Any, ros_env: dict[str, str]) -> None:
    _bag(tmp_path / "b")
    node = Node("mute_graph", context=ros_context)
    got: list[str] = []
    node.create_subscription(String, "/obs", lambda m: got.append(m.data), 10)
    node.create_publisher(String, "/ans", 10)  # there, but it never answers
    out = _play_beside(node, ros_context, tmp_path / "b", ros_env, lambda: len(got) == N, got,
                       "--pace-timeout", "0.3")
    assert got == [f"obs {i}" for i in range(N)]
    # One time-out (obs 1 waits for the answer to obs 0), then the rest at the bag's timing.
    assert out.count("no answer") == 1, out
    assert "no answer 1 of 5 on /ans within 0.3 s; the rest plays at the bag's timing" in out, out
    assert "paced by /ans: 0 answers to 5 recorded; open loop from answer 1 on (none within " \
        "0.3 s)" in out, out
