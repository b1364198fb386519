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
from helpers import small_params, telling_lines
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
    assert counts["/esc/frontier"] >= 1, (ep, _status_lines(tmp_path / "bag", "planner_node"))
    # A benchmark episode: Habitat's discrete actions on /esc/action, no /cmd_vel.
    moving = [a for a in _messages(tmp_path / "bag", "/esc/action") if a.action == 1]
    assert len(moving) > 10  # MOVE_FORWARD
    assert ep["path_length_m"] > 0.5
    # Every node that processes a stream reported its statistics on /esc/status.
    for node in ("/perception_node", "/mapping_node", "/planner_node"):
        lines = summary["stats"].get(node, [])
        assert lines and lines[-1]["processed"] > 0 and lines[-1]["rate_hz"] >= 0.0, node


def test_live_graph_reaches_a_cushion_on_a_bed(tmp_path: Path, ros_env: dict[str, str]
                                              ) -> None:
    """An object that stands on a host (issue 32): house 901's cushion lies on its bed, its
    centre farther than 0.5 m from any cell the robot can stand on; from episode 901-0's start
    it is 1.9 m away along the floor. The view-point approach reaches it and stops at a view
    point (the simulator's own success test). The detector is perfect here: at the `paper`
    level this cushion is one of the instances the detector never sees (its blind draw), and
    the test is of the last metres, not of detection. (paper-v1 on this run, by hand: STOP
    after 164 steps, 1.05 m from the nearest view point, a failure.)"""
    summary = _launch(tmp_path, ros_env, "--episode", "smoke/901-0", "--goal", "cushion",
                      "--set", "perception_node.sim.noise=perfect")
    ep = summary["episode"]
    lines = _status_lines(tmp_path / "bag", "planner_node")
    assert ep["episode_id"] == "901-0:cushion", ep
    assert ep["reason"] == "stopped" and ep["success"], (ep, lines[-15:])
    assert any(ln.startswith("pursuing cushion #") for ln in lines), lines[-15:]


def _spin(ctx: Any, ex: Any) -> None:
    """Spin a test's helper node in its thread until its context is shut down."""
    while ctx.ok():
        try:
            ex.spin_once(timeout_sec=0.05)
        except Exception:
            return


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
        self._thread = threading.Thread(target=_spin, args=(self.ctx, self.ex), daemon=True)
        self._thread.start()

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
    # The in-place look-around goals at the start (as many as turns happen before the goal is
    # seen: one or more, by timing), then goals elsewhere, ending with the goal's approach.
    start = follower.goals[0][:2]
    in_place = [g for g in follower.goals if math.dist(g[:2], start) < 0.05]
    assert in_place and math.dist(follower.goals[-1][:2], start) > 0.5, follower.goals
    assert follower.goals[:len(in_place)] == in_place, follower.goals
    assert follower.commands > 10
    # Every /cmd_vel of the run came from the follower (which never sends an all-zero one;
    # the planner in cmd_vel mode would, to hold still or stop): the planner sent none.
    twists = _messages(tmp_path / "bag", "/cmd_vel")
    assert len(twists) <= follower.commands
    assert not _messages(tmp_path / "bag", "/esc/action")  # nor a discrete action
    assert not any(t.linear.x == 0.0 and t.angular.z == 0.0 for t in twists)


