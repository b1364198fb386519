"""TF in the graph: the simulator's tree, mapping's camera pose from tf2 (on time, late, missing,
jumping, unconnected) and the planner's pose in map. Real rclpy nodes, a real tf2 buffer."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from helpers import spin_until, spinning

from esc.camera import CameraIntrinsics
from esc.frames import (
    BASE_FRAME,
    CAMERA_LINK,
    LINK_R_OPTICAL,
    MAP_FRAME,
    ODOM_FRAME,
    OPTICAL_FRAME,
    CameraMount,
    planar_T,
)
from esc.ros.tf import HAVE_TF2

pytestmark = [pytest.mark.ros,
              pytest.mark.skipif(not HAVE_TF2, reason="tf2_ros is not installed (no ROS 2 "
                                 "install and no ../shared/vendor build)")]

if HAVE_TF2:
    from nav_msgs.msg import OccupancyGrid, Odometry
    from rclpy.node import Node
    from rclpy.parameter import Parameter
    from sensor_msgs.msg import CameraInfo, Image
    from tf2_msgs.msg import TFMessage

    from esc.ros import convert
    from esc.ros.qos import pub_qos, sub_qos
    from esc.ros.tf import TfInput
    from esc_interfaces.msg import Status

S = 1_000_000_000  # ns per second
MOUNT = (1.25, 0.30, 20.0)  # height, forward offset, tilt: none of them the defaults


def _tree(mount: Any, stamp_ns: int = 0) -> Any:
    link_t_opt = np.eye(4)
    link_t_opt[:3, :3] = LINK_R_OPTICAL
    t = convert.ns_to_time(stamp_ns)
    return TFMessage(transforms=[
        convert.matrix_to_transform(np.eye(4), MAP_FRAME, ODOM_FRAME, t),
        convert.matrix_to_transform(mount.base_T_link(), BASE_FRAME, CAMERA_LINK, t),
        convert.matrix_to_transform(link_t_opt, CAMERA_LINK, OPTICAL_FRAME, t)])


def _base(x: float, y: float, yaw: float, stamp_ns: int) -> Any:
    return TFMessage(transforms=[convert.matrix_to_transform(
        planar_T(x, y, yaw), ODOM_FRAME, BASE_FRAME, convert.ns_to_time(stamp_ns))])


def _statuses(got: list[Any], text: str) -> list[Any]:
    return [s for s in got if text in s.message]


def _said(ex: Any, got: list[Any], text: str) -> bool:
    """True once a status line with ``text`` has arrived (within 3 s)."""
    return spin_until(ex, lambda: bool(_statuses(got, text)), 3.0)


# -- the simulator's tree -----------------------------------------------------------------
def test_sim_publishes_the_rep105_tree_and_optical_frame_ids(ros_context: Any) -> None:
    from esc_sim_bridge.sim_bridge_node import SimBridgeNode

    h, fwd, pitch = MOUNT
    sim = SimBridgeNode(context=ros_context, parameter_overrides=[
        Parameter("image_width", value=64), Parameter("image_height", value=48),
        Parameter("mode", value="lockstep"), Parameter("camera_height_m", value=h),
        Parameter("camera_forward_m", value=fwd), Parameter("camera_pitch_deg", value=pitch)])
    probe = Node("probe", context=ros_context)
    tf = TfInput(probe, max_jump_m=1.0)
    images: list[Any] = []
    infos: list[Any] = []
    probe.create_subscription(Image, "/camera/depth/image_raw", images.append,
                              sub_qos("/camera/depth/image_raw"))
    probe.create_subscription(CameraInfo, "/camera/camera_info", infos.append,
                              sub_qos("/camera/camera_info"))
    with spinning(ros_context, sim, probe) as ex:
        def looked() -> bool:
            found = tf.lookup(MAP_FRAME, OPTICAL_FRAME, None).matrix is not None
            return found and bool(images) and bool(infos)

        assert spin_until(ex, looked, 15.0)
        got = tf.lookup(MAP_FRAME, OPTICAL_FRAME, None).matrix
        want = planar_T(*sim.world.pose) @ CameraMount(h, fwd, pitch).base_T_optical()
        np.testing.assert_allclose(got, want, atol=1e-9)
        assert tf.frames() == {MAP_FRAME, ODOM_FRAME, BASE_FRAME, CAMERA_LINK, OPTICAL_FRAME}
        assert images[-1].header.frame_id == OPTICAL_FRAME == infos[-1].header.frame_id


def test_camera_mount_given_only_in_tf_maps_right(ros_context: Any) -> None:
    """The simulated camera sits higher, further forward and tilted down; mapping keeps its
    default camera parameters and must take the mount from /tf_static."""
    from esc_mapping.mapping_node import MappingNode
    from esc_sim_bridge.sim_bridge_node import SimBridgeNode

    from esc.eval.scenes import mapping_for_sim
    from esc.mapping.config import MappingConfig
    from esc.mapping.mapper import Mapper

    h, fwd, pitch = MOUNT
    sim = SimBridgeNode(context=ros_context, parameter_overrides=[
        Parameter("image_width", value=160), Parameter("image_height", value=120),
        Parameter("mode", value="lockstep"), Parameter("camera_height_m", value=h),
        Parameter("camera_forward_m", value=fwd), Parameter("camera_pitch_deg", value=pitch)])
    mapping = MappingNode(context=ros_context, parameter_overrides=[
        Parameter("publish_period_s", value=0.0)])
    assert (mapping.config.camera_height_m, mapping.config.camera_pitch_deg,
            mapping.config.camera_forward_m) == (0.88, 0.0, 0.0)
    probe = Node("probe", context=ros_context)
    maps: list[Any] = []
    probe.create_subscription(OccupancyGrid, "/esc/map", maps.append, sub_qos("/esc/map"))
    with spinning(ros_context, sim, mapping, probe) as ex:
        assert spin_until(ex, lambda: bool(maps), 20.0)
        _rgb, depth, _ = sim.world.render()
        pose, k = sim.world.pose, sim.world.intrinsics
    got = convert.msg_to_grid(maps[-1])

    def grid(cfg: MappingConfig) -> Any:
        m = Mapper(cfg)
        m.update(depth, k, pose)
        return m.grid()

    right = grid(mapping_for_sim(MappingConfig(), sim.config))
    wrong = grid(MappingConfig())  # the default mount: what parameters alone would give
    known = (right != -1) | (got != -1)
    assert known.sum() > 500
    agree_right = float((got == right)[known].mean())
    agree_wrong = float((got == wrong)[known | (wrong != -1)].mean())
    assert agree_right > 0.999, agree_right
    assert agree_wrong < 0.9, agree_wrong  # the test can tell a wrong mount


# -- mapping on TF that is late, missing, jumping, unconnected ------------------------------
def _floor_depth(k: Any, height_m: float) -> Any:
    depth = np.full((k.height, k.width), np.nan, np.float32)
    for v in range(int(k.cy) + 2, k.height):
        depth[v, :] = height_m * k.fy / (v - k.cy)  # floor seen by a level camera
    return depth


class _Feed:
    """Publishes what a robot driver would: depth, camera_info, odometry and TF."""

    def __init__(self, ctx: Any) -> None:
        self.node = Node("feed", context=ctx)
        self.k = CameraIntrinsics.from_hfov(64, 48, 79.0)
        self.depth = _floor_depth(self.k, 0.88)
        self.pubs = {t: self.node.create_publisher(c, t, pub_qos(t)) for t, c in (
            ("/camera/depth/image_raw", Image), ("/camera/camera_info", CameraInfo),
            ("/odom", Odometry), ("/tf", TFMessage), ("/tf_static", TFMessage))}
        self.status: list[Any] = []
        self.node.create_subscription(Status, "/esc/status", self.status.append,
                                      sub_qos("/esc/status"))
        self.maps: list[int] = []  # stamps of the /esc/map messages, ns
        self.node.create_subscription(
            OccupancyGrid, "/esc/map",
            lambda m: self.maps.append(m.header.stamp.sec * S + m.header.stamp.nanosec),
            sub_qos("/esc/map"))

    def mapped(self) -> int:
        """Stamp of the newest frame mapping published maps for (-1: none yet), ns."""
        return max(self.maps, default=-1)

    def prime(self, ex: Any, node: Any) -> None:
        """camera_info first, as a driver's latched or periodic one would be there."""
        info = convert.camera_info_msg(self.k, convert.ns_to_time(0), OPTICAL_FRAME)
        assert spin_until(ex, lambda: bool(self.pubs["/camera/camera_info"].publish(info))
                          or node.intrinsics is not None, 5.0)

    def frame(self, stamp_ns: int, frame_id: str = OPTICAL_FRAME, x: float = 0.0) -> None:
        t = convert.ns_to_time(stamp_ns)
        self.pubs["/odom"].publish(convert.odometry_msg(x, 0.0, 0.0, 0.0, 0.0, t))
        self.pubs["/camera/camera_info"].publish(convert.camera_info_msg(self.k, t, frame_id))
        self.pubs["/camera/depth/image_raw"].publish(
            convert.array_to_image(self.depth, "32FC1", t, frame_id))


