"""mapping_node: navigation map, semantic map and frontiers from depth, pose and detections.

Subscribes ``/camera/depth/image_raw`` (32FC1 metres, or 16UC1 millimetres),
``/camera/camera_info``, ``/odom`` and the detection topics; publishes ``/esc/map``,
``/esc/semantic_map``, ``/esc/frontiers`` and ``/esc/frontiers/markers``, each stamped with the
depth frame it includes last, in ``map_frame``.

Each depth frame is mapped with the camera pose **at its stamp**: from tf2 (``map_frame`` →
the image's optical frame, and ``map_frame`` → ``robot_frame`` for the robot's footprint,
interpolated by tf2 between transforms), or, with ``pose_source: odom`` or while no TF has
arrived at all, from the odometry around the stamp (:func:`esc.sync.pose_at`) and the
``camera_*`` parameters. A frame whose transform or odometry has not come yet waits for it
(at most ``tf_timeout_s`` for TF); a frame whose transform is missing, too old, unconnected or
inside a jump is dropped with a status line, never mapped at a wrong pose. Detections are fused
into the semantic map with the depth frame and camera pose of the same stamp (object box
centres → instances, room boxes → per-cell room labels; :mod:`esc.mapping.semantic`).

Live (default): the newest depth frame is mapped and older unmapped ones are dropped (``stale``
on ``/esc/status``), detections are fused as they come, and the maps go out at most every
``publish_period_s``. Lockstep (``lockstep: true``, with the simulator's lockstep): every frame
is mapped and its maps are published once its detections are fused. Stamps that go backwards
(a new episode, a bag loop), a new goal and a pose jump larger than ``max_jump_m`` clear the
maps, each with a logged reason.
"""

from __future__ import annotations

import time
from typing import Any

from nav_msgs.msg import OccupancyGrid, Odometry
from rclpy.clock import Clock, ClockType
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import String
from visualization_msgs.msg import MarkerArray

from esc.camera import CameraIntrinsics
from esc.goals import GoalState
from esc.mapping.config import MappingConfig
from esc.mapping.mapper import Mapper
from esc.mapping.schedule import DepthFrame, FramePose, FrameSchedule, Located
from esc.mapping.semantic import SemanticMap, fuse_frame
from esc.pose_source import PoseSource
from esc.ros import convert
from esc.ros.camera_pose import CameraLocator
from esc.ros.lifecycle import ManagedNode
from esc.ros.msgtypes import detection_classes
from esc.ros.node import run
from esc.ros.params import declare_config
from esc.ros.qos import pub_qos, sub_qos
from esc.ros.status import StatusReporter
from esc.ros.tf import HAVE_TF2, TF2_MISSING, TfInput, say_source, tf_input
from esc.sync import CLOCK_BACK_TOLERANCE_NS, ClockWatch, Pose2D, StampBuffer, pose_jump
from esc_interfaces import msg as esc_msg

POSE_BUFFER = 400  # odometry messages kept for the poses of depth frames (8 s at 50 Hz)
EDGE_WARN_M = 1.0  # say so when the robot comes closer than this to the map's edge
HOUSEKEEPING_S = 0.02  # period of the steady timer that maps, publishes and times out


