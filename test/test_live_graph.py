"""The whole graph live (the simulator stepping on its own, not lockstep) as separate
processes through ``esc launch``: a smoke episode ends with the robot having moved and
frontiers published; ``drive: goal_pose`` with an independent follower standing in for Nav2."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import threading
from pathlib import Path
from typing import Any

import pytest
from helpers import small_params
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from esc.bag import BagReader, bag_info
from esc.bag.types import typestore

pytestmark = [pytest.mark.ros, pytest.mark.graph]


def _launch(tmp_path: Path, env: dict[str, str], *extra: str) -> dict[str, Any]:
    r = subprocess.run(
        [sys.executable, "-m", "esc.cli", "launch", "--params", str(small_params(tmp_path)),
         "--record", str(tmp_path / "bag"), "--duration", "240", "--json", *extra],
        env=env, text=True, capture_output=True, timeout=400, check=False)
    assert r.returncode == 0, (r.stdout[-3000:], r.stderr[-3000:])
    summary: dict[str, Any] = json.loads(r.stdout.strip().splitlines()[-1])
    assert "episode" in summary, r.stdout[-3000:]
    return summary


def _messages(bag: Path, topic: str) -> list[Any]:
    store = typestore()
    with BagReader(bag) as reader:
        return [store.deserialize_cdr(m.data, m.msgtype) for m in reader.messages([topic])]


def test_live_graph_moves_publishes_frontiers_and_ends_the_episode(
        tmp_path: Path, ros_env: dict[str, str]) -> None:
    summary = _launch(tmp_path, ros_env, "--episode", "smoke/901-1")
    ep = summary["episode"]
    assert ep["episode_id"] == "901-1" and ep["steps"] > 12
    assert summary["stopped_by"] in ("the episode ended", "the planner stopped")
    assert set(summary["nodes"].values()) == {0}, summary["nodes"]
    counts = {t.name: t.count for t in bag_info(tmp_path / "bag").topics}
    assert counts["/esc/frontier"] >= 1
    # A benchmark episode: Habitat's discrete actions on /esc/action, no /cmd_vel.
    moving = [a for a in _messages(tmp_path / "bag", "/esc/action") if a.action == 1]
    assert len(moving) > 10  # MOVE_FORWARD
    assert ep["path_length_m"] > 0.5
    # Every node that processes a stream reported its statistics on /esc/status.
    for node in ("/perception_node", "/mapping_node", "/planner_node"):
        lines = summary["stats"].get(node, [])
        assert lines and lines[-1]["processed"] > 0 and lines[-1]["rate_hz"] >= 0.0, node


class Follower:
    """Drives the simulated robot to each pose the planner publishes on /esc/frontier (what
    Nav2 does with /goal_pose): turn towards it, go straight, then turn to its heading."""

    def __init__(self, domain_id: int) -> None:
        import rclpy
        from geometry_msgs.msg import PoseStamped, Twist
        from nav_msgs.msg import Odometry
        from rclpy.context import Context
        from rclpy.signals import SignalHandlerOptions

        from esc.ros import convert
        from esc.ros.qos import pub_qos, sub_qos

        self.ctx = Context()
        rclpy.init(context=self.ctx, domain_id=domain_id,
                   signal_handler_options=SignalHandlerOptions.NO)
        self.node = Node("follower", context=self.ctx)
        self.goals: list[tuple[float, float, float]] = []
        self.pose: tuple[float, float, float] | None = None
        self.commands = 0
        self._convert, self._twist = convert, Twist
        self._pub = self.node.create_publisher(Twist, "/cmd_vel", pub_qos("/cmd_vel"))

        def on_goal(m: PoseStamped) -> None:
            p = m.pose.position
            self.goals.append((p.x, p.y, convert.quaternion_to_yaw(m.pose.orientation)))

        def on_odom(m: Odometry) -> None:
            self.pose = convert.odometry_to_pose2d(m)

        self.node.create_subscription(PoseStamped, "/esc/frontier", on_goal,
                                      sub_qos("/esc/frontier"))
        self.node.create_subscription(Odometry, "/odom", on_odom, sub_qos("/odom"))
        self.node.create_timer(0.1, self._control)
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        while self.ctx.ok():
            try:
                self.ex.spin_once(timeout_sec=0.05)
            except Exception:
                return

    def _control(self) -> None:
        if not self.goals or self.pose is None:
            return
        gx, gy, gyaw = self.goals[-1]
        x, y, yaw = self.pose
        cmd = self._twist()
        dist = math.hypot(gx - x, gy - y)
        want = math.atan2(gy - y, gx - x) if dist > 0.15 else gyaw
        err = math.remainder(want - yaw, math.tau)
        cmd.angular.z = max(-1.5, min(1.5, 2.0 * err))
        if dist > 0.15 and abs(err) < 0.35:
            cmd.linear.x = min(0.6, dist)
        if dist > 0.15 or abs(err) > 0.1:
            self._pub.publish(cmd)
            self.commands += 1

    def close(self) -> None:
        self.ctx.try_shutdown()
        self._thread.join(timeout=2.0)
        self.ex.shutdown()
        self.node.destroy_node()


def test_goal_pose_mode_with_an_independent_follower(tmp_path: Path, ros_env: dict[str, str],
                                                     domain_id: int) -> None:
    follower = Follower(domain_id)
    try:
        summary = _launch(tmp_path, ros_env, "--episode", "smoke/901-0",
                          "--set", "planner_node.drive=goal_pose")
    finally:
        follower.close()
    ep = summary["episode"]
    assert ep["episode_id"] == "901-0" and ep["steps"] > 0
    assert summary["status"]["/planner_node"]["phase"] in ("done", "goal")
    assert len(follower.goals) >= 3  # the in-place look-around goals, then the goal's approach
    assert follower.commands > 10
    # Every /cmd_vel of the run came from the follower (which never sends an all-zero one;
    # the planner in cmd_vel mode would, to hold still or stop): the planner sent none.
    twists = _messages(tmp_path / "bag", "/cmd_vel")
    assert len(twists) <= follower.commands
    assert not _messages(tmp_path / "bag", "/esc/action")  # nor a discrete action
    assert not any(t.linear.x == 0.0 and t.angular.z == 0.0 for t in twists)
