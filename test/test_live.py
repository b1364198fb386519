"""Live operation on real rclpy nodes: the planner's control loop, stale inputs, the one goal
rule, and mapping at interpolated poses."""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
import pytest
from esc_mapping.mapping_node import MappingNode
from esc_planner.planner_node import PlannerNode
from geometry_msgs.msg import Twist
from helpers import spin_until, spinning
from nav_msgs.msg import OccupancyGrid, Odometry
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import String

from esc.camera import CameraIntrinsics
from esc.mapping.mapper import Mapper
from esc.ros import convert
from esc.ros.qos import pub_qos, sub_qos
from esc_interfaces.msg import Frontier, FrontierArray, SemanticMap, Status

pytestmark = pytest.mark.ros


class Probe:
    """Records what arrives on some topics, with the wall time of arrival."""

    def __init__(self, ctx: Any, topics: dict[str, type]) -> None:
        self.node = Node("probe", context=ctx)
        self.got: dict[str, list[tuple[float, Any]]] = {t: [] for t in topics}
        for t, cls in topics.items():
            self.node.create_subscription(
                cls, t, lambda m, t=t: self.got[t].append((time.monotonic(), m)), sub_qos(t))

    def msgs(self, topic: str) -> list[Any]:
        return [m for _, m in self.got[topic]]

    def said(self, text: str, level: int | None = None) -> bool:
        return any(text in s.message and (level is None or s.level == level)
                   for s in self.msgs("/esc/status"))


def _half_known_maps(pubs: dict[str, Any], stamp_ns: int) -> None:
    """A 2 m x 2 m map: free for x < 0 m, unknown beyond, one frontier at (0.05, 0)."""
    t = convert.ns_to_time(stamp_ns)
    cells = np.full((40, 40), -1, np.int8)
    cells[:, :20] = 0
    grid = convert.grid_to_msg(cells, 0.05, (-1.0, -1.0), t)
    n = 40 * 40
    sem = SemanticMap(header=grid.header, info=grid.info, room_labels=[],
                      room_ids=bytes(n), room_confidence=bytes(n))
    f = Frontier(id=0, size_cells=40, path_distance_m=0.9, candidate=True)
    f.position.x, f.position.y = 0.05, 0.0
    pubs["/esc/map"].publish(grid)
    pubs["/esc/semantic_map"].publish(sem)
    pubs["/esc/frontiers"].publish(FrontierArray(header=grid.header, frontiers=[f]))


def _pubs(node: Node) -> dict[str, Any]:
    return {t: node.create_publisher(cls, t, pub_qos(t)) for t, cls in (
        ("/esc/goal", String), ("/odom", Odometry), ("/esc/map", OccupancyGrid),
        ("/esc/semantic_map", SemanticMap), ("/esc/frontiers", FrontierArray))}


def test_live_planner_decides_each_period_and_holds_still_on_stale_odometry(
        ros_context: Any) -> None:
    period = 0.1
    node = PlannerNode(context=ros_context, parameter_overrides=[
        Parameter("method", value="gow"), Parameter("control_period_s", value=period),
        Parameter("odom_timeout_s", value=0.3), Parameter("maps_timeout_s", value=60.0)])
    probe = Probe(ros_context, {"/cmd_vel": Twist, "/esc/status": Status})
    pubs = _pubs(probe.node)
    odom_on = [True]
    stamp = [0]

    def pump() -> None:  # odometry at 20 Hz while on, a robot standing at the origin
        if odom_on[0]:
            stamp[0] += 50_000_000
            pubs["/odom"].publish(convert.odometry_msg(-0.5, 0.0, 0.0, 0.0, 0.0,
                                                       convert.ns_to_time(stamp[0])))

    probe.node.create_timer(0.05, pump)
    with spinning(ros_context, node, probe.node) as ex:
        _half_known_maps(pubs, 50_000_000)
        pubs["/esc/goal"].publish(String(data="bed"))
        moving = lambda: any(c.angular.z != 0.0 or c.linear.x != 0.0  # noqa: E731
                             for c in probe.msgs("/cmd_vel"))
        assert spin_until(ex, moving, 10.0), "the live planner sent no command"
        n0, t0 = len(probe.msgs("/cmd_vel")), time.monotonic()
        spin_until(ex, lambda: False, 1.0)
        decisions = len(probe.msgs("/cmd_vel")) - n0
        assert decisions >= 3, f"{decisions} commands in {time.monotonic() - t0:.1f} s"
        # Odometry stops: the robot is told to stand still, and the status says why.
        odom_on[0] = False
        t_stop = time.monotonic()
        assert spin_until(ex, lambda: probe.said("stale input /odom", Status.WARN), 5.0)

        def zeros() -> list[float]:
            return [t for t, c in probe.got["/cmd_vel"] if t > t_stop and
                    c.linear.x == 0.0 and c.angular.z == 0.0]

        assert spin_until(ex, lambda: bool(zeros()), 5.0)
        zero_at = zeros()[0]
        assert zero_at - t_stop < 0.3 + 2 * period + 0.5  # timeout + one period (+ slack)
        n_stale = len(probe.msgs("/cmd_vel"))
        spin_until(ex, lambda: False, 0.5)
        assert all(c.linear.x == 0.0 and c.angular.z == 0.0
                   for c in probe.msgs("/cmd_vel")[n_stale:])  # holds still while stale
        # Odometry returns: the search resumes.
        odom_on[0] = True
        assert spin_until(ex, lambda: probe.said("inputs back"), 5.0)
        n1 = len(probe.msgs("/cmd_vel"))
        assert spin_until(ex, lambda: any(c.angular.z != 0.0 or c.linear.x != 0.0
                                          for c in probe.msgs("/cmd_vel")[n1:]), 5.0)


