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

import math
import time
from typing import Any

from geometry_msgs.msg import Point
from nav_msgs.msg import OccupancyGrid, Odometry
from rclpy.clock import Clock, ClockType
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import String
from visualization_msgs.msg import Marker, MarkerArray

from esc.camera import CameraIntrinsics
from esc.frames import Matrix, pose2d
from esc.goals import GoalError, GoalState
from esc.mapping.config import MappingConfig
from esc.mapping.frontiers import Frontier
from esc.mapping.mapper import Mapper, camera_pose
from esc.mapping.semantic import SemanticMap as SemanticGrid
from esc.mapping.semantic import fuse_frame
from esc.planner.view import room_percent
from esc.ros import convert
from esc.ros.lifecycle import ManagedNode
from esc.ros.msgtypes import detection_classes
from esc.ros.node import run
from esc.ros.params import declare_config
from esc.ros.qos import pub_qos, sub_qos
from esc.ros.status import StatusReporter
from esc.ros.tf import HAVE_TF2, TF2_MISSING, TfInput
from esc.sync import CLOCK_BACK_TOLERANCE_NS, ClockWatch, Pose2D, StampBuffer, pose_at
from esc_interfaces.msg import Frontier as FrontierMsg
from esc_interfaces.msg import FrontierArray, ObjectInstance, SemanticMap

POSE_BUFFER = 400  # odometry messages kept for the poses of depth frames (8 s at 50 Hz)
DEPTH_FRAMES_KEPT = 30  # depth frames kept for detections that come after them (3 s at 10 Hz)
DETECTIONS_KEPT = 30  # detection arrays kept while their depth frame or pose is on its way
EDGE_WARN_M = 1.0  # say so when the robot comes closer than this to the map's edge
HOUSEKEEPING_S = 0.02  # period of the steady timer that maps, publishes and times out
FramePose = tuple[Pose2D, Matrix]  # robot (x, y, yaw) and map_T_camera of one depth frame
# Why a depth frame found no pose: the drop counter's word and the status line's words.
NO_POSE = {
    "wait": ("tf_late", "its transform did not arrive within tf_timeout_s"),
    "too_old": ("tf_too_old", "its transform is no longer in the tf2 cache"),
    "unconnected": ("tf_unconnected", "no transform between the frames"),
    "bad": ("tf_bad", "tf2 refused the lookup"),
    "tf_jump": ("tf_jump", "its stamp lies inside a jump of the transform"),
    "no_frame": ("no_frame_id", "the image has no frame_id and camera_frame is empty"),
}


