"""A lockstep run recorded to a bag, replayed with ``esc bag play`` into fresh perception,
mapping, reasoning and planner nodes (no simulator), gives the same frontier choices and the
same commands: a bag from a robot is a debugging tool."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest
from helpers import ROOT, Lines, small_params, spin_until, spinning

from esc.bag import BagReader
from esc.bag.types import typestore

pytestmark = [pytest.mark.ros, pytest.mark.graph]

# What a robot's drivers and the simulator give the graph; everything else the nodes make.
INPUTS = ("/camera/color/image_raw", "/camera/depth/image_raw", "/camera/camera_info", "/odom",
          "/tf", "/tf_static", "/sim/semantic/instances", "/sim/semantic/instance_table",
          "/esc/goal")


def _esc(*args: str, env: dict[str, str]) -> list[str]:
    return [sys.executable, "-m", "esc.cli", *args]


def _decisions(bag: Path) -> tuple[list[tuple[float, float]], list[tuple[int, int]]]:
    """The /esc/frontier positions and the /esc/action (stamp, action) of a bag, in order (a
    benchmark episode runs in the discrete action space)."""
    store = typestore()
    fronts: list[tuple[float, float]] = []
    cmds: list[tuple[int, int]] = []
    with BagReader(bag) as r:
        for m in r.messages(["/esc/frontier", "/esc/action"]):
            msg: Any = store.deserialize_cdr(m.data, m.msgtype)
            if m.topic == "/esc/frontier":
                fronts.append((round(msg.pose.position.x, 6), round(msg.pose.position.y, 6)))
            else:
                stamp = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
                cmds.append((stamp, int(msg.action)))
    return fronts, cmds


def test_replayed_bag_gives_the_same_frontiers_and_commands(
        tmp_path: Path, ros_env: dict[str, str], ros_context: Any) -> None:
    from rclpy.node import Node

    from esc.ros.qos import sub_qos
    from esc_interfaces.msg import NavAction

    params = small_params(tmp_path)
    bag1, bag2 = tmp_path / "run", tmp_path / "replay"
    run = subprocess.run(_esc("launch", "--episode", "smoke/901-1", "--lockstep", "--params",
                              str(params), "--record", str(bag1), "--duration", "240",
                              env=ros_env), env=ros_env, text=True, capture_output=True,
                         timeout=300, cwd=ROOT, check=False)
    assert run.returncode == 0 and "episode 901-1 over" in run.stdout, run.stdout[-3000:]
    fronts1, cmds1 = _decisions(bag1)
    assert len(fronts1) >= 2 and len(cmds1) >= 20, (fronts1, len(cmds1))

    graph = subprocess.Popen(_esc("launch", "--nodes", "robot", "--lockstep", "--params",
                                  str(params), "--record", str(bag2), "--set",
                                  "planner_node.action_space=discrete", env=ros_env),
                             env=ros_env, text=True, stdout=subprocess.PIPE,
                             stderr=subprocess.STDOUT, start_new_session=True, cwd=ROOT)
    try:
        assert graph.stdout is not None
        ready: set[str] = set()
        deadline = time.monotonic() + 120
        markers = {"[perception_node]": "loaded", "[reasoning_node]": "waiting for a goal",
                   "[planner_node]": "waiting for a goal", "[mapping_node]": "mapping ("}
        while len(ready) < len(markers) and time.monotonic() < deadline:
            line = graph.stdout.readline()
            ready |= {k for k, v in markers.items() if line.startswith(k) and v in line}
        assert len(ready) == len(markers), ready
        probe = Node("replay_probe", context=ros_context)
        commands: list[Any] = []
        answers = probe.create_subscription(NavAction, "/esc/action", commands.append,
                                            sub_qos("/esc/action"))
        with spinning(ros_context, probe) as ex:
            # Matched before the first frame goes out, or the probe misses the first
            # answers and the wait below runs to its time-out.
            assert spin_until(ex, lambda: answers.get_publisher_count() > 0, 30.0)
            # The player starts once every input has its subscriber (and /esc/action its
            # publisher), plays each observation once the graph answered the one before (as
            # the simulator steps in lockstep: no frame is lost however slow the machine), and
            # ends once each reliable subscriber acknowledged every message.
            # The probe spins while the player plays: it sees every answer as it comes.
            play = Lines(subprocess.Popen(
                _esc("bag", "play", str(bag1), "--topics", *INPUTS, "--pace-by", "/esc/action",
                     "--wait-for-subscribers", "--delay", "60", env=ros_env),
                env=ros_env, text=True, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                cwd=ROOT))
            try:
                spin_until(ex, lambda: play.proc.poll() is not None, 600.0)
            finally:
                if play.proc.poll() is None:
                    play.proc.kill()
            said = play.finish()
            assert play.proc.returncode == 0, said[-3000:]
            assert "no answer" not in said, said[-3000:]
            # The answer to the last frame comes after the player's last message.
            assert spin_until(ex, lambda: len(commands) >= len(cmds1), 60.0), \
                (len(commands), len(cmds1))
    finally:
        os.killpg(graph.pid, signal.SIGINT)
        out, _ = graph.communicate(timeout=60)
    fronts2, cmds2 = _decisions(bag2)
    assert fronts2 == fronts1, (fronts1, fronts2)
    assert cmds2 == cmds1, (len(cmds1), len(cmds2), out[-2000:])