def _mapping(ctx: Any, **params: Any) -> Any:
    from esc_mapping.mapping_node import MappingNode

    base = {"size_m": 10.0, "origin_x_m": -5.0, "origin_y_m": -5.0, "publish_period_s": 0.0,
            "tf_timeout_s": 0.3}
    base.update(params)
    return MappingNode(context=ctx, parameter_overrides=[Parameter(k, value=v)
                                                         for k, v in base.items()])


def test_mapping_on_tf_late_missing_and_jumping(ros_context: Any) -> None:
    node = _mapping(ros_context)
    feed = _Feed(ros_context)
    drops = node.status.stats.drops
    with spinning(ros_context, node, feed.node) as ex:
        feed.prime(ex, node)
        feed.pubs["/tf_static"].publish(_tree(CameraMount()))
        # On time: TF first, then the frame.
        feed.pubs["/tf"].publish(_base(0.0, 0.0, 0.0, 1 * S))
        feed.frame(1 * S)
        assert spin_until(ex, lambda: feed.mapped() == 1 * S, 5.0)
        assert _said(ex, feed.status, "camera pose from TF")
        # Late (within tf_timeout_s): the frame waits for its transform, then is mapped.
        feed.frame(2 * S)
        spin_until(ex, lambda: False, 0.1)
        assert feed.mapped() == 1 * S
        feed.pubs["/tf"].publish(_base(0.0, 0.0, 0.0, 2 * S))
        assert spin_until(ex, lambda: feed.mapped() == 2 * S, 5.0)
        # Missing: dropped after tf_timeout_s, with a status line; never mapped.
        feed.frame(3 * S)
        assert spin_until(ex, lambda: drops.counts().get("tf_late", 0) == 1, 5.0)
        assert feed.mapped() == 2 * S
        assert _said(ex, feed.status, "did not arrive within tf_timeout_s")
        # A jump: base_link moves 5 m between two transforms. The frame between them is
        # dropped; the frame after it is mapped on cleared maps (like an odometry jump).
        feed.pubs["/tf"].publish(_base(0.0, 0.0, 0.0, 4 * S))
        feed.pubs["/tf"].publish(_base(5.0, 0.0, 0.0, 4 * S + S // 5))
        spin_until(ex, lambda: False, 0.2)
        feed.frame(4 * S + S // 10)
        assert spin_until(ex, lambda: drops.counts().get("tf_jump", 0) == 1, 5.0)
        assert _said(ex, feed.status, "inside a jump")
        feed.frame(4 * S + S // 5)  # TF is back: mapping resumes
        assert spin_until(ex, lambda: feed.mapped() == 4 * S + S // 5, 5.0)
        assert _said(ex, feed.status, "jumped 5.00 m")
        assert node.mapper.last_pose is not None and node.mapper.last_pose[0] == \
            pytest.approx(5.0)


def test_mapping_without_any_tf_falls_back_to_odometry_and_says_so(ros_context: Any) -> None:
    node = _mapping(ros_context)
    feed = _Feed(ros_context)
    with spinning(ros_context, node, feed.node) as ex:
        feed.prime(ex, node)
        feed.frame(1 * S, x=0.5)
        assert spin_until(ex, lambda: feed.mapped() == 1 * S, 5.0)
        assert _said(ex, feed.status, "no TF on /tf or /tf_static within 0.3 s")
        assert node.mapper.last_pose == pytest.approx((0.5, 0.0, 0.0))


def test_mapping_with_pose_source_tf_waits_for_tf_and_never_guesses(ros_context: Any) -> None:
    node = _mapping(ros_context, pose_source="tf")
    feed = _Feed(ros_context)
    drops = node.status.stats.drops
    with spinning(ros_context, node, feed.node) as ex:
        feed.prime(ex, node)
        feed.frame(1 * S)
        assert spin_until(ex, lambda: drops.counts().get("tf_late", 0) == 1, 5.0)
        assert feed.mapped() == -1


def test_mapping_reports_unconnected_frames_with_the_known_ones(ros_context: Any) -> None:
    node = _mapping(ros_context)
    feed = _Feed(ros_context)
    drops = node.status.stats.drops
    with spinning(ros_context, node, feed.node) as ex:
        feed.prime(ex, node)
        feed.pubs["/tf_static"].publish(_tree(CameraMount()))
        feed.pubs["/tf"].publish(_base(0.0, 0.0, 0.0, 1 * S))
        feed.frame(1 * S, frame_id="front_camera_optical")
        assert spin_until(ex, lambda: drops.counts().get("tf_unconnected", 0) == 1, 5.0)
        assert _said(ex, feed.status, "no transform between")
        [line] = _statuses(feed.status, "no transform between the frames")
        assert line.level == Status.ERROR and "front_camera_optical" in line.message
        assert "known frames: base_link, camera_color_optical_frame" in line.message


def test_mapping_refuses_a_bad_frame_name_at_start(ros_context: Any) -> None:
    from esc.frames import FrameError

    with pytest.raises(FrameError, match="map_frame '/map' is not a tf2 frame id"):
        _mapping(ros_context, map_frame="/map")


# -- the planner's pose in map -------------------------------------------------------------
def test_planner_pose_is_the_odometry_moved_into_map_by_tf(ros_context: Any) -> None:
    from esc_planner.planner_node import PlannerNode

    node = PlannerNode(context=ros_context)
    feed = _Feed(ros_context)
    with spinning(ros_context, node, feed.node) as ex:
        # No TF yet (auto): the odometry pose is taken as the map pose, and said.
        feed.pubs["/odom"].publish(convert.odometry_msg(1.0, 0.0, 0.0, 0.0, 0.0,
                                                        convert.ns_to_time(S)))
        assert spin_until(ex, lambda: node.pose is not None, 5.0)
        assert node.pose == pytest.approx((1.0, 0.0, 0.0))
        assert spin_until(ex, lambda: bool(_statuses(feed.status, "no TF yet")), 5.0)
        # A localisation that puts odom at (2, 1), turned 90 deg, in map.
        tree = _tree(CameraMount())
        tree.transforms[0] = convert.matrix_to_transform(
            planar_T(2.0, 1.0, math.pi / 2), MAP_FRAME, ODOM_FRAME, convert.ns_to_time(0))
        feed.pubs["/tf_static"].publish(tree)

        def moved() -> bool:
            feed.pubs["/odom"].publish(convert.odometry_msg(1.0, 0.0, 0.0, 0.0, 0.0,
                                                            convert.ns_to_time(2 * S)))
            return node.pose is not None and abs(node.pose[0] - 2.0) < 1e-6

        assert spin_until(ex, moved, 5.0)
        assert node.pose == pytest.approx((2.0, 2.0, math.pi / 2))
        assert _said(ex, feed.status, "robot pose in map from TF map -> odom")


def test_a_half_built_listener_is_collected_without_an_error(ros_context: Any) -> None:
    """A stop that shut the context down while the listener subscribed left it without
    ``tf_sub``; tf2_ros's ``__del__`` then raised at exit (issue 31). Ours unregisters what
    exists, once."""
    import gc
    import sys

    from rclpy.node import Node

    from esc.ros.tf import TfInput, _Listener

    node = Node("half_built", context=ros_context)
    try:
        unraisable: list[Any] = []
        old_hook, sys.unraisablehook = sys.unraisablehook, unraisable.append
        try:
            half = object.__new__(_Listener)  # as if __init__ stopped before subscribing
            half.node = node
            del half
            gc.collect()
            whole = TfInput(node, max_jump_m=1.0)
            whole.listener.unregister()  # an explicit unregister, then __del__'s
            del whole
            gc.collect()
        finally:
            sys.unraisablehook = old_hook
        assert unraisable == []
    finally:
        node.destroy_node()