class MappingNode(ManagedNode):
    """Maps of the explored house. A lifecycle node (:mod:`esc.ros.lifecycle`)."""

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
        self.config = declare_config(self, MappingConfig)
        self.status = StatusReporter(self)
        self.mapper = Mapper(self.config)
        self.intrinsics: CameraIntrinsics | None = None
        self.goal = GoalState()
        self._poses: StampBuffer[Pose2D] = StampBuffer(POSE_BUFFER)
        # Every received depth frame (metres, header stamp, arrival time), for its detections.
        self._depths: StampBuffer[tuple[Any, Any, float, str]] = StampBuffer(DEPTH_FRAMES_KEPT)
        self._frame_poses: StampBuffer[FramePose] = StampBuffer(DEPTH_FRAMES_KEPT)
        self._pending: int | None = None  # the newest depth frame not mapped yet
        self._mapped = -1  # stamp of the newest mapped frame
        self._dets: StampBuffer[dict[str, Any]] = StampBuffer(DETECTIONS_KEPT)
        self._stamps = ClockWatch(CLOCK_BACK_TOLERANCE_NS)
        # Lockstep: the mapped frame whose maps wait for its detections (stamp, since).
        self._waiting: tuple[int, float] | None = None
        # Live: maps changed since the last publication: (stamp, pose, arrival or None).
        self._dirty: tuple[Any, Pose2D, float | None] | None = None
        self._last_publish = -math.inf
        self._last_depth = -1.0
        self.semantic = self._new_semantic()
        self._edge_warned = False
        self._source_said = ""  # the last pose-source line on /esc/status
        self._tf_absent = False  # auto: no TF came within tf_timeout_s, /odom is used
        self._jump_cleared = -1  # the jump (its second stamp) that cleared the maps last
        self.tf: TfInput | None = None
        if self.config.pose_source != "odom":
            if HAVE_TF2:
                self.tf = TfInput(self, self.config.max_jump_m, self._on_tf, self.status.error)
            elif self.config.pose_source == "tf":
                raise ValueError("pose_source tf: " + TF2_MISSING.split(" (")[0])
            else:
                self._tf_absent = True
                self._say_source("odom", TF2_MISSING, warn=True)
        self._pub_map = self.create_publisher(OccupancyGrid, "/esc/map", pub_qos("/esc/map"))
        self._pub_sem = self.create_publisher(SemanticMap, "/esc/semantic_map",
                                              pub_qos("/esc/semantic_map"))
        self._pub_front = self.create_publisher(FrontierArray, "/esc/frontiers",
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
        self.create_timer(HOUSEKEEPING_S, self._housekeeping,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.status.start_stats(self._stale)
        mode = "lockstep" if self.config.lockstep else "live"
        self.status.ok(f"mapping ({mode}): {self.config.size_m:g} m grid of "
                       f"{self.config.resolution_m:g} m cells over {self._extent()} in "
                       f"{self.config.map_frame!r}, camera pose from "
                       f"{'/odom' if self.tf is None else 'TF'}", phase="mapping")

    def _stale(self) -> tuple[str, ...]:
        if self._last_depth < 0 or \
                time.monotonic() - self._last_depth <= self.config.depth_timeout_s:
            return ()
        return ("/camera/depth/image_raw",)

    # -- state -----------------------------------------------------------------------------
    def _new_semantic(self) -> SemanticGrid:
        c = self.config
        return SemanticGrid((c.cells, c.cells), c.resolution_m, (c.origin_x_m, c.origin_y_m))

    def _clear(self, why: str, keep_inputs: bool = False, warn: bool = False) -> None:
        """Forget the maps (and, unless ``keep_inputs``, the buffered inputs); ``warn``: an
        anomaly (a pose jump), not a normal restart."""
        self.mapper.reset()
        self.semantic = self._new_semantic()
        if not keep_inputs:
            self._poses.clear()
            self._depths.clear()
            self._dets.clear()
            self._frame_poses.clear()
            self._pending = None
        self._mapped = -1
        self._waiting = None
        self._dirty = None
        self._edge_warned = False
        (self.status.warn if warn else self.status.ok)(f"{why}: maps cleared")

    # -- inputs ----------------------------------------------------------------------------
    def _on_goal(self, msg: String) -> None:
        try:
            update = self.goal.offer(msg.data)
        except GoalError as exc:
            self.status.error(f"ignored goal: {exc}; the maps stay")
            return
        if update.new:
            self._clear(f"new goal {update.goal!r}")

    def _on_info(self, msg: CameraInfo) -> None:
        try:
            self.intrinsics = convert.intrinsics_from_msg(msg)
        except convert.ConversionError as exc:
            self.status.error(f"ignored camera_info: {exc}")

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
        try:
            pose = convert.odometry_to_pose2d(msg)
        except convert.ConversionError as exc:
            self.status.stats.drop("bad_odometry")
            self.status.error(f"ignored odometry: {exc}")
            return
        stamp_ns = convert.time_to_ns(msg.header.stamp)
        if not self._same_epoch("odom", stamp_ns):
            return
        newest = self._poses.newest()
        if newest is not None and stamp_ns > newest[0] and \
                math.dist(pose[:2], newest[1][:2]) > self.config.max_jump_m:
            self._clear(f"odometry jumped {math.dist(pose[:2], newest[1][:2]):.2f} m (more "
                        f"than {self.config.max_jump_m:g} m) between two messages",
                        keep_inputs=True, warn=True)
            self._poses.clear()  # the poses before the jump are in another frame
        self._poses.put(stamp_ns, pose)
        if self.config.lockstep:  # live: the housekeeping timer maps the newest frame
            self._integrate_pending()
        self._fuse_ready()

    def _on_objects(self, msg: Any) -> None:
        self._on_detections(msg, "objects")

    def _on_rooms(self, msg: Any) -> None:
        self._on_detections(msg, "rooms")

    def _on_tf(self) -> None:
        """A /tf or /tf_static message was taken in."""
        if self._tf_absent:
            self._tf_absent = False  # TF has come: it wins over /odom from the next frame
        if self.config.lockstep:
            self._integrate_pending()
            self._fuse_ready()

    def _on_detections(self, msg: Any, kind: str) -> None:
        stamp_ns = convert.time_to_ns(msg.header.stamp)
        got = self._dets.get(stamp_ns) or {}
        got[kind] = msg
        evicted = self._dets.put(stamp_ns, got)
        if evicted is not None:
            self.status.stats.drop("detections_unmatched")
        self._fuse_ready()

    def _on_depth(self, msg: Image) -> None:
        self._last_depth = time.monotonic()
        try:
            depth = convert.depth_to_metres(msg)
        except convert.ConversionError as exc:
            self.status.stats.drop("bad_input")
            self.status.error(f"dropped a depth frame: {exc}")
            return
        if self.intrinsics is None:
            self.status.stats.drop("no_camera_info")
            self.status.warn("dropped a depth frame: no camera_info yet")
            return
        stamp_ns = convert.time_to_ns(msg.header.stamp)
        if not self._same_epoch("depth", stamp_ns):
            return
        if stamp_ns <= self._mapped or stamp_ns in self._depths:
            self.status.stats.drop("repeat")  # a re-sent frame (lockstep): mapped once
            return
        self._depths.put(stamp_ns, (depth, msg.header.stamp, time.monotonic(),
                                    self.config.camera_frame or msg.header.frame_id))
        if self.config.lockstep:  # every frame, in order: the oldest one not mapped yet
            if self._pending is None or stamp_ns < self._pending:
                self._pending = stamp_ns
        else:
            if self._pending is not None and self._pending < stamp_ns:
                self.status.stats.drop("stale")  # the older frame was never mapped
            if self._pending is None or self._pending < stamp_ns:
                self._pending = stamp_ns
        if self.config.lockstep:
            self._integrate_pending()
        # Live: not here. Frames that queued while the node was busy are all taken in first
        # (cheaply), then the housekeeping timer maps the newest of them.

    # -- mapping ---------------------------------------------------------------------------
    def _pose(self, stamp_ns: int) -> tuple[Pose2D | None, str]:
        c = self.config
        found = pose_at(self._poses, stamp_ns, round(c.sync_tolerance_s * 1e9),
                        round(c.pose_gap_s * 1e9))
        return found.pose, found.reason

    def _say_source(self, state: str, line: str, warn: bool = False, error: bool = False
                    ) -> None:
        """One status line per change of where poses come from (or why they do not)."""
        if state == self._source_said:
            return
        self._source_said = state
        (self.status.error if error else self.status.warn if warn else self.status.ok)(line)

    def _tf_pose(self, stamp_ns: int, camera_frame: str) -> tuple[FramePose | None, str, str]:
        """Robot pose and camera pose of a frame from tf2: (pose, reason, detail)."""
        assert self.tf is not None
        c = self.config
        jump = self.tf.jump_around(stamp_ns)
        if jump is not None:
            return None, "tf_jump", (f"{jump.parent} -> {jump.child} moved "
                                     f"{jump.distance_m:.2f} m between two messages")
        cam = self.tf.lookup(c.map_frame, camera_frame, stamp_ns)
        if cam.matrix is None:
            return None, cam.reason, cam.detail
        base = self.tf.lookup(c.map_frame, c.robot_frame, stamp_ns)
        if base.matrix is None:
            return None, base.reason, base.detail
        return (pose2d(base.matrix), cam.matrix), "ok", ""

    def _locate(self, stamp_ns: int, camera_frame: str, arrived: float
                ) -> tuple[FramePose | None, str, str]:
        """Where the robot and the camera were at a depth frame's stamp: (pose, reason,
        detail); reason ``wait`` while its transform or odometry may still come."""
        c = self.config
        if self.tf is not None and not self._tf_absent:
            if not camera_frame:
                return None, "no_frame", ""
            found, why, detail = self._tf_pose(stamp_ns, camera_frame)
            if found is not None:
                self._say_source("tf", f"camera pose from TF: {c.map_frame} -> {camera_frame}")
                return found, "ok", ""
            waited = time.monotonic() - arrived
            if why == "no_tf" and c.pose_source == "auto":
                if waited < c.tf_timeout_s:
                    return None, "wait", detail
                self._tf_absent = True
                self._say_source("odom", f"no TF on /tf or /tf_static within "
                                 f"{c.tf_timeout_s:g} s: the camera pose comes from /odom and "
                                 "the camera_* parameters", warn=True)
            elif why in ("wait", "no_tf"):
                return (None, "wait", detail) if waited < c.tf_timeout_s else (None, "wait",
                                                                                "late:" + detail)
            else:
                return None, why, detail
        pose, why = self._pose(stamp_ns)
        if pose is None:
            return None, why, ""
        return (pose, camera_pose(c, pose)), "ok", ""

    def _integrate_pending(self) -> None:
        """Map the pending depth frame once its pose is known (live: the newest; lockstep:
        the oldest not mapped yet, then the next)."""
        if self._pending is None or self.intrinsics is None:
            return
        if self.config.lockstep and self._waiting is not None:
            return  # the previous frame's maps are still waiting for its detections
        stamp_ns = self._pending
        frame = self._depths.get(stamp_ns)
        if frame is None:
            self._pending = self._next_pending(stamp_ns)
            return
        depth, stamp, arrived, camera_frame = frame
        found, why, detail = self._locate(stamp_ns, camera_frame, arrived)
        if found is None:
            if why == "wait" and not detail.startswith("late:"):
                return  # its transform or odometry is on its way
            self._pending = self._next_pending(stamp_ns)
            self._say_no_pose(why, detail.removeprefix("late:"), camera_frame)
            return
        self._pending = self._next_pending(stamp_ns)
        pose, map_t_camera = found
        self._clear_after_jump(stamp_ns)
        try:
            self.mapper.update(depth, self.intrinsics, pose, check_jump=False,
                               map_t_camera=map_t_camera)
        except ValueError as exc:  # size mismatch with camera_info, non-finite pose
            self.status.stats.drop("bad_input")
            self.status.error(f"dropped a depth frame: {exc}")
            return
        self._mapped = stamp_ns
        self._frame_poses.put(stamp_ns, found)
        self._check_edge(pose)
        if self.config.lockstep:
            self._waiting = (stamp_ns, time.monotonic())
        else:
            self._dirty = (stamp, pose, arrived)
        self._fuse_ready()

    def _next_pending(self, done_ns: int) -> int | None:
        """Lockstep: the oldest received frame after ``done_ns`` (None live: only the newest
        frame is ever mapped, and a newer one replaces it when it comes)."""
        if not self.config.lockstep:
            return None
        return min((s for s in self._depths.stamps() if s > done_ns), default=None)

    def _say_no_pose(self, why: str, detail: str, camera_frame: str) -> None:
        """Count a depth frame dropped for want of a pose; say why once per kind."""
        if why in NO_POSE:
            word, text = NO_POSE[why]
            self.status.stats.drop(word)
            line = (f"dropping depth frames: {text} ({self.config.map_frame} -> "
                    f"{camera_frame or '?'}{'; ' + detail if detail else ''}); mapping resumes "
                    "when TF does")
            self._say_source(word, line, error=why in ("unconnected", "no_frame"), warn=True)
        else:  # odometry: too_old, gap
            self.status.stats.drop("no_pose")
            self.status.warn(f"dropped a depth frame: no odometry around its stamp "
                             f"({why.replace('_', ' ')})")

    def _clear_after_jump(self, stamp_ns: int) -> None:
        """A frame after a TF jump: the maps so far are in the frame before it (a teleport,
        an odometry reset, a relocalisation): clear them, as for an odometry jump."""
        if self.tf is None or self._mapped < 0:
            return
        jump = self.tf.jump_since(self._mapped)
        if jump is None or jump.after_ns > stamp_ns or jump.after_ns == self._jump_cleared:
            return
        self._jump_cleared = jump.after_ns
        self._clear(f"TF {jump.parent} -> {jump.child} jumped {jump.distance_m:.2f} m (more "
                    f"than {self.config.max_jump_m:g} m) between two messages",
                    keep_inputs=True, warn=True)

    def _fuse_ready(self) -> None:
        """Fuse every pair of detection arrays (objects and rooms) whose depth frame is mapped
        or skipped as stale, with that frame's depth and pose. Lockstep: the waiting frame's
        maps go out once its pair is in; live: the next publication shows them."""
        if self.intrinsics is None:
            return
        c = self.config
        for stamp_ns, got in self._dets.items():
            if len(got) < 2 or stamp_ns > self._mapped:
                continue  # its partner array or its frame is still on its way
            frame = self._depths.get(stamp_ns)
            found = self._frame_poses.get(stamp_ns)
            if found is None and frame is not None:  # a frame skipped as stale: no waiting
                found, _, _ = self._locate(stamp_ns, frame[3], -math.inf)
            self._dets.pop(stamp_ns)
            if frame is None or found is None:
                self.status.stats.drop("detections_unmatched")
                continue
            fuse_frame(self.semantic, convert.detections_from_msg(got["objects"]),
                       convert.detections_from_msg(got["rooms"]), frame[0], self.intrinsics,
                       found[1], c.depth_max_m)
            if c.lockstep:
                if self._waiting is not None and self._waiting[0] == stamp_ns:
                    self._publish_waiting()
            elif self._dirty is None:  # the newest maps are out: publish them again with these
                last = self._depths.get(self._mapped)
                mapped = self._frame_poses.get(self._mapped)
                if last is not None and mapped is not None:
                    self._dirty = (last[1], mapped[0], None)

    def _publish_waiting(self) -> None:
        assert self._waiting is not None
        stamp_ns, _ = self._waiting
        self._waiting = None
        frame = self._depths.get(stamp_ns)
        found = self._frame_poses.get(stamp_ns)
        if frame is not None and found is not None:
            self._publish(frame[1], found[0], frame[2])
        self._integrate_pending()

    def _housekeeping(self) -> None:
        """Live: publish what changed once ``publish_period_s`` has passed. Lockstep: publish
        a frame whose detections did not come in time (perception down or slow)."""
        now = time.monotonic()
        self._integrate_pending()  # a frame may have waited out its TF timeout
        if self.config.lockstep:
            if self._waiting is not None and \
                    now - self._waiting[1] > self.config.detection_timeout_s:
                self.status.stats.drop("detections_late")
                self.status.warn(f"published a map without detections: none within "
                                 f"{self.config.detection_timeout_s:g} s (is perception_node "
                                 "running?)")
                self._publish_waiting()
            return
        if self._dirty is not None and now - self._last_publish >= self.config.publish_period_s:
            stamp, pose, arrived = self._dirty
            self._dirty = None
            self._publish(stamp, pose, arrived)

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
    def _publish(self, stamp: Any, pose: Pose2D, arrived: float | None) -> None:
        """Publish the maps as of the frame of ``stamp`` (robot at ``pose``); ``arrived``:
        when that frame came in (monotonic s), for the latency figure (None: a republication
        for detections)."""
        c = self.config
        grid = self.mapper.grid()
        grid_msg = convert.grid_to_msg(grid, c.resolution_m, (c.origin_x_m, c.origin_y_m),
                                       stamp, c.map_frame)
        self._pub_map.publish(grid_msg)
        self._pub_sem.publish(self._semantic_msg(grid_msg))
        if self._pub_sem_markers.get_subscription_count():  # RViz's view, when someone looks
            self._pub_sem_markers.publish(convert.semantic_markers(self.semantic,
                                                                   grid_msg.header))
        fronts = self.mapper.frontiers(pose[:2])
        out = FrontierArray()
        out.header = grid_msg.header
        out.frontiers = [self._frontier_msg(f) for f in fronts]
        self._pub_front.publish(out)
        self._pub_markers.publish(self._markers(fronts, grid_msg.header))
        self._last_publish = time.monotonic()
        self.status.stats.done(None if arrived is None else self._last_publish - arrived)

    def _semantic_msg(self, grid_msg: OccupancyGrid) -> SemanticMap:
        sem = SemanticMap()
        sem.header, sem.info = grid_msg.header, grid_msg.info
        for inst in self.semantic.instances:
            o = ObjectInstance()
            o.id, o.label, o.score, o.observations = (inst.id, inst.label, inst.score,
                                                      inst.observations)
            o.position = Point(x=inst.position[0], y=inst.position[1], z=inst.position[2])
            sem.objects.append(o)
        sem.room_labels = list(self.semantic.room_labels)
        sem.room_ids = self.semantic.room_ids.tobytes()
        conf = room_percent(self.semantic)
        sem.room_confidence = conf.tobytes()
        return sem

    @staticmethod
    def _frontier_msg(f: Frontier) -> FrontierMsg:
        m = FrontierMsg()
        m.id = f.id
        m.position = Point(x=f.position[0], y=f.position[1], z=0.0)
        m.size_cells = f.size_cells
        m.path_distance_m = f.path_distance_m
        m.candidate = math.isfinite(f.path_distance_m)
        m.total_loss = math.nan
        return m

    def _markers(self, fronts: list[Frontier], header: Any) -> MarkerArray:
        arr = MarkerArray()
        clear = Marker()  # this node's namespace only
        clear.header, clear.ns, clear.action = header, "frontiers", Marker.DELETEALL
        arr.markers.append(clear)
        for f in fronts:
            m = Marker()
            m.header, m.ns, m.id = header, "frontiers", f.id
            m.type, m.action = Marker.SPHERE, Marker.ADD
            m.pose.position.x, m.pose.position.y = f.position
            m.pose.orientation.w = 1.0
            s = min(0.6, 0.1 + 0.01 * f.size_cells)
            m.scale.x = m.scale.y = m.scale.z = s
            m.color.r, m.color.g, m.color.b, m.color.a = 0.1, 0.6, 1.0, 0.8
            arr.markers.append(m)
        return arr


def main(args: list[str] | None = None) -> int:
    """``ros2 run esc_mapping mapping_node``."""
    return run(MappingNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