def test_one_goal_rule_in_the_planner_and_mapping(ros_context: Any) -> None:
    planner = PlannerNode(context=ros_context, parameter_overrides=[
        Parameter("method", value="gow"), Parameter("lockstep", value=True)])
    mapping = MappingNode(context=ros_context)
    probe = Probe(ros_context, {"/esc/status": Status})
    goal = probe.node.create_publisher(String, "/esc/goal", pub_qos("/esc/goal"))
    with spinning(ros_context, planner, mapping, probe.node) as ex:
        assert spin_until(ex, lambda: goal.get_subscription_count() >= 2, 5.0)
        for g in ("bed", "Bed ", "123", ""):
            goal.publish(String(data=g))
            spin_until(ex, lambda: False, 0.3)
        assert spin_until(ex, lambda: sum("no letters" in s.message and s.level == Status.ERROR
                                          for s in probe.msgs("/esc/status")) >= 2, 5.0)
        assert spin_until(ex, lambda: sum("empty goal" in s.message
                                          for s in probe.msgs("/esc/status")) >= 2, 5.0)
        lines = [s.message for s in probe.msgs("/esc/status")]
        assert sum("new goal 'bed': maps cleared" in m for m in lines) == 1  # re-sent: kept
        assert sum("goal 'bed': looking around" in m for m in lines) == 1
        assert planner.goal.goal == "bed" and mapping.goal.goal == "bed"
        goal.publish(String(data="sofa"))  # a different goal is a new search everywhere
        assert spin_until(ex, lambda: probe.said("new goal 'sofa': maps cleared") and
                          probe.said("goal 'sofa': looking around"), 5.0)


def _camera_pubs(node: Node) -> tuple[Any, Any, Any]:
    """Publishers of depth frames, camera_info and odometry, as the simulator's."""
    return (node.create_publisher(Image, "/camera/depth/image_raw",
                                  pub_qos("/camera/depth/image_raw")),
            node.create_publisher(CameraInfo, "/camera/camera_info",
                                  pub_qos("/camera/camera_info")),
            node.create_publisher(Odometry, "/odom", pub_qos("/odom")))


def _floor_depth(k: CameraIntrinsics) -> np.ndarray:
    depth = np.full((48, 64), np.nan, np.float32)
    for v in range(30, 48):
        depth[v, :] = 0.88 * k.fy / (v - k.cy)  # the floor seen by a level camera 0.88 m up
    return depth


def _farthest_free_x(grid_msg: OccupancyGrid) -> float:
    grid = convert.msg_to_grid(grid_msg)
    row = grid[int(5.0 / 0.05)]  # y = 0
    free = np.nonzero(row == 0)[0]
    return -5.0 + (free.max() + 0.5) * 0.05