class MappingNode(ManagedNode):
    """Maps of the explored house. A lifecycle node (:mod:`esc.ros.lifecycle`); which frame
    is mapped when is :class:`esc.mapping.schedule.FrameSchedule`, which calls back the
    ``locate``, ``map_frame``, ``no_pose``, ``fuse``, ``publish``, ``drop`` and ``warn``
    methods here (:class:`esc.mapping.schedule.ScheduleHooks`)."""

    def __init__(self, **kwargs: Any) -> None:
        """Build the node; ``kwargs`` go to ``rclpy.node.Node`` (context, overrides). With
        ``autostart`` (the default) it configures and activates itself."""
        super().__init__("mapping_node", **kwargs)

    def teardown(self) -> None:
        """Cleaned up: the model and the state go."""
        self.mapper = None  # type: ignore[assignment]
        self.__dict__.pop("status", None)  # its publisher is gone: errors go to the log

    def setup(self) -> None:
        """Configure: parameters, the maps, publishers and subscriptions."""
        c = self.config = declare_config(self, MappingConfig)
        self.status = StatusReporter(self)
        self.mapper = Mapper(c)
        self.intrinsics: CameraIntrinsics | None = None
        self.goal = GoalState()
        self._poses: StampBuffer[Pose2D] = StampBuffer(POSE_BUFFER)
        self.schedule = FrameSchedule(c.lockstep, c.detection_timeout_s, c.publish_period_s,
                                      self)
        self._stamps = ClockWatch(CLOCK_BACK_TOLERANCE_NS)
        self._last_depth = -1.0
        self.semantic = self._new_semantic()
        self._edge_warned = False
        self._jump_cleared = -1  # the jump (its second stamp) that cleared the maps last
        self.source = PoseSource(c.pose_source, HAVE_TF2, c.tf_timeout_s)
        self.tf: TfInput | None = tf_input(self, self.source, c.max_jump_m, self._on_tf,
                                           self.status.error)
        self.locator = CameraLocator(c, self.tf, self.source, self.status, self._poses)
        if c.pose_source == "auto" and not HAVE_TF2:
            say_source(self.status, self.source, "odom", TF2_MISSING, warn=True)
        self._pub_map = self.create_publisher(OccupancyGrid, "/esc/map", pub_qos("/esc/map"))
        self._pub_sem = self.create_publisher(esc_msg.SemanticMap, "/esc/semantic_map",
                                              pub_qos("/esc/semantic_map"))
        self._pub_front = self.create_publisher(esc_msg.FrontierArray, "/esc/frontiers",
                                                pub_qos("/esc/frontiers"))
        self._pub_sem_markers = self.create_publisher(
            MarkerArray, "/esc/semantic_map/markers", pub_qos("/esc/semantic_map/markers"))
        self._pub_markers = self.create_publisher(MarkerArray, "/esc/frontiers/markers",
                                                  pub_qos("/esc/frontiers/markers"))
        self.create_subscription(Image, "/camera/depth/image_raw", self._on_depth,
                                 sub_qos("/camera/depth/image_raw"))
        self.create_subscription(CameraInfo, "/camera/camera_info", self._on_info,
                                 sub_qos("/camera/camera_info"))
        self.create_subscription(Odometry, "/odom", self._on_odom, sub_qos("/odom"))
        self.create_subscription(String, "/esc/goal", self._on_goal, sub_qos("/esc/goal"))
        detection2d_array = detection_classes()[0]
        self.create_subscription(detection2d_array, "/esc/detections/objects",
                                 self._on_objects, sub_qos("/esc/detections/objects"))
        self.create_subscription(detection2d_array, "/esc/detections/rooms", self._on_rooms,
                                 sub_qos("/esc/detections/rooms"))
        # Steady, not the node's clock: it must run while a lockstep clock stands still.
        self.create_timer(HOUSEKEEPING_S, self.schedule.housekeeping,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.status.start_stats(self._stale)
        mode = "lockstep" if c.lockstep else "live"
        self.status.ok(f"mapping ({mode}): {c.size_m:g} m grid of {c.resolution_m:g} m cells "
                       f"over {self._extent()} in {c.map_frame!r}, camera pose from "
                       f"{'/odom' if self.tf is None else 'TF'}", phase="mapping")

    def _stale(self) -> tuple[str, ...]:
        if self._last_depth < 0 or \
                time.monotonic() - self._last_depth <= self.config.depth_timeout_s:
            return ()
        return ("/camera/depth/image_raw",)

    # -- state -----------------------------------------------------------------------------
    def _new_semantic(self) -> SemanticMap:
        c = self.config
        return SemanticMap((c.cells, c.cells), c.resolution_m, (c.origin_x_m, c.origin_y_m),
                           floor_band_m=c.floor_band_m)

    def _clear(self, why: str, keep_inputs: bool = False, warn: bool = False) -> None:
        """Forget the maps (and, unless ``keep_inputs``, the buffered inputs); ``warn``: an
        anomaly (a pose jump), not a normal restart."""
        self.mapper.reset()
        self.semantic = self._new_semantic()
        if not keep_inputs:
            self._poses.clear()
        self.schedule.clear(keep_inputs)
        self._edge_warned = False
        (self.status.warn if warn else self.status.ok)(f"{why}: maps cleared")

    # -- inputs ----------------------------------------------------------------------------
    def _on_goal(self, msg: String) -> None:
        goal = self.status.offer_goal(self.goal, msg.data, "; the maps stay")
        if goal is not None:
            self._clear(f"new goal {goal!r}")

    def _on_info(self, msg: CameraInfo) -> None:
        intrinsics = self.status.decode(convert.intrinsics_from_msg,
                                        msg, "ignored camera_info", drop=None)
        if intrinsics is None:
            return
        self.intrinsics = intrinsics
        self.schedule.ready = True

    def _same_epoch(self, stream: str, stamp_ns: int) -> bool:
        """False for a message from before the clock went back (dropped); a stamp that goes
        back clears the maps (a new episode, a bag played in a loop)."""
        epoch = self._stamps.observe(stream, stamp_ns)
        if epoch == "old":
            self.status.stats.drop("old_epoch")
            return False
        if epoch == "new_epoch":
            self._clear("stamps went backwards (a new episode or a bag played in a loop)")
        return True

    def _on_odom(self, msg: Odometry) -> None:
        pose = self.status.decode(convert.odometry_to_pose2d,
                                  msg, "ignored odometry", drop="bad_odometry")
        if pose is None:
            return
        stamp_ns = convert.time_to_ns(msg.header.stamp)
        if not self._same_epoch("odom", stamp_ns):
            return
        newest = self._poses.newest()
        jump = (pose_jump(newest[1], pose, self.config.max_jump_m)
                if newest is not None and stamp_ns > newest[0] else None)
        if jump is not None:
            self._clear(f"odometry jumped {jump:.2f} m (more than {self.config.max_jump_m:g} "
                        "m) between two messages", keep_inputs=True, warn=True)
            self._poses.clear()  # the poses before the jump are in another frame
        self._poses.put(stamp_ns, pose)
        self.schedule.pose_arrived()

    def _on_objects(self, msg: Any) -> None:
        self.schedule.add_detections(convert.time_to_ns(msg.header.stamp), "objects", msg)

    def _on_rooms(self, msg: Any) -> None:
        self.schedule.add_detections(convert.time_to_ns(msg.header.stamp), "rooms", msg)

    def _on_tf(self) -> None:
        """A /tf or /tf_static message was taken in (the pose source knows already)."""
        if self.config.lockstep:
            self.schedule.pose_arrived()

    def _on_depth(self, msg: Image) -> None:
        self._last_depth = time.monotonic()
        depth = self.status.decode(convert.depth_to_metres,
                                   msg, "dropped a depth frame", drop="bad_input")
        if depth is None:
            return
        if self.intrinsics is None:
            self.status.stats.drop("no_camera_info")
            self.status.warn("dropped a depth frame: no camera_info yet")
            return
        stamp_ns = convert.time_to_ns(msg.header.stamp)
        if not self._same_epoch("depth", stamp_ns):
            return
        self.schedule.add_depth(stamp_ns, DepthFrame(
            depth, msg.header.stamp, time.monotonic(),
            self.config.camera_frame or msg.header.frame_id))

    # -- poses (esc.ros.camera_pose) -------------------------------------------------------
    def locate(self, stamp_ns: int, camera_frame: str, arrived_s: float) -> Located:
        """Where the robot and the camera were at a depth frame's stamp."""
        return self.locator.locate(stamp_ns, camera_frame, arrived_s)

    def no_pose(self, why: str, detail: str, camera_frame: str) -> None:
        """Count a depth frame dropped for want of a pose; say why once per kind."""
        self.locator.no_pose(why, detail, camera_frame)

    # -- mapping ---------------------------------------------------------------------------
    def map_frame(self, stamp_ns: int, frame: DepthFrame, found: FramePose) -> bool:
        """Integrate a depth frame at its pose; False (and said) when it is refused."""
        assert self.intrinsics is not None
        pose, map_T_camera = found
        self._clear_after_jump(stamp_ns)
        try:
            self.mapper.update(frame.depth, self.intrinsics, pose, check_jump=False,
                               map_T_camera=map_T_camera)
        except ValueError as exc:  # size mismatch with camera_info, non-finite pose
            self.status.stats.drop("bad_input")
            self.status.error(f"dropped a depth frame: {exc}")
            return False
        self._check_edge(pose)
        return True

    def _clear_after_jump(self, stamp_ns: int) -> None:
        """A frame after a TF jump: the maps so far are in the frame before it (a teleport,
        an odometry reset, a relocalisation): clear them, as for an odometry jump."""
        mapped = self.schedule.mapped
        if self.tf is None or mapped < 0:
            return
        jump = self.tf.jump_since(mapped)
        if jump is None or jump.after_ns > stamp_ns or jump.after_ns == self._jump_cleared:
            return
        self._jump_cleared = jump.after_ns
        self._clear(f"TF {jump.parent} -> {jump.child} jumped {jump.distance_m:.2f} m (more "
                    f"than {self.config.max_jump_m:g} m) between two messages",
                    keep_inputs=True, warn=True)

    def fuse(self, objects: Any, rooms: Any, frame: DepthFrame, found: FramePose) -> None:
        """Fuse a frame's object and room detections into the semantic map."""
        assert self.intrinsics is not None
        fuse_frame(self.semantic, convert.detections_from_msg(objects),
                   convert.detections_from_msg(rooms), frame.depth, self.intrinsics,
                   found[1], self.config.depth_max_m)

    def drop(self, reason: str) -> None:
        """Count a dropped input."""
        self.status.stats.drop(reason)

    def warn(self, line: str) -> None:
        """A warning on /esc/status."""
        self.status.warn(line)

    def _check_edge(self, pose: tuple[float, float, float]) -> None:
        """Say once per goal when the robot is off or at the edge of the fixed grid (a
        ``size_m`` changed without its ``origin_*_m``, or a house larger than the map)."""
        if self._edge_warned:
            return
        margin = self.mapper.map.edge_margin_m(pose[0], pose[1])
        if margin >= EDGE_WARN_M:
            return
        self._edge_warned = True
        where = "outside" if margin < 0 else f"{margin:.2f} m from the edge of"
        self.status.error(f"the robot at ({pose[0]:.2f}, {pose[1]:.2f}) m is {where} the map "
                          f"{self._extent()}: nothing beyond it is mapped; set size_m with "
                          "origin_x_m and origin_y_m")

    def _extent(self) -> str:
        """The grid's extent in ``map``, as the log lines print it."""
        c = self.config
        return (f"[{c.origin_x_m:g}, {c.origin_x_m + c.size_m:g}] x "
                f"[{c.origin_y_m:g}, {c.origin_y_m + c.size_m:g}] m")

    # -- outputs ---------------------------------------------------------------------------
    def publish(self, stamp: Any, pose: Pose2D, arrived_s: float | None) -> float:
        """Publish the maps as of the frame of ``stamp`` (robot at ``pose``); ``arrived_s``:
        when that frame came in (monotonic s), for the latency figure (None: a republication
        for detections). Returns when they went out (monotonic s)."""
        c = self.config
        grid_msg = convert.grid_to_msg(self.mapper.grid(), c.resolution_m,
                                       (c.origin_x_m, c.origin_y_m), stamp, c.map_frame)
        self._pub_map.publish(grid_msg)
        self._pub_sem.publish(convert.semantic_map_msg(self.semantic, grid_msg,
                                                           self.mapper.sight_blocked()))
        if self._pub_sem_markers.get_subscription_count():  # RViz's view, when someone looks
            self._pub_sem_markers.publish(convert.semantic_markers(self.semantic,
                                                                   grid_msg.header))
        fronts = self.mapper.frontiers(pose[:2])
        self._pub_front.publish(convert.frontier_array_msg(fronts, grid_msg.header))
        self._pub_markers.publish(convert.frontier_markers(fronts, grid_msg.header))
        now = time.monotonic()
        self.status.stats.done(None if arrived_s is None else now - arrived_s)
        return now


def main(args: list[str] | None = None) -> int:
    """``ros2 run esc_mapping mapping_node``."""
    return run(MappingNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
