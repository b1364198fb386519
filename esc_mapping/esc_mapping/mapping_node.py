"""mapping_node: navigation map, semantic map and frontiers from depth, pose and detections.

Subscribes ``/camera/depth/image_raw`` (32FC1 metres, or 16UC1 millimetres),
``/camera/camera_info``, ``/odom`` and the detection topics; publishes ``/esc/map``,
``/esc/semantic_map``, ``/esc/frontiers`` and ``/esc/frontiers/markers``, each stamped with the
depth frame it includes last. The camera sits ``camera_height_m`` above the floor on the
robot's forward axis, tilted down by ``camera_pitch_deg`` (no tf2 here).

Detections are fused into the semantic map with the depth frame and pose of the same stamp
(object box centres → instances, room boxes → per-cell room labels; :mod:`esc.mapping.semantic`).
"""

from __future__ import annotations

import math
import time
from collections import OrderedDict
from typing import Any

from geometry_msgs.msg import Point
from nav_msgs.msg import OccupancyGrid, Odometry
from rclpy.node import Node
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import String
from visualization_msgs.msg import Marker, MarkerArray

from esc.camera import CameraIntrinsics
from esc.mapping.config import MappingConfig
from esc.mapping.frontiers import Frontier
from esc.mapping.mapper import Mapper, depth_from_16uc1
from esc.mapping.projection import map_T_camera
from esc.mapping.semantic import SemanticMap as SemanticGrid
from esc.mapping.semantic import fuse_detections
from esc.planner.view import room_percent
from esc.ros import convert
from esc.ros.node import run
from esc.ros.params import declare_config
from esc.ros.qos import pub_qos, sub_qos
from esc.ros.status import StatusReporter
from esc_interfaces.msg import Detection2DArray, FrontierArray, ObjectInstance, SemanticMap
from esc_interfaces.msg import Frontier as FrontierMsg

POSE_BUFFER = 200  # odometry messages kept for matching depth stamps
PENDING_DEPTH = 5  # depth frames kept while their odometry is still on its way
FRAMES_FOR_DETECTIONS = 10  # mapped frames kept for detections that come after them
EDGE_WARN_M = 1.0  # say so when the robot comes closer than this to the map's edge