def test_mapping_uses_the_pose_at_the_frame_stamp(ros_context: Any) -> None:
    node = MappingNode(context=ros_context, parameter_overrides=[
        Parameter("size_m", value=10.0), Parameter("origin_x_m", value=-5.0),
        Parameter("origin_y_m", value=-5.0), Parameter("publish_period_s", value=0.0),
        Parameter("pose_gap_s", value=2.0)])
    probe = Probe(ros_context, {"/esc/map": OccupancyGrid})
    helper = Node("h", context=ros_context)
    depth_pub, info_pub, odom_pub = _camera_pubs(helper)
    k = CameraIntrinsics.from_hfov(64, 48, 79.0)
    depth = _floor_depth(k)
    s = 1_000_000_000
    with spinning(ros_context, node, probe.node, helper) as ex:
        assert spin_until(ex, lambda: odom_pub.get_subscription_count() > 0 and
                          depth_pub.get_subscription_count() > 0, 5.0)
        info_pub.publish(convert.camera_info_msg(k, convert.ns_to_time(s), "cam"))
        spin_until(ex, lambda: node.intrinsics is not None, 5.0)
        # The frame comes before its odometry: it waits, then takes the interpolated pose.
        depth_pub.publish(convert.array_to_image(depth, "32FC1",
                                                 convert.ns_to_time(s + s // 2), "cam"))
        spin_until(ex, lambda: False, 0.3)
        assert not probe.msgs("/esc/map")
        odom_pub.publish(convert.odometry_msg(0.0, 0.0, 0.0, 0.0, 0.0, convert.ns_to_time(s)))
        spin_until(ex, lambda: False, 0.2)
        assert not probe.msgs("/esc/map")  # odometry only before the frame: still waiting
        odom_pub.publish(convert.odometry_msg(0.6, 0.0, 0.0, 0.0, 0.0,
                                              convert.ns_to_time(2 * s)))
        assert spin_until(ex, lambda: bool(probe.msgs("/esc/map")), 5.0)
        grid = probe.msgs("/esc/map")[-1]
        assert grid.header.stamp.sec == 1 and grid.header.stamp.nanosec == s // 2
        # The node's map is the core mapper's at the interpolated pose (0.3, 0, 0), and
        # neither pose around it.
        want = {}
        for x in (0.0, 0.3, 0.6):
            mapper = Mapper(node.config)
            mapper.update(depth, k, (x, 0.0, 0.0))
            want[x] = mapper.grid()
        got = convert.msg_to_grid(grid)
        assert (got == want[0.3]).all()
        assert not (got == want[0.0]).all() and not (got == want[0.6]).all()
        assert _farthest_free_x(grid) == pytest.approx(
            _farthest_free_x(convert.grid_to_msg(want[0.0], 0.05, (-5.0, -5.0),
                                                 grid.header.stamp)) + 0.3, abs=0.051)


def test_mapping_restarts_when_stamps_go_backwards(ros_context: Any) -> None:
    node = MappingNode(context=ros_context, parameter_overrides=[
        Parameter("size_m", value=10.0), Parameter("origin_x_m", value=-5.0),
        Parameter("origin_y_m", value=-5.0), Parameter("publish_period_s", value=0.0)])
    probe = Probe(ros_context, {"/esc/map": OccupancyGrid, "/esc/status": Status})
    helper = Node("h", context=ros_context)
    depth_pub, info_pub, odom_pub = _camera_pubs(helper)
    k = CameraIntrinsics.from_hfov(64, 48, 79.0)
    depth = _floor_depth(k)

    def frame(stamp_ns: int, x: float, yaw: float) -> bool:
        t = convert.ns_to_time(stamp_ns)
        odom_pub.publish(convert.odometry_msg(x, 0.0, yaw, 0.0, 0.0, t))
        info_pub.publish(convert.camera_info_msg(k, t, "cam"))
        depth_pub.publish(convert.array_to_image(depth, "32FC1", t, "cam"))
        return any(convert.time_to_ns(m.header.stamp) == stamp_ns
                   for m in probe.msgs("/esc/map"))

    with spinning(ros_context, node, probe.node, helper) as ex:
        assert spin_until(ex, lambda: frame(9_000_000_000, 0.0, 0.0), 10.0)
        # A new episode: the clock starts again at 0.5 s, the robot looks the other way.
        assert spin_until(ex, lambda: frame(500_000_000, 0.2, math.pi), 10.0)
        assert spin_until(ex, lambda: probe.said("stamps went backwards"), 5.0)
        fresh = Mapper(node.config)
        fresh.update(depth, k, (0.2, 0.0, math.pi))
        last = next(m for m in reversed(probe.msgs("/esc/map"))
                    if convert.time_to_ns(m.header.stamp) == 500_000_000)
        assert (convert.msg_to_grid(last) == fresh.grid()).all()  # nothing of the old map
