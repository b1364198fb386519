"""Every node on real rclpy in an isolated domain: parameters, topics, types, bad input."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from esc_mapping.mapping_node import MappingNode
from esc_perception.perception_node import PerceptionNode
from esc_planner.planner_node import PlannerNode
from esc_reasoning.reasoning_node import ReasoningNode
from esc_sim_bridge.sim_bridge_node import SimBridgeNode
from geometry_msgs.msg import Twist
from helpers import spin_until, spinning
from nav_msgs.msg import OccupancyGrid, Odometry
from rcl_interfaces.msg import ParameterType
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import String

from esc.config import fields_of, named_backends
from esc.mapping.config import MappingConfig
from esc.perception.config import PerceptionConfig
from esc.planner.config import PlannerConfig
from esc.planner.outcome import StopReason
from esc.reasoning.config import ReasoningConfig
from esc.ros import convert
from esc.ros.msgtypes import detection_classes
from esc.ros.qos import pub_qos, sub_qos
from esc.ros.tf import HAVE_TF2
from esc.sim.config import SimConfig
from esc.topics import topic
from esc_interfaces.msg import DetectionInfo, PriorTable, SemanticMap, Status
from esc_interfaces.srv import ResetEpisode

pytestmark = pytest.mark.ros  # ROS message types or rclpy at module level

Detection2DArray, Detection2D, ObjectHypothesisWithPose = detection_classes()
TF_TOPICS = ["/tf", "/tf_static"] if HAVE_TF2 else []

SMALL_SIM = [Parameter("image_width", value=64), Parameter("image_height", value=48),
             Parameter("rate_hz", value=20.0)]

NODES: dict[str, tuple[type, type, dict[str, list[str]], dict[str, list[str]]]] = {
    "sim_bridge_node": (SimBridgeNode, SimConfig, {
        "pub": ["/camera/color/image_raw", "/camera/depth/image_raw", "/camera/camera_info",
                "/odom", "/clock", "/esc/status", "/sim/semantic/instances",
                "/sim/semantic/instance_table", "/sim/episode_metrics", *TF_TOPICS],
        "sub": ["/cmd_vel", "/esc/frontier"]}, {}),
    "perception_node": (PerceptionNode, PerceptionConfig, {
        "pub": ["/esc/detections/objects", "/esc/detections/rooms", "/esc/detections/info",
                "/esc/status"],
        "sub": ["/camera/color/image_raw", "/esc/goal", "/camera/depth/image_raw",
                "/sim/semantic/instances", "/sim/semantic/instance_table"]}, {}),
    "mapping_node": (MappingNode, MappingConfig, {
        "pub": ["/esc/map", "/esc/semantic_map", "/esc/frontiers", "/esc/frontiers/markers",
                "/esc/semantic_map/markers", "/esc/status"],
        "sub": ["/camera/depth/image_raw", "/camera/camera_info", "/odom", "/esc/goal",
                "/esc/detections/objects", "/esc/detections/rooms", *TF_TOPICS]}, {}),
    "reasoning_node": (ReasoningNode, ReasoningConfig, {
        "pub": ["/esc/prior", "/esc/status"], "sub": ["/esc/goal"]}, {}),
    "planner_node": (PlannerNode, PlannerConfig, {
        "pub": ["/cmd_vel", "/esc/frontier", "/esc/frontiers/scored",
                "/esc/frontiers/scored/markers", "/esc/status"],
        "sub": ["/esc/goal", "/esc/prior", "/esc/map", "/esc/semantic_map", "/esc/frontiers",
                "/odom", "/esc/detections/objects", "/camera/camera_info", *TF_TOPICS]}, {}),
}


def _make(name: str, ctx: Any, overrides: list[Parameter] | None = None) -> Node:
    cls = NODES[name][0]
    params = list(overrides or [])
    if name == "sim_bridge_node":
        params = SMALL_SIM + params
    node: Node = cls(context=ctx, parameter_overrides=params)
    return node


@pytest.mark.parametrize("name", list(NODES))
def test_node_declares_described_parameters(name: str, ros_context: Any) -> None:
    node = _make(name, ros_context)
    try:
        config_cls = NODES[name][1]
        # the default backend's own settings too (perception: sim.*, reasoning: embedding.*)
        backends = named_backends(config_cls, {})
        assert [e.name for e in backends] == {"perception_node": ["sim"],
                                              "reasoning_node": ["embedding"]}.get(name, [])
        for field, default, meta, _ in [*fields_of(config_cls), *(
                (e.prefix + f, d, m, t) for e in backends if e.config is not None
                for f, d, m, t in fields_of(e.config))]:
            d = node.describe_parameter(field)
            assert d.description.startswith(meta.description), field
            assert d.read_only == meta.read_only
            if isinstance(default, float) and not isinstance(default, bool) and (
                    meta.min is not None or meta.max is not None):
                assert d.type == ParameterType.PARAMETER_DOUBLE
                r = d.floating_point_range[0]
                assert (r.from_value, r.to_value) == (meta.min, meta.max), field
            if isinstance(default, int) and not isinstance(default, bool) and (
                    meta.min is not None):
                assert d.integer_range[0].from_value == meta.min, field
    finally:
        node.destroy_node()


@pytest.mark.parametrize("name", list(NODES))
def test_node_topics_and_types(name: str, ros_context: Any) -> None:
    node = _make(name, ros_context)
    probe = Node("probe", context=ros_context)
    expected = NODES[name][2]

    def seen(kind: str) -> dict[str, list[str]]:
        fn = (probe.get_publisher_names_and_types_by_node if kind == "pub"
              else probe.get_subscriber_names_and_types_by_node)
        return dict(fn(name, "/"))

    with spinning(ros_context, node, probe) as ex:
        assert spin_until(ex, lambda: all(t in seen("pub") for t in expected["pub"]) and all(
            t in seen("sub") for t in expected["sub"]), 10.0)
        for kind in ("pub", "sub"):
            got = seen(kind)
            for t in expected[kind]:
                assert got[t] == [topic(t).type], (kind, t)


@pytest.mark.parametrize(("name", "param", "value", "message"), [
    ("sim_bridge_node", "hfov_deg", 500.0, "hfov_deg"),
    ("sim_bridge_node", "mode", "turbo", "mode"),
    ("mapping_node", "resolution_m", 0.0, "resolution_m"),
    ("planner_node", "method", "magic", "not one of"),
    ("planner_node", "goal", "123", "no letters"),
    ("perception_node", "threshold", 1.5, "threshold"),
])
def test_bad_parameters_are_refused_clearly(name: str, param: str, value: object, message: str,
                                            ros_context: Any) -> None:
    with pytest.raises(ValueError, match=message):
        _make(name, ros_context, [Parameter(param, value=value)])


class Probe:
    """A helper node that records what arrives on some topics."""

    def __init__(self, ctx: Any, topics: dict[str, type]) -> None:
        self.node = Node("probe", context=ctx)
        self.got: dict[str, list[Any]] = {t: [] for t in topics}
        for t, cls in topics.items():
            self.node.create_subscription(cls, t, self.got[t].append, sub_qos(t))


def _open_pose(world: Any) -> tuple[float, float, float]:
    nav = world.nav
    for i, j in zip(*np.nonzero(nav.navigable), strict=True):
        x, y = (float(v) for v in nav.to_world(i, j))
        if all(nav.is_navigable(x + d, y) for d in np.arange(0.05, 1.0, 0.05)):
            return (x, y, 0.0)
    raise AssertionError("no open pose")


def test_sim_bridge_publishes_and_refuses_bad_twist(ros_context: Any) -> None:
    node = _make("sim_bridge_node", ros_context)
    probe = Probe(ros_context, {"/odom": Odometry, "/camera/depth/image_raw": Image,
                                "/esc/status": Status})
    pub = probe.node.create_publisher(Twist, "/cmd_vel", pub_qos("/cmd_vel"))
    with spinning(ros_context, node, probe.node) as ex:
        node.world.pose = _open_pose(node.world)  # 1 m of free floor ahead
        n_odom = len(probe.got["/odom"])
        assert spin_until(ex, lambda: len(probe.got["/odom"]) >= n_odom + 2, 10.0)
        depth = convert.image_to_array(probe.got["/camera/depth/image_raw"][-1], ("32FC1",))
        assert depth.shape == (48, 64) and np.isfinite(depth).all()
        assert depth.max() <= 5.0 + 1e-5
        before = convert.odometry_to_pose2d(probe.got["/odom"][-1])
        bad = Twist()
        bad.linear.x = math.nan
        for _ in range(3):
            pub.publish(bad)
            ex.spin_once(timeout_sec=0.05)
        assert spin_until(ex, lambda: any("NaN" in s.message for s in probe.got["/esc/status"]),
                          5.0)
        absurd = Twist()
        absurd.linear.x = 1e6
        for _ in range(3):
            pub.publish(absurd)
            ex.spin_once(timeout_sec=0.05)
        assert spin_until(ex, lambda: any("absurd" in s.message
                                          for s in probe.got["/esc/status"]), 5.0)
        after = convert.odometry_to_pose2d(probe.got["/odom"][-1])
        assert after == before
        good = Twist()
        good.linear.x = 1.0  # 0.1 m per 0.1 s step
        n0 = len(probe.got["/odom"])

        def moved() -> bool:
            pub.publish(good)
            return len(probe.got["/odom"]) > n0 + 2 and convert.odometry_to_pose2d(
                probe.got["/odom"][-1])[0] > before[0] + 0.05

        assert spin_until(ex, moved, 10.0)
        # The reset service places the robot, and refuses a pose inside a wall.
        client = probe.node.create_client(ResetEpisode, "/sim/reset_episode")
        assert client.wait_for_service(timeout_sec=5.0)
        x0, y0, _ = node.world.default_start()
        fut = client.call_async(ResetEpisode.Request(house_seed=0, start_x=x0, start_y=y0))
        assert spin_until(ex, fut.done, 5.0)
        assert fut.result().success, fut.result().message
        wall = node.world.house.walls[0].center
        fut = client.call_async(ResetEpisode.Request(house_seed=0, start_x=wall[0],
                                                     start_y=wall[1]))
        assert spin_until(ex, fut.done, 5.0)
        assert not fut.result().success and "navigable floor" in fut.result().message
        # Found by esc bench fuzz: a start 1e308 m away in another house was accepted, which
        # cancelled the running episode. Refused now, and a refused reset changes nothing.
        for req in (ResetEpisode.Request(house_seed=7, start_x=1e308, start_y=0.0),
                    ResetEpisode.Request(house_seed=7, start_x=500.0, start_y=0.0)):
            fut = client.call_async(req)
            assert spin_until(ex, fut.done, 10.0)
            assert not fut.result().success, fut.result().message
            assert node.world.house.seed == 0


def _call(ex: Any, client: Any, req: Any) -> Any:
    assert client.wait_for_service(timeout_sec=5.0)
    fut = client.call_async(req)
    assert spin_until(ex, fut.done, 20.0)
    return fut.result()


def test_sim_bridge_runs_an_episode_and_reports_metrics(ros_context: Any) -> None:
    from std_srvs.srv import Trigger

    from esc.sim.episodes import load_split
    from esc_interfaces.msg import EpisodeMetrics, InstanceTable

    ep = load_split("smoke")[0]
    node = _make("sim_bridge_node", ros_context)
    probe = Probe(ros_context, {"/sim/episode_metrics": EpisodeMetrics,
                                "/sim/semantic/instance_table": InstanceTable,
                                "/sim/semantic/instances": Image, "/odom": Odometry})
    reset = probe.node.create_client(ResetEpisode, "/sim/reset_episode")
    stop = probe.node.create_client(Trigger, "/sim/stop")
    with spinning(ros_context, node, probe.node) as ex:
        bad = _call(ex, reset, ResetEpisode.Request(split="smoke", episode_id="no-such"))
        assert not bad.success and "no episode" in bad.message
        ok = _call(ex, reset, ResetEpisode.Request(split="smoke", episode_id=ep.episode_id))
        assert ok.success, ok.message
        assert (ok.goal, ok.house_seed) == (ep.goal, ep.house_seed)
        assert spin_until(ex, lambda: any(t.house_seed == ep.house_seed
                                          for t in probe.got["/sim/semantic/instance_table"]),
                          10.0)
        table = probe.got["/sim/semantic/instance_table"][-1]
        assert ep.goal in table.categories and len(table.ids) == len(table.rooms)
        assert spin_until(ex, lambda: bool(probe.got["/sim/semantic/instances"]), 5.0)
        assert probe.got["/sim/semantic/instances"][-1].encoding == "32SC1"
        res = _call(ex, stop, Trigger.Request())
        assert res.success
        assert spin_until(ex, lambda: bool(probe.got["/sim/episode_metrics"]), 5.0)
        m = probe.got["/sim/episode_metrics"][-1]
        assert (m.episode_id, m.reason, m.success) == (ep.episode_id, "stopped", False)
        assert m.d0_m == pytest.approx(ep.d0_m, abs=1e-3) and m.spl == 0.0
        again = _call(ex, stop, Trigger.Request())
        assert not again.success  # no episode running any more


@pytest.mark.parametrize("budget_from", ["first_action", "start"])
def test_a_realtime_episode_counts_its_steps_from_the_robots_first_action(
        ros_context: Any, budget_from: str) -> None:
    """Issue 31: live, the simulator ticks from its start; a graph still starting up (a
    prior computed in 37 s on a loaded machine) spent the whole 500-step budget before the
    robot moved. ``budget_from: first_action`` counts from the first move or turn (Habitat
    counts actions); ``start``, the old behaviour, from the first frame."""
    from esc.sim.episodes import load_split
    from esc_interfaces.msg import EpisodeMetrics, NavAction

    ep = load_split("smoke")[0]
    node = _make("sim_bridge_node", ros_context, [Parameter("rate_hz", value=20.0),
                                                   Parameter("max_steps", value=6),
                                                   Parameter("budget_from", value=budget_from)])
    probe = Probe(ros_context, {"/sim/episode_metrics": EpisodeMetrics})
    reset = probe.node.create_client(ResetEpisode, "/sim/reset_episode")
    act = probe.node.create_publisher(NavAction, "/esc/action", pub_qos("/esc/action"))
    cmd = probe.node.create_publisher(Twist, "/cmd_vel", pub_qos("/cmd_vel"))
    with spinning(ros_context, node, probe.node) as ex:
        ok = _call(ex, reset, ResetEpisode.Request(split="smoke", episode_id=ep.episode_id))
        assert ok.success, ok.message
        ended = spin_until(ex, lambda: bool(probe.got["/sim/episode_metrics"]), 1.5)  # 30 ticks
        if budget_from == "start":
            assert ended and probe.got["/sim/episode_metrics"][-1].reason == "max_steps"
            return
        assert not ended  # no action yet: no step counted
        cmd.publish(Twist())  # standing still is no action either
        assert not spin_until(ex, lambda: bool(probe.got["/sim/episode_metrics"]), 0.5)
        act.publish(convert.nav_action_msg(NavAction.TURN_LEFT))
        assert spin_until(ex, lambda: bool(probe.got["/sim/episode_metrics"]), 5.0)
    m = probe.got["/sim/episode_metrics"][-1]
    assert (m.reason, m.steps) == ("max_steps", 6)


def _lockstep_trace(ctx: Any, commands: list[tuple[float, float]]) -> list[tuple[float, ...]]:
    node = _make("sim_bridge_node", ctx, [Parameter("mode", value="lockstep"),
                                          Parameter("house_seed", value=4)])
    probe = Probe(ctx, {"/odom": Odometry})
    pub = probe.node.create_publisher(Twist, "/cmd_vel", pub_qos("/cmd_vel"))
    with spinning(ctx, node, probe.node) as ex:
        assert spin_until(ex, lambda: pub.get_subscription_count() > 0, 5.0)

        def stepped() -> int:  # the simulator's steps so far: its /odom stamps, 0.1 s a step
            return max((convert.time_to_ns(o.header.stamp) for o in probe.got["/odom"]),
                       default=0) // 100_000_000

        for k, (v, w) in enumerate(commands):
            cmd = Twist()
            cmd.linear.x, cmd.angular.z = v, w
            pub.publish(cmd)
            assert spin_until(ex, lambda k=k: stepped() >= k + 1, 10.0)  # one step per answer
        poses = [tuple(round(v, 9) for v in convert.odometry_to_pose2d(o))
                 for o in probe.got["/odom"]]
        stamps = sorted({convert.time_to_ns(o.header.stamp) for o in probe.got["/odom"]})
    assert stamps[-1] == len(commands) * 100_000_000  # /clock advanced once per step
    return sorted(set(poses), key=poses.index)


def test_lockstep_gives_the_same_poses_twice(ros_context: Any) -> None:
    rng = np.random.default_rng(1)
    commands = [(float(rng.uniform(0, 2.5)), float(rng.uniform(-3, 3))) for _ in range(25)]
    first = _lockstep_trace(ros_context, commands)
    second = _lockstep_trace(ros_context, commands)
    assert first == second and len(first) > 10


def _semantic_frame(stamp_ns: int) -> tuple[Image, Image, Image, Any]:
    """A 48x64 bathroom: walls, floor below row 30, a toilet (id 5) in rows 10:30, cols 20:40."""
    from esc_interfaces.msg import InstanceTable

    ids = np.full((48, 64), 2000, np.int32)
    ids[30:] = 1000
    ids[10:30, 20:40] = 5
    t = convert.ns_to_time(stamp_ns)
    rgb = convert.array_to_image(np.zeros((48, 64, 3), np.uint8), "rgb8", t, "cam")
    depth = convert.array_to_image(np.full((48, 64), 2.0, np.float32), "32FC1", t, "cam")
    sem = convert.array_to_image(ids, "32SC1", t, "cam")
    table = InstanceTable(house_seed=1, ids=[5, 1000, 2000],
                          categories=["toilet", "floor", "wall"],
                          rooms=["bathroom_1"] * 3, room_types=["bathroom"] * 3)
    return rgb, depth, sem, table


def test_perception_grounds_the_sim_frame_and_survives_bad_frames(ros_context: Any) -> None:
    from esc_interfaces.msg import InstanceTable

    node = _make("perception_node", ros_context, [Parameter("sim.noise", value="perfect"),
                                                  Parameter("sim.min_pixels", value=10)])
    assert (node.detector.noise.level, node.detector.noise.min_pixels) == ("perfect", 10)
    probe = Probe(ros_context, {"/esc/detections/objects": Detection2DArray,
                                "/esc/detections/rooms": Detection2DArray,
                                "/esc/detections/info": DetectionInfo,
                                "/esc/status": Status})
    pubs = {t: probe.node.create_publisher(cls, t, pub_qos(t)) for t, cls in (
        ("/camera/color/image_raw", Image), ("/camera/depth/image_raw", Image),
        ("/sim/semantic/instances", Image), ("/sim/semantic/instance_table", InstanceTable),
        ("/esc/goal", String))}
    with spinning(ros_context, node, probe.node) as ex:
        pubs["/esc/goal"].publish(String(data="Washing Machine"))
        assert spin_until(ex, lambda: "washing machine" in node.object_phrases, 5.0)
        bad = convert.array_to_image(np.zeros((4, 4), np.float32), "32FC1",
                                     convert.ns_to_time(1), "cam")
        rgb, depth, sem, table = _semantic_frame(7_000_000_000)
        pubs["/sim/semantic/instance_table"].publish(table)

        def refused() -> bool:  # alone: a camera subscriber keeps only the newest frame
            pubs["/camera/color/image_raw"].publish(bad)
            return any(s.level == Status.ERROR and "encoding" in s.message
                       for s in probe.got["/esc/status"])

        assert spin_until(ex, refused, 10.0)

        def sent() -> bool:
            for t, m in (("/sim/semantic/instances", sem), ("/camera/depth/image_raw", depth),
                         ("/camera/color/image_raw", rgb)):
                pubs[t].publish(m)
            return bool(probe.got["/esc/detections/objects"]) and bool(
                probe.got["/esc/detections/rooms"])

        assert spin_until(ex, sent, 15.0)
        out = probe.got["/esc/detections/objects"][-1]
        assert out.header.stamp.sec == 7
        assert spin_until(ex, lambda: bool(probe.got["/esc/detections/info"]), 5.0)
        info = probe.got["/esc/detections/info"][-1]  # latched: what the class ids mean
        assert "washing machine" in info.object_phrases and "bathroom" in info.room_phrases
        assert (info.backend, info.goal, info.header.frame_id) == ("sim", "washing machine",
                                                                   out.header.frame_id)
        [toilet] = out.detections
        assert toilet.results[0].hypothesis.class_id == "toilet"
        assert toilet.results[0].hypothesis.score >= 0.61
        assert (toilet.bbox.center.position.x, toilet.bbox.center.position.y,
                toilet.bbox.size_x, toilet.bbox.size_y) == (30.0, 20.0, 20.0, 20.0)
        assert toilet.id == ""  # the simulator's instance ids are never published
        rooms = probe.got["/esc/detections/rooms"][-1]
        assert [d.results[0].hypothesis.class_id for d in rooms.detections] == ["bathroom"]


def test_perception_reports_a_missing_model_and_stays_up(ros_context: Any,
                                                         tmp_path: Any) -> None:
    node = _make("perception_node", ros_context, [
        Parameter("backend", value="transformers"),
        Parameter("model", value=str(tmp_path / "no-such-model"))])
    probe = Probe(ros_context, {"/esc/status": Status, "/esc/detections/objects":
                                Detection2DArray})
    img_pub = probe.node.create_publisher(Image, "/camera/color/image_raw",
                                          pub_qos("/camera/color/image_raw"))
    with spinning(ros_context, node, probe.node) as ex:
        assert node.detector is None and node.status.phase == "failed"
        img = convert.array_to_image(np.zeros((8, 8, 3), np.uint8), "rgb8",
                                     convert.ns_to_time(5), "cam")
        img_pub.publish(img)
        spin_until(ex, lambda: False, 0.5)
        assert probe.got["/esc/detections/objects"] == []
        assert node.context.ok()


def test_reasoning_latches_both_tables_for_a_late_subscriber(ros_context: Any) -> None:
    node = _make("reasoning_node", ros_context)
    pub_node = Node("goal_pub", context=ros_context)
    goal_pub = pub_node.create_publisher(String, "/esc/goal", pub_qos("/esc/goal"))
    with spinning(ros_context, node, pub_node) as ex:
        goal_pub.publish(String(data=""))  # empty goal: error, no tables
        goal_pub.publish(String(data="toilet"))
        spin_until(ex, lambda: False, 1.5)
        late = Probe(ros_context, {"/esc/prior": PriorTable})  # subscribes after publication
        ex.add_node(late.node)
        assert spin_until(ex, lambda: len(late.got["/esc/prior"]) == 2, 5.0)
        kinds = {t.kind: t for t in late.got["/esc/prior"]}
        assert set(kinds) == {"object", "room"}
        assert "toilet" not in kinds["object"].labels
        assert len(kinds["room"].labels) == 9
        assert all(0.0 <= s <= 1.0 for t in kinds.values() for s in t.scores)
        late.node.destroy_node()


def test_reasoning_keeps_the_last_good_tables_when_the_backend_fails(ros_context: Any,
                                                                     tmp_path: Any) -> None:
    table = tmp_path / "prior.yaml"
    rooms = ", ".join(f"{r}: {0.9 if r == 'bathroom' else 0.1}" for r in
                      NODES["reasoning_node"][1]().room_candidates)
    objs = ", ".join(f"{o}: 0.5" for o in NODES["reasoning_node"][1]().object_candidates)
    table.write_text(f"toilet:\n  room: {{{rooms}}}\n  object: {{{objs}}}\n")
    node = _make("reasoning_node", ros_context, [Parameter("backend", value="table"),
                                                 Parameter("model", value=str(table))])
    probe = Probe(ros_context, {"/esc/status": Status})
    goal_pub = probe.node.create_publisher(String, "/esc/goal", pub_qos("/esc/goal"))
    with spinning(ros_context, node, probe.node) as ex:
        goal_pub.publish(String(data="toilet"))
        assert spin_until(ex, lambda: any("rooms bathroom 0.90" in s.message
                                          for s in probe.got["/esc/status"]), 5.0)
        goal_pub.publish(String(data="bed"))  # not in the table: the backend fails
        assert spin_until(ex, lambda: any(s.level == Status.ERROR and "'bed'" in s.message
                                          for s in probe.got["/esc/status"]), 5.0)
        goal_pub.publish(String(data="!!!"))  # absurd
        assert spin_until(ex, lambda: any(s.level == Status.ERROR and "no letters" in s.message
                                          for s in probe.got["/esc/status"]), 5.0)
        late = Probe(ros_context, {"/esc/prior": PriorTable})
        ex.add_node(late.node)
        assert spin_until(ex, lambda: len(late.got["/esc/prior"]) == 2, 5.0)
        assert {t.goal for t in late.got["/esc/prior"]} == {"toilet"}  # the last good tables
        assert {t.backend for t in late.got["/esc/prior"]} == {"table"}
        assert node.context.ok()
        late.node.destroy_node()


def test_mapping_builds_the_map_from_depth_and_survives_bad_frames(ros_context: Any) -> None:
    from esc.camera import CameraIntrinsics
    from esc_interfaces.msg import FrontierArray

    node = _make("mapping_node", ros_context, [Parameter("size_m", value=10.0),
                                               Parameter("origin_x_m", value=-5.0),
                                               Parameter("origin_y_m", value=-5.0)])
    probe = Probe(ros_context, {"/esc/map": OccupancyGrid, "/esc/frontiers": FrontierArray,
                                "/esc/status": Status})
    helper = Node("h", context=ros_context)
    depth_pub = helper.create_publisher(Image, "/camera/depth/image_raw",
                                        pub_qos("/camera/depth/image_raw"))
    info_pub = helper.create_publisher(CameraInfo, "/camera/camera_info",
                                       pub_qos("/camera/camera_info"))
    odom_pub = helper.create_publisher(Odometry, "/odom", pub_qos("/odom"))
    k = CameraIntrinsics.from_hfov(64, 48, 79.0)
    # The floor seen by a level camera 0.88 m up: rows below the centre hit it at z = 0.
    depth = np.full((48, 64), np.nan, np.float32)
    for v in range(30, 48):
        depth[v, :] = 0.88 * k.fy / (v - k.cy)
    depth[28, 5] = np.inf  # bad pixels must not hurt
    with spinning(ros_context, node, probe.node, helper) as ex:
        def send(stamp_s: int, img: Any, info: bool = True, odom: bool = True,
                 x: float = 0.0) -> None:
            stamp = convert.ns_to_time(stamp_s * 1_000_000_000)
            if odom:
                odom_pub.publish(convert.odometry_msg(x, 0.0, 0.0, 0.0, 0.0, stamp))
            if info:
                info_pub.publish(convert.camera_info_msg(k, stamp, "cam"))
            img.header.stamp = stamp
            depth_pub.publish(img)

        def mapped() -> bool:
            send(3, convert.array_to_image(depth, "32FC1", convert.ns_to_time(0), "cam"))
            return bool(probe.got["/esc/map"])

        assert spin_until(ex, mapped, 10.0)
        grid_msg = probe.got["/esc/map"][-1]
        assert grid_msg.header.stamp.sec == 3 and grid_msg.header.frame_id == "map"
        grid = convert.msg_to_grid(grid_msg)
        assert (grid.shape) == (200, 200)
        i = int((0.0 + 5.0) / 0.05)  # the row of cells along the robot's heading (y = 0)
        ahead = grid[i, int(6.45 / 0.05):int(9.6 / 0.05)]  # x in [1.45, 4.6] m: seen floor
        assert (ahead == 0).sum() >= 15 and not (ahead == 100).any()
        assert (grid[i, int(10.0 / 0.05):] == -1).all()  # beyond 5 m: never seen
        assert spin_until(ex, lambda: any(m.frontiers for m in probe.got["/esc/frontiers"]), 5.0)
        f = next(m for m in probe.got["/esc/frontiers"] if m.frontiers).frontiers[0]
        assert math.isfinite(f.path_distance_m) and f.candidate
        # Bad frames: a wrong encoding, a size that disagrees with camera_info, and millimetres.
        n_maps = len(probe.got["/esc/map"])
        send(4, convert.array_to_image(np.zeros((48, 64, 3), np.uint8), "rgb8",
                                       convert.ns_to_time(0), "cam"))
        send(5, convert.array_to_image(np.zeros((10, 10), np.float32), "32FC1",
                                       convert.ns_to_time(0), "cam"))
        # Both refused as bad input (the wrong encoding, the size that disagrees), each said
        # as an error that names the problem.
        assert spin_until(ex, lambda: node.status.stats.drops.counts().get("bad_input") == 2,
                          5.0), node.status.stats.drops.counts()
        assert spin_until(ex, lambda: sum(s.level == Status.ERROR and "dropped a depth frame"
                                          in s.message for s in probe.got["/esc/status"]) == 2,
                          5.0)
        mm = np.nan_to_num(depth * 1000.0, nan=0.0, posinf=0.0).astype(np.uint16)
        def mapped_mm() -> bool:  # re-sent: depth may overtake its odometry on the wire
            send(6, convert.array_to_image(mm, "16UC1", convert.ns_to_time(0), "cam"))
            return any(m.header.stamp.sec == 6 for m in probe.got["/esc/map"][n_maps:])

        assert spin_until(ex, mapped_mm, 10.0)
        again = convert.msg_to_grid(next(m for m in probe.got["/esc/map"]
                                         if m.header.stamp.sec == 6))
        assert (again == grid).all()  # the same floor in metres or millimetres
        assert not any("edge" in s.message for s in probe.got["/esc/status"])

        # 0.3 m from the map's +x edge: said once, as an error.
        send(7, convert.array_to_image(depth, "32FC1", convert.ns_to_time(0), "cam"), x=4.7)
        assert spin_until(ex, lambda: any("edge of the map [-5, 5]" in s.message
                                          for s in probe.got["/esc/status"]), 10.0)
        said = [s for s in probe.got["/esc/status"] if "edge of the map" in s.message]
        assert said[0].level == Status.ERROR and "origin_x_m" in said[0].message


def _planner_inputs(pubs: dict[str, Any], stamp_ns: int, room_cells: int = 400) -> None:
    """Odometry and the three maps of one step: a 1 m x 1 m free, fully known map."""
    from esc_interfaces.msg import FrontierArray

    t = convert.ns_to_time(stamp_ns)
    grid = convert.grid_to_msg(np.zeros((20, 20), np.int8), 0.05, (-0.5, -0.5), t)
    sem = SemanticMap(header=grid.header, info=grid.info, room_labels=["kitchen"],
                      room_ids=bytes(room_cells), room_confidence=bytes(room_cells))
    pubs["/odom"].publish(convert.odometry_msg(0.0, 0.0, 0.0, 0.0, 0.0, t))
    pubs["/esc/map"].publish(grid)
    pubs["/esc/semantic_map"].publish(sem)
    pubs["/esc/frontiers"].publish(FrontierArray(header=grid.header))


def _said(probe: Any, text: str) -> bool:
    """Whether a node said ``text`` on /esc/status (what it tells its users)."""
    return any(text in m.message for m in probe.got["/esc/status"])


def _phase(probe: Any, phase: str) -> bool:
    """Whether a node reported ``phase`` on /esc/status (its state, not its prose)."""
    return any(m.phase == phase for m in probe.got["/esc/status"])


def _planner_pubs(node: Node) -> dict[str, Any]:
    from esc_interfaces.msg import FrontierArray

    return {t: node.create_publisher(cls, t, pub_qos(t)) for t, cls in (
        ("/esc/goal", String), ("/odom", Odometry), ("/esc/map", OccupancyGrid),
        ("/esc/semantic_map", SemanticMap), ("/esc/frontiers", FrontierArray))}


def test_planner_looks_around_then_stops_with_nothing_to_explore(ros_context: Any) -> None:
    node = _make("planner_node", ros_context, [Parameter("method", value="gow"),
                                               Parameter("lockstep", value=True)])
    probe = Probe(ros_context, {"/cmd_vel": Twist, "/esc/status": Status})
    pubs = _planner_pubs(probe.node)
    with spinning(ros_context, node, probe.node) as ex:
        pubs["/esc/goal"].publish(String(data="bed"))
        assert spin_until(ex, lambda: _phase(probe, "look_around"), 5.0)
        for i in range(14):
            _planner_inputs(pubs, (i + 1) * 100_000_000)
            spin_until(ex, lambda i=i: len(probe.got["/cmd_vel"]) > i or _phase(probe, "done"),
                       3.0)
        turns = [c.angular.z * 0.1 for c in probe.got["/cmd_vel"]]
        assert sum(turns) == pytest.approx(2 * math.pi, abs=1e-6)  # one full turn
        assert max(turns) <= math.radians(30) + 1e-9
        # A fully known map has no frontier: STOP.
        assert spin_until(ex, lambda: _phase(probe, "done"), 5.0), \
            [m.message for m in probe.got["/esc/status"]]
        [done] = [m for m in probe.got["/esc/status"] if m.phase == "done"]
        assert done.message == f"STOP: {StopReason.NO_FRONTIER}"


def test_mapping_fuses_detections_into_the_semantic_map(ros_context: Any) -> None:
    from esc.camera import CameraIntrinsics
    from esc_interfaces.msg import SemanticMap

    node = _make("mapping_node", ros_context, [Parameter("size_m", value=10.0),
                                               Parameter("origin_x_m", value=-5.0),
                                               Parameter("origin_y_m", value=-5.0)])
    probe = Probe(ros_context, {"/esc/semantic_map": SemanticMap})
    helper = Node("h", context=ros_context)
    pubs = {t: helper.create_publisher(c, t, pub_qos(t)) for t, c in (
        ("/camera/depth/image_raw", Image), ("/camera/camera_info", CameraInfo),
        ("/odom", Odometry), ("/esc/detections/objects", Detection2DArray),
        ("/esc/detections/rooms", Detection2DArray))}
    k = CameraIntrinsics.from_hfov(64, 48, 79.0)
    depth = np.full((48, 64), np.nan, np.float32)
    for v in range(31, 48):
        depth[v, :] = 0.88 * k.fy / (v - k.cy)  # floor
    depth[10:30, 28:36] = 3.0  # an object 3 m ahead, on the optical axis

    def detections(label: str, box: tuple[float, float, float, float], score: float) -> Any:
        arr = Detection2DArray()
        arr.header.stamp = convert.ns_to_time(2_000_000_000)
        det = Detection2D()
        det.bbox.center.position.x, det.bbox.center.position.y = box[0], box[1]
        # floats: rclpy stores an int given to a float64 field as garbage (5e-324)
        det.bbox.size_x, det.bbox.size_y = float(box[2]), float(box[3])
        hyp = ObjectHypothesisWithPose()
        hyp.hypothesis.class_id, hyp.hypothesis.score = label, score
        det.results.append(hyp)
        arr.detections.append(det)
        return arr

    with spinning(ros_context, node, probe.node, helper) as ex:
        def fused() -> bool:
            stamp = convert.ns_to_time(2_000_000_000)
            pubs["/odom"].publish(convert.odometry_msg(0.0, 0.0, 0.0, 0.0, 0.0, stamp))
            pubs["/camera/camera_info"].publish(convert.camera_info_msg(k, stamp, "cam"))
            pubs["/camera/depth/image_raw"].publish(convert.array_to_image(depth, "32FC1",
                                                                           stamp, "cam"))
            for _ in range(10):  # let the node take all three before the detections
                ex.spin_once(timeout_sec=0.02)
            pubs["/esc/detections/objects"].publish(detections("toilet", (31.5, 20.0, 8, 20),
                                                               0.8))
            pubs["/esc/detections/rooms"].publish(detections("bathroom", (32.0, 40.0, 64, 16),
                                                             0.7))
            return any(m.objects and m.room_labels for m in probe.got["/esc/semantic_map"])

        assert spin_until(ex, fused, 15.0)
        sem = next(m for m in probe.got["/esc/semantic_map"] if m.objects and m.room_labels)
        obj = sem.objects[0]
        assert obj.label == "toilet" and obj.score == pytest.approx(0.8)
        assert (obj.position.x, obj.position.y) == (pytest.approx(3.0, abs=0.05),
                                                    pytest.approx(0.0, abs=0.05))
        assert sem.room_labels == ["bathroom"]
        ids = np.frombuffer(bytes(sem.room_ids), np.uint8)
        conf = np.frombuffer(bytes(sem.room_confidence), np.uint8)
        assert (ids == 1).sum() > 50 and set(conf[ids == 1].tolist()) == {70}


def test_planner_holds_still_on_inconsistent_maps_and_recovers(ros_context: Any) -> None:
    node = _make("planner_node", ros_context, [Parameter("method", value="gow"),
                                               Parameter("lockstep", value=True)])
    probe = Probe(ros_context, {"/cmd_vel": Twist, "/esc/status": Status})
    pubs = _planner_pubs(probe.node)
    with spinning(ros_context, node, probe.node) as ex:
        pubs["/esc/goal"].publish(String(data="toilet"))
        assert spin_until(ex, lambda: _said(probe, "goal 'toilet': looking around"), 5.0)
        _planner_inputs(pubs, 100_000_000, room_cells=7)  # 7 room cells for a 400-cell map
        assert spin_until(ex, lambda: any(s.level == Status.ERROR and "inconsistent" in s.message
                                          for s in probe.got["/esc/status"]), 5.0)
        assert probe.got["/cmd_vel"] and probe.got["/cmd_vel"][-1].angular.z == 0.0
        _planner_inputs(pubs, 200_000_000)  # good data again: the look-around turn starts
        assert spin_until(ex, lambda: any(c.angular.z > 0 for c in probe.got["/cmd_vel"]), 5.0)


@pytest.mark.skipif(not HAVE_TF2, reason="tf2 is not installed")
def test_sim_bridge_executes_discrete_actions_one_step_each(ros_context: Any) -> None:
    """Lockstep: one /esc/action, one step; LOOK_DOWN tilts the camera joint on /tf."""
    from tf2_msgs.msg import TFMessage

    from esc.frames import quaternion_matrix
    from esc_interfaces.msg import NavAction

    node = _make("sim_bridge_node", ros_context, [Parameter("mode", value="lockstep")])
    probe = Probe(ros_context, {"/odom": Odometry, "/tf": TFMessage, "/esc/status": Status})
    pub = probe.node.create_publisher(NavAction, "/esc/action", pub_qos("/esc/action"))
    with spinning(ros_context, node, probe.node) as ex:
        node.world.place(_open_pose(node.world))  # 1 m of free floor ahead
        assert spin_until(ex, lambda: pub.get_subscription_count() > 0, 5.0)

        def act(a: int) -> tuple[float, float, float]:
            n = len(probe.got["/odom"])
            pub.publish(NavAction(action=a))
            assert spin_until(ex, lambda: len(probe.got["/odom"]) > n, 5.0)
            ex.spin_once(timeout_sec=0.2)
            assert len(probe.got["/odom"]) == n + 1  # exactly one step
            return convert.odometry_to_pose2d(probe.got["/odom"][-1])

        x0, y0, yaw0 = node.world.pose
        assert act(NavAction.MOVE_FORWARD) == pytest.approx((x0 + 0.25, y0, yaw0), abs=1e-6)
        assert act(NavAction.TURN_LEFT)[2] == pytest.approx(yaw0 + math.radians(30), abs=1e-6)
        act(NavAction.LOOK_DOWN)
        mount = next(t for m in reversed(probe.got["/tf"]) for t in m.transforms
                     if t.child_frame_id == "camera_link")
        q = mount.transform.rotation
        r = quaternion_matrix(q.x, q.y, q.z, q.w)
        assert math.degrees(math.atan2(-r[2, 0], r[0, 0])) == pytest.approx(30.0, abs=1e-6)
        assert mount.transform.translation.z == pytest.approx(0.88)
        n = len(probe.got["/odom"])
        pub.publish(NavAction(action=9))
        assert spin_until(ex, lambda: any("unknown /esc/action 9" in s.message
                                          for s in probe.got["/esc/status"]), 5.0)
        assert len(probe.got["/odom"]) == n  # no step