class Nav2StandIn:
    """A ``NavigateToPose`` server standing in for bt_navigator: it drives the simulated robot
    over ``/cmd_vel`` to each goal pose (turn towards it, go straight, turn to its heading) and
    succeeds there; a goal it cannot reach within ``give_up_s`` is aborted. ``mode="abort"``
    aborts every goal at once; a goal canceled through the action's cancel service (by the
    planner or anyone else) is canceled."""

    def __init__(self, domain_id: int, mode: str = "drive", give_up_s: float = 12.0) -> None:
        import rclpy
        from geometry_msgs.msg import Twist
        from nav2_msgs.action import NavigateToPose
        from nav_msgs.msg import Odometry
        from rclpy.action import ActionServer, CancelResponse, GoalResponse
        from rclpy.callback_groups import ReentrantCallbackGroup
        from rclpy.context import Context
        from rclpy.executors import MultiThreadedExecutor
        from rclpy.signals import SignalHandlerOptions

        from esc.ros import convert
        from esc.ros.qos import pub_qos, sub_qos

        self.ctx = Context()
        rclpy.init(context=self.ctx, domain_id=domain_id,
                   signal_handler_options=SignalHandlerOptions.NO)
        self.node = Node("bt_navigator_stand_in", context=self.ctx)
        self.mode, self.give_up_s = mode, give_up_s
        self.pose: tuple[float, float, float] | None = None
        self.goals: list[tuple[float, float, float]] = []
        self.outcomes: list[str] = []
        self.accepted = threading.Event()
        self._convert, self._twist, self._type = convert, Twist, NavigateToPose
        group = ReentrantCallbackGroup()
        self._pub = self.node.create_publisher(Twist, "/cmd_vel", pub_qos("/cmd_vel"))

        self.moved_m = 0.0  # the farthest the robot got from its first pose

        def on_odom(m: Odometry) -> None:
            self.pose = convert.odometry_to_pose2d(m)
            self._first = getattr(self, "_first", None) or self.pose
            self.moved_m = max(self.moved_m, math.dist(self.pose[:2], self._first[:2]))

        self.node.create_subscription(Odometry, "/odom", on_odom, sub_qos("/odom"),
                                      callback_group=group)
        self.server = ActionServer(
            self.node, NavigateToPose, "navigate_to_pose", self._execute,
            goal_callback=lambda _g: GoalResponse.ACCEPT,
            cancel_callback=lambda _h: CancelResponse.ACCEPT, callback_group=group)
        self.ex = MultiThreadedExecutor(num_threads=4, context=self.ctx)
        self.ex.add_node(self.node)
        self._thread = threading.Thread(target=_spin, args=(self.ctx, self.ex), daemon=True)
        self._thread.start()

    def _execute(self, handle: Any) -> Any:
        import time

        p = handle.request.pose.pose
        goal = (p.position.x, p.position.y, self._convert.quaternion_to_yaw(p.orientation))
        self.goals.append(goal)
        self.accepted.set()
        result = self._type.Result()
        end = time.monotonic() + (0.3 if self.mode == "abort" else self.give_up_s)
        while time.monotonic() < end and self.ctx.ok():
            if self.mode == "closed":
                return result
            if handle.is_cancel_requested:
                self._pub.publish(self._twist())
                handle.canceled()
                self.outcomes.append("canceled")
                return result
            if not handle.is_active:  # replaced by a newer goal
                self.outcomes.append("replaced")
                return result
            if self.mode == "drive" and self.pose is not None:
                cmd, done, dist = self._control(goal)
                if done:
                    self._pub.publish(self._twist())
                    handle.succeed()
                    self.outcomes.append("succeeded")
                    return result
                self._pub.publish(cmd)
                fb = self._type.Feedback()
                fb.distance_remaining = float(dist)
                handle.publish_feedback(fb)
            time.sleep(0.1)
        self._pub.publish(self._twist())
        handle.abort()
        result.error_code, result.error_msg = 1, "stand-in: did not get there"
        self.outcomes.append("aborted")
        return result

    def _control(self, goal: tuple[float, float, float]) -> tuple[Any, bool, float]:
        assert self.pose is not None
        gx, gy, gyaw = goal
        x, y, yaw = self.pose
        cmd = self._twist()
        dist = math.hypot(gx - x, gy - y)
        want = math.atan2(gy - y, gx - x) if dist > 0.2 else gyaw
        err = math.remainder(want - yaw, math.tau)
        if dist <= 0.2 and abs(err) < 0.2:
            return cmd, True, dist
        cmd.angular.z = max(-1.5, min(1.5, 2.0 * err))
        if dist > 0.2 and abs(err) < 0.35:
            cmd.linear.x = min(0.6, dist)
        return cmd, False, dist

    def cancel_all_from_another_client(self) -> None:
        """What a second client (an operator's `ros2 action` call, a mission executive) does:
        cancel every goal through the action's cancel service."""
        from action_msgs.srv import CancelGoal

        cli = self.node.create_client(CancelGoal, "/navigate_to_pose/_action/cancel_goal")
        assert cli.wait_for_service(timeout_sec=10.0)
        cli.call_async(CancelGoal.Request())  # zero goal id and stamp: cancel all goals

    def close(self) -> None:
        self.mode = "closed"  # an execute callback still running ends without publishing
        import time

        time.sleep(0.3)
        self.ctx.try_shutdown()
        self._thread.join(timeout=2.0)
        self.ex.shutdown()
        self.node.destroy_node()