class MappingNode(Node):
    """Maps of the explored house."""

    def __init__(self, **kwargs: Any) -> None:
        """Build the node; ``kwargs`` go to ``rclpy.node.Node`` (context, overrides)."""
        super().__init__("mapping_node", **kwargs)
        self.config = declare_config(self, MappingConfig)
        self.status = StatusReporter(self)
        self.mapper = Mapper(self.config)
        self.intrinsics: CameraIntrinsics | None = None
        self._poses: OrderedDict[int, tuple[float, float, float]] = OrderedDict()
        self._pending: list[tuple[int, Any, Any]] = []  # (stamp ns, depth m, header stamp)
        self._frames: OrderedDict[int, tuple[Any, tuple[float, float, float]]] = OrderedDict()
        # Mapped frames waiting for their detections: stamp -> (header stamp, pose, since).
        self._waiting: dict[int, tuple[Any, tuple[float, float, float], float]] = {}
        self._dets: dict[int, dict[str, Detection2DArray]] = {}
        self.semantic = self._new_semantic()
        self.goal = ""
        self._edge_warned = False
        self._pub_map = self.create_publisher(OccupancyGrid, "/esc/map", pub_qos("/esc/map"))
        self._pub_sem = self.create_publisher(SemanticMap, "/esc/semantic_map",
                                              pub_qos("/esc/semantic_map"))
        self._pub_front = self.create_publisher(FrontierArray, "/esc/frontiers",
                                                pub_qos("/esc/frontiers"))
        self._pub_markers = self.create_publisher(MarkerArray, "/esc/frontiers/markers",
                                                  pub_qos("/esc/frontiers/markers"))
        self.create_subscription(Image, "/camera/depth/image_raw", self._on_depth,
                                 sub_qos("/camera/depth/image_raw"))
        self.create_subscription(CameraInfo, "/camera/camera_info", self._on_info,
                                 sub_qos("/camera/camera_info"))
        self.create_subscription(Odometry, "/odom", self._on_odom, sub_qos("/odom"))
        self.create_subscription(String, "/esc/goal", self._on_goal, sub_qos("/esc/goal"))
        self.create_subscription(Detection2DArray, "/esc/detections/objects", self._on_objects,
                                 sub_qos("/esc/detections/objects"))
        self.create_subscription(Detection2DArray, "/esc/detections/rooms", self._on_rooms,
                                 sub_qos("/esc/detections/rooms"))
        self.create_timer(0.1, self._flush)
        self.status.ok(f"mapping: {self.config.size_m:g} m grid of "
                       f"{self.config.resolution_m:g} m cells over {self._extent()}",
                       phase="mapping")

    # -- inputs ----------------------------------------------------------------------------
    def _new_semantic(self) -> SemanticGrid:
        c = self.config
        return SemanticGrid((c.cells, c.cells), c.resolution_m, (c.origin_x_m, c.origin_y_m))

    def _on_goal(self, msg: String) -> None:
        self.mapper.reset()
        self.semantic = self._new_semantic()
        self._poses.clear()
        self._frames.clear()
        self._waiting.clear()
        self._dets.clear()
        self.goal = " ".join(msg.data.strip().lower().split())
        self._edge_warned = False
        self.status.ok(f"new goal {msg.data!r}: maps cleared")

    def _on_info(self, msg: CameraInfo) -> None:
        try:
            self.intrinsics = convert.intrinsics_from_msg(msg)
        except convert.ConversionError as exc:
            self.status.error(f"ignored camera_info: {exc}")

    def _on_odom(self, msg: Odometry) -> None:
        try:
            pose = convert.odometry_to_pose2d(msg)
        except convert.ConversionError as exc:
            self.status.error(f"ignored odometry: {exc}")
            return
        self._poses[convert.time_to_ns(msg.header.stamp)] = pose
        while len(self._poses) > POSE_BUFFER:
            self._poses.popitem(last=False)
        waiting, self._pending = self._pending, []
        for stamp_ns, depth, stamp in waiting:  # frames that arrived before their pose
            self._integrate(stamp_ns, depth, stamp)

    def _on_objects(self, msg: Detection2DArray) -> None:
        self._on_detections(msg, "objects")

    def _on_rooms(self, msg: Detection2DArray) -> None:
        self._on_detections(msg, "rooms")

    def _on_detections(self, msg: Detection2DArray, kind: str) -> None:
        stamp_ns = convert.time_to_ns(msg.header.stamp)
        if stamp_ns in self._waiting or stamp_ns not in self._frames:
            self._dets.setdefault(stamp_ns, {})[kind] = msg  # fused when its frame is mapped
            while len(self._dets) > FRAMES_FOR_DETECTIONS:
                self._dets.pop(next(iter(self._dets)))
            self._finish(stamp_ns)
        else:  # its frame's maps are out already: fuse now, shown with the next update
            self._fuse(msg, rooms=kind == "rooms")

    def _fuse(self, msg: Detection2DArray, rooms: bool) -> None:
        """Put one frame's detections into the semantic map (with that frame's depth)."""
        frame = self._frames.get(convert.time_to_ns(msg.header.stamp))
        if frame is None or self.intrinsics is None:
            return  # its depth frame was not mapped (dropped, or not yet here)
        depth, pose = frame
        c, k = self.config, self.intrinsics
        t = map_T_camera(pose[0], pose[1], pose[2], c.camera_height_m,
                         math.radians(c.camera_pitch_deg))
        fuse_detections(self.semantic, convert.detections_from_msg(msg), rooms, depth, k, t,
                        c.depth_max_m)

    def _pose_at(self, stamp_ns: int) -> tuple[float, float, float] | None:
        if stamp_ns in self._poses:
            return self._poses[stamp_ns]
        if not self._poses:
            return None
        best = min(self._poses, key=lambda t: abs(t - stamp_ns))
        if abs(best - stamp_ns) <= self.config.sync_tolerance_s * 1e9:
            return self._poses[best]
        return None

    def _on_depth(self, msg: Image) -> None:
        try:
            raw = convert.image_to_array(msg, expected=("32FC1", "16UC1"))
        except convert.ConversionError as exc:
            self.status.error(f"dropped a depth frame: {exc}")
            return
        depth = depth_from_16uc1(raw) if msg.encoding == "16UC1" else raw
        if self.intrinsics is None:
            self.status.warn("dropped a depth frame: no camera_info yet")
            return
        stamp_ns = convert.time_to_ns(msg.header.stamp)
        if stamp_ns in self._frames or stamp_ns in self._waiting:
            return  # a re-sent frame (lockstep repeats an unanswered observation): mapped once
        self._integrate(stamp_ns, depth, msg.header.stamp)

    def _integrate(self, stamp_ns: int, depth: Any, stamp: Any) -> None:
        """Map one depth frame, or keep it until its odometry arrives."""
        assert self.intrinsics is not None
        pose = self._pose_at(stamp_ns)
        if pose is None:
            newest = next(reversed(self._poses), None)
            if newest is not None and newest > stamp_ns + self.config.sync_tolerance_s * 1e9:
                self.status.warn("dropped a depth frame: no odometry within "
                                 f"{self.config.sync_tolerance_s:g} s of its stamp")
                return
            self._pending.append((stamp_ns, depth, stamp))
            if len(self._pending) > PENDING_DEPTH:
                self._pending.pop(0)
                self.status.warn("dropped a depth frame: its odometry never came")
            return
        try:
            result = self.mapper.update(depth, self.intrinsics, pose)
        except ValueError as exc:  # size mismatch with camera_info, non-finite pose
            self.status.error(f"dropped a depth frame: {exc}")
            return
        self._check_edge(pose)
        if result.cleared:
            self.semantic = self._new_semantic()
            self.status.warn(f"odometry jumped more than {self.config.max_jump_m:g} m: "
                             "maps cleared")
        self._frames[stamp_ns] = (depth, pose)
        while len(self._frames) > FRAMES_FOR_DETECTIONS:
            self._frames.popitem(last=False)
        self._waiting[stamp_ns] = (stamp, pose, time.monotonic())
        self._finish(stamp_ns)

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

    def _finish(self, stamp_ns: int, timed_out: bool = False) -> None:
        """Fuse the frame's detections and publish its maps, once both detection arrays of
        the frame are here (or ``wait_for_detections`` is off, or the wait timed out)."""
        if stamp_ns not in self._waiting:
            return
        got = self._dets.get(stamp_ns, {})
        if self.config.wait_for_detections and len(got) < 2 and not timed_out:
            return
        stamp, pose, _ = self._waiting.pop(stamp_ns)
        for kind, msg in self._dets.pop(stamp_ns, {}).items():
            self._fuse(msg, rooms=kind == "rooms")
        self._publish(stamp, pose)

    def _flush(self) -> None:
        """Publish frames whose detections did not come in time (perception down or slow)."""
        now = time.monotonic()
        for stamp_ns, (_, _, t0) in list(self._waiting.items()):
            if now - t0 > self.config.detection_timeout_s:
                self.status.warn(f"published a map without detections: none within "
                                 f"{self.config.detection_timeout_s:g} s (is perception_node "
                                 "running?)")
                self._finish(stamp_ns, timed_out=True)

    # -- outputs ---------------------------------------------------------------------------
    def _publish(self, stamp: Any, pose: tuple[float, float, float]) -> None:
        c = self.config
        grid = self.mapper.grid()
        grid_msg = convert.grid_to_msg(grid, c.resolution_m, (c.origin_x_m, c.origin_y_m),
                                       stamp)
        self._pub_map.publish(grid_msg)
        self._pub_sem.publish(self._semantic_msg(grid_msg))
        fronts = self.mapper.frontiers(pose[:2])
        out = FrontierArray()
        out.header = grid_msg.header
        out.frontiers = [self._frontier_msg(f) for f in fronts]
        self._pub_front.publish(out)
        self._pub_markers.publish(self._markers(fronts, grid_msg.header))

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
        clear = Marker()
        clear.header, clear.action = header, Marker.DELETEALL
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