def _status_lines(bag: Path, node: str) -> list[str]:
    return [m.message for m in _messages(bag, "/esc/status") if m.node.endswith(node)]


def test_navigate_to_pose_drives_a_smoke_episode_through_the_action(
        tmp_path: Path, ros_env: dict[str, str], domain_id: int) -> None:
    nav2 = Nav2StandIn(domain_id)
    try:
        summary = _launch(tmp_path, ros_env, "--episode", "smoke/901-0",
                          "--set", "planner_node.drive=navigate_to_pose")
    finally:
        nav2.close()
    ep = summary["episode"]
    assert ep["episode_id"] == "901-0" and ep["steps"] > 0
    assert summary["status"]["/planner_node"]["phase"] in ("done", "goal", "explore")
    # It drove the robot: Nav2 moved it off its start (in-place turns move it 0 m). How far
    # depends on when the live run sees the sink, whose episode starts 1.30 m from it: 0.39 m
    # once (make test at ec1a649; 0.5 m asked for here then), more when a frontier came first.
    assert nav2.goals and nav2.moved_m > 0.1, (nav2.goals, nav2.moved_m)
    # The planner acted on the action's results (which ones depends on the live run: the
    # look-around's in-place turns succeed unless the goal is seen at once).
    lines = _status_lines(tmp_path / "bag", "planner_node")
    results = [ln for ln in lines if ln.startswith(("NavigateToPose succeeded: the next "
                                                    "decision", "NavigateToPose aborted"))]
    # (A result that comes after the planner replaced its goal is dropped: at most as many.)
    assert len(results) <= sum(o in ("succeeded", "aborted") for o in nav2.outcomes), \
        (results, nav2.outcomes)
    # No result at all only when the search ended at the goal first: the sink is in view from
    # the start (no in-place turns), and the view-point approach STOPs on entering the stop
    # zone, before NavigateToPose reaches the view point it was sent (its goal is canceled).
    # Acting on an aborted result is test_navigate_to_pose_marks_an_aborted_frontier_unreachable.
    assert results or "STOP: at the goal" in lines, (results, nav2.outcomes, lines[-10:])
    assert not _messages(tmp_path / "bag", "/esc/action")  # Nav2 drove, not the planner
    # Replaced goals were canceled by the planner itself, never reported as the search's end.
    assert not any("canceled by another client" in ln for ln in lines)


def test_navigate_to_pose_marks_an_aborted_frontier_unreachable(
        tmp_path: Path, ros_env: dict[str, str], domain_id: int) -> None:
    nav2 = Nav2StandIn(domain_id, mode="abort")
    try:
        summary = _launch(tmp_path, ros_env, "--episode", "smoke/901-0",
                          "--set", "planner_node.drive=navigate_to_pose")
    finally:
        nav2.close()
    lines = _status_lines(tmp_path / "bag", "planner_node")
    aborted = [ln for ln in lines if ln.startswith("NavigateToPose aborted")]
    assert aborted and all(ln.endswith(("the in-place turn is skipped", "marked unreachable",
                                        "the search ends near it")) for ln in aborted), aborted
    assert all("(error 1: stand-in: did not get there)" in ln for ln in aborted)
    marked = [ln for ln in aborted if "marked unreachable" in ln]
    # Every frontier it tried was new: an aborted one is never sent again.
    frontiers = [ln.split("frontier (")[1].split(")")[0] for ln in marked]
    assert len(frontiers) == len(set(frontiers)), frontiers
    assert summary["episode"]["episode_id"] == "901-0"


def test_navigate_to_pose_canceled_by_another_client_ends_the_search(
        tmp_path: Path, ros_env: dict[str, str], domain_id: int) -> None:
    nav2 = Nav2StandIn(domain_id, give_up_s=60.0)
    canceller = threading.Thread(
        target=lambda: nav2.accepted.wait(120) and (__import__("time").sleep(2.0) or
                                                    nav2.cancel_all_from_another_client()),
        daemon=True)
    canceller.start()
    try:
        summary = _launch(tmp_path, ros_env, "--episode", "smoke/901-0",
                          "--set", "planner_node.drive=navigate_to_pose")
    finally:
        nav2.close()
    status = summary["status"]["/planner_node"]
    assert status["phase"] == "done"
    assert status["message"] == "STOP: navigation canceled by another client", status
    assert "canceled" in nav2.outcomes


# Lines of a launch log a failure's message must show whole: a node's clean-up that overran
# (and the thread stacks it prints after it), a traceback, a fatal error, an exit status.
def _lockstep(tmp_path: Path, env: dict[str, str], *extra: str) -> dict[str, Any]:
    r = subprocess.run(
        [sys.executable, "-m", "esc.cli", "launch", "--params", str(small_params(tmp_path)),
         "--lockstep", "--episode", "smoke/901-0", "--json", *extra],
        env=env, text=True, capture_output=True, timeout=300, check=False)
    log = tmp_path / f"launch{'-'.join(extra).replace('-', '_')}.log"
    log.write_text(r.stdout + "\n--- stderr ---\n" + r.stderr)  # the whole log, kept
    assert r.returncode == 0, (f"{log}\n" + telling_lines(r.stdout + r.stderr) +
                               "\n--- stderr tail ---\n" + r.stderr[-2000:])
    summary: dict[str, Any] = json.loads(r.stdout.strip().splitlines()[-1])
    # For a failure's message: why a node ended badly, whole, then the log's tail.
    summary["_log"] = (f"{log}\n" + telling_lines(r.stdout + r.stderr) +
                       "\n--- tail ---\n" + r.stdout[-1500:] + r.stderr[-1000:])
    return summary


def test_one_process_takes_the_same_decisions_as_separate_processes(
        tmp_path: Path, ros_env: dict[str, str]) -> None:
    one = _lockstep(tmp_path, ros_env, "--one-process")
    assert one["nodes"] == {"sim_bridge_node": 0, "graph_node": 0}, \
        f"{one['nodes']}\n{one['_log']}"
    # Every robot node kept its name and reported on /esc/status from the shared process.
    assert {"/perception_node", "/mapping_node", "/reasoning_node",
            "/planner_node"} <= set(one["status"])
    many = _lockstep(tmp_path, ros_env)
    assert set(many["nodes"]) == {"sim_bridge_node", "perception_node", "mapping_node",
                                  "reasoning_node", "planner_node"}
    for key in ("success", "steps", "reason"):
        assert one["episode"][key] == many["episode"][key], key
    assert one["episode"]["spl"] == pytest.approx(many["episode"]["spl"], abs=1e-6)
    assert one["episode"]["path_length_m"] == pytest.approx(many["episode"]["path_length_m"],
                                                            abs=1e-6)


def test_one_process_refuses_respawn(tmp_path: Path, ros_env: dict[str, str]) -> None:
    r = subprocess.run([sys.executable, "-m", "esc.cli", "launch", "--one-process", "--respawn",
                        "--duration", "1"], env=ros_env, text=True, capture_output=True,
                       timeout=60, check=False)
    assert r.returncode != 0 and "use one of them" in r.stderr, r.stderr
