"""Conversions between ROS messages and numpy / core types: the only place that does them.

Every message a node publishes is built here; decoding is :mod:`esc.decode` (ROS-free and
duck-typed, shared with ``esc demo``'s bag report), re-exported here so that a node needs this
module only. Every function validates what it reads and raises :class:`ConversionError` with a
one-line reason (wrong encoding, size mismatch, NaN pose, ...), so nodes can log it and go on.

Message packages: ``esc_interfaces`` is imported as a module (``esc_msg.SemanticMap``), so its
types never share a name with the core types of the same meaning
(:class:`esc.mapping.semantic.SemanticMap`, :class:`esc.mapping.frontiers.Frontier`).
"""

from __future__ import annotations

import array
import math
from typing import Any

import numpy as np
import numpy.typing as npt
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, PoseStamped, Quaternion, Twist
from nav_msgs.msg import MapMetaData, OccupancyGrid, Odometry
from sensor_msgs.msg import CameraInfo, Image
from visualization_msgs.msg import Marker, MarkerArray

from esc.camera import CameraIntrinsics
from esc.decode import ENCODINGS
from esc.decode import MAX_COORD_M as MAX_COORD_M
from esc.decode import MAX_IMAGE_PIXELS as MAX_IMAGE_PIXELS
from esc.decode import ConversionError as ConversionError
from esc.decode import depth_to_metres as depth_to_metres
from esc.decode import detections_from_msg as detections_from_msg
from esc.decode import image_to_array as image_to_array
from esc.decode import instance_table as instance_table
from esc.decode import intrinsics_from_msg as intrinsics_from_msg
from esc.decode import msg_to_grid as msg_to_grid
from esc.decode import odometry_to_pose2d as odometry_to_pose2d
from esc.decode import planner_view as planner_view
from esc.decode import quaternion_to_yaw as quaternion_to_yaw
from esc.decode import time_to_ns as time_to_ns
from esc.decode import transform_to_matrix as transform_to_matrix
from esc.decode import twist_values as twist_values
from esc.frames import (
    BASE_FRAME,
    CAMERA_LINK,
    LINK_R_OPTICAL,
    MAP_FRAME,
    ODOM_FRAME,
    OPTICAL_FRAME,
    Matrix,
    matrix_quaternion,
    planar_T,
)
from esc.gridcells import GridGeometry
from esc.mapping.frontiers import Frontier
from esc.mapping.semantic import SemanticMap
from esc.perception.detection import Detection
from esc.planner.view import room_percent
from esc_interfaces import msg as esc_msg


def ns_to_time(ns: int) -> Time:
    """Integer nanoseconds as a ``builtin_interfaces/Time``."""
    return Time(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000))


def array_to_image(arr: npt.NDArray, encoding: str, stamp: Time, frame_id: str) -> Image:
    """An image message from an array whose dtype and channels match ``encoding``.

    :raises ConversionError: when the array does not fit the encoding.
    """
    if encoding not in ENCODINGS:
        raise ConversionError(f"unsupported image encoding {encoding!r}")
    dtype, channels = ENCODINGS[encoding]
    a = np.ascontiguousarray(arr)
    if a.dtype != dtype:
        raise ConversionError(f"{encoding} needs dtype {dtype}, got {a.dtype}")
    got = 1 if a.ndim == 2 else a.shape[2] if a.ndim == 3 else -1
    if got != channels:
        raise ConversionError(f"{encoding} needs {channels} channel(s), got shape {a.shape}")
    msg = Image()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.height, msg.width = int(a.shape[0]), int(a.shape[1])
    msg.encoding = encoding
    msg.is_bigendian = 0
    msg.step = int(a.shape[1] * channels * dtype.itemsize)
    msg.data = a.tobytes()
    return msg


def camera_info_msg(k: CameraIntrinsics, stamp: Time, frame_id: str) -> CameraInfo:
    """A ``CameraInfo`` for an undistorted pinhole camera (plumb_bob, zero distortion)."""
    msg = CameraInfo()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.width, msg.height = k.width, k.height
    msg.distortion_model = "plumb_bob"
    msg.d = [0.0] * 5
    msg.k = [k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0]
    msg.r = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    msg.p = [k.fx, 0.0, k.cx, 0.0, 0.0, k.fy, k.cy, 0.0, 0.0, 0.0, 1.0, 0.0]
    return msg


def yaw_to_quaternion(yaw: float) -> Quaternion:
    """A rotation about +z by ``yaw`` radians."""
    return Quaternion(x=0.0, y=0.0, z=math.sin(yaw / 2.0), w=math.cos(yaw / 2.0))


def odometry_msg(x: float, y: float, yaw: float, vx: float, wz: float, stamp: Time,
                 frame_id: str = "odom", child_frame_id: str = "base_link") -> Odometry:
    """Planar odometry: pose (m, rad) in ``frame_id``, twist (m/s, rad/s) in the child frame."""
    msg = Odometry()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.child_frame_id = child_frame_id
    msg.pose.pose.position.x = float(x)
    msg.pose.pose.position.y = float(y)
    msg.pose.pose.orientation = yaw_to_quaternion(yaw)
    msg.twist.twist.linear.x = float(vx)
    msg.twist.twist.angular.z = float(wz)
    return msg


def matrix_to_transform(t: Matrix, parent: str, child: str, stamp: Time) -> Any:
    """A ``geometry_msgs/TransformStamped`` ``parent -> child`` from a 4x4 ``parent_T_child``."""
    from geometry_msgs.msg import TransformStamped

    msg = TransformStamped()
    msg.header.stamp = stamp
    msg.header.frame_id = parent
    msg.child_frame_id = child
    tr = msg.transform.translation
    tr.x, tr.y, tr.z = (float(v) for v in t[:3, 3])
    q = msg.transform.rotation
    q.x, q.y, q.z, q.w = matrix_quaternion(t[:3, :3])
    return msg


def grid_to_msg(grid: npt.NDArray[np.int8], resolution_m: float, origin_xy: tuple[float, float],
                stamp: Time, frame_id: str = "map") -> OccupancyGrid:
    """An ``OccupancyGrid`` from a (rows = y, cols = x) int8 array (0 free, 100 occ, -1 unknown).

    Cell (0, 0) is at ``origin_xy`` (metres, the cell's corner), rows grow along +y.
    """
    if grid.ndim != 2 or grid.dtype != np.int8:
        raise ConversionError(f"grid must be a 2D int8 array, got {grid.dtype} {grid.shape}")
    msg = OccupancyGrid()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.info = MapMetaData()
    msg.info.map_load_time = stamp
    msg.info.resolution = float(resolution_m)
    msg.info.height, msg.info.width = int(grid.shape[0]), int(grid.shape[1])
    msg.info.origin.position.x, msg.info.origin.position.y = map(float, origin_xy)
    msg.info.origin.orientation.w = 1.0
    data = array.array("b")
    data.frombytes(np.ascontiguousarray(grid).tobytes())
    msg.data = data
    return msg


def detections_msg(detections: list[Detection], header: object) -> Any:
    """A ``Detection2DArray`` of core detections (one hypothesis each, class id = the phrase):
    vision_msgs' type when installed, else esc_interfaces' copy of it
    (:data:`esc.topics.DETECTIONS_TYPE`).

    The simulator's instance ids stay out of the message: only the sim detector knows them.
    """
    from esc.ros.msgtypes import detection_classes

    detection2d_array, detection2d, hypothesis_with_pose = detection_classes()
    out = detection2d_array()
    out.header = header
    for d in detections:
        m = detection2d()
        m.header = header
        cx, cy, w, h = (float(v) for v in d.box)  # rclpy needs floats for float64 fields
        m.bbox.center.position.x, m.bbox.center.position.y = cx, cy
        m.bbox.size_x, m.bbox.size_y = w, h
        hyp = hypothesis_with_pose()
        hyp.hypothesis.class_id = d.label
        hyp.hypothesis.score = float(d.score)
        m.results = [hyp]
        out.detections.append(m)
    return out


def detection_info_msg(stamp: Time, frame_id: str, goal: str, object_phrases: list[str],
                       room_phrases: list[str], backend: str, model: str,
                       threshold: float) -> Any:
    """The ``esc_interfaces/DetectionInfo`` that says what the detections mean."""
    msg = esc_msg.DetectionInfo()
    msg.header.stamp, msg.header.frame_id = stamp, frame_id
    msg.goal = goal
    msg.object_phrases, msg.room_phrases = list(object_phrases), list(room_phrases)
    msg.backend, msg.model, msg.threshold = backend, model, float(threshold)
    return msg


SEMANTIC_MARKER_STRIDE = 4  # room cells drawn: one in 4 x 4 (0.2 m at 5 cm cells)


def _label_colour(label: str) -> tuple[float, float, float]:
    """A fixed colour per label (the same in every run: a hash, not Python's salted one)."""
    h = 0
    for ch in label:
        h = (h * 131 + ord(ch)) % 1_000_003
    hue = (h % 360) / 360.0
    i = int(hue * 6) % 6
    f = hue * 6 - int(hue * 6)
    v, s = 0.95, 0.65
    p, q, t = v * (1 - s), v * (1 - s * f), v * (1 - s * (1 - f))
    return [(v, t, p), (q, v, p), (p, v, t), (p, q, v), (t, p, v), (v, p, q)][i]


def semantic_markers(semantic: Any, header: Any, stride: int = SEMANTIC_MARKER_STRIDE) -> Any:
    """An RViz view of a semantic map (``/esc/semantic_map/markers``).

    Namespaces: ``objects`` (a sphere per object instance at its map-frame position, 0.25 m),
    ``object_labels`` (its label and observation count above it), ``rooms`` (one cube list per
    room label over the cells it holds, one cell in ``stride`` x ``stride``, at z = 0) and
    ``room_labels`` (each room label at the centroid of its cells). The first marker deletes
    the previous view. Colours are fixed per label.

    :param semantic: an :class:`esc.mapping.semantic.SemanticMap`.
    :param header: the header of the navigation map it belongs to (frame ``map``).
    """
    arr = MarkerArray()
    clear = Marker()
    clear.header, clear.action = header, Marker.DELETEALL
    arr.markers.append(clear)
    for inst in semantic.instances:
        r, g, b = _label_colour(inst.label)
        m = Marker()
        m.header, m.ns, m.id = header, "objects", int(inst.id)
        m.type, m.action = Marker.SPHERE, Marker.ADD
        m.pose.position.x, m.pose.position.y = float(inst.position[0]), float(inst.position[1])
        m.pose.position.z = float(inst.position[2])
        m.pose.orientation.w = 1.0
        m.scale.x = m.scale.y = m.scale.z = 0.25
        m.color.r, m.color.g, m.color.b, m.color.a = r, g, b, 0.9
        arr.markers.append(m)
        t = Marker()
        t.header, t.ns, t.id = header, "object_labels", int(inst.id)
        t.type, t.action = Marker.TEXT_VIEW_FACING, Marker.ADD
        t.pose.position.x, t.pose.position.y = m.pose.position.x, m.pose.position.y
        t.pose.position.z = m.pose.position.z + 0.35
        t.pose.orientation.w = 1.0
        t.scale.z = 0.25
        t.color.r = t.color.g = t.color.b = t.color.a = 1.0
        t.text = f"{inst.label} ({inst.observations})"
        arr.markers.append(t)
    geom = GridGeometry(semantic.origin, semantic.resolution_m)
    ids = np.asarray(semantic.room_ids)
    sub = ids[::stride, ::stride]
    for k, label in enumerate(semantic.room_labels, start=1):
        i, j = np.nonzero(sub == k)
        if i.size == 0:
            continue
        x, y = geom.centres(i * stride, j * stride)
        half = 0.5 * (stride - 1) * semantic.resolution_m  # the centre of the stride block
        x, y = x + half, y + half
        r, g, b = _label_colour(label)
        m = Marker()
        m.header, m.ns, m.id = header, "rooms", k
        m.type, m.action = Marker.CUBE_LIST, Marker.ADD
        m.pose.orientation.w = 1.0
        side = semantic.resolution_m * stride
        m.scale.x = m.scale.y = side
        m.scale.z = 0.02
        m.color.r, m.color.g, m.color.b, m.color.a = r, g, b, 0.35
        m.points = [Point(x=float(a), y=float(c), z=0.0) for a, c in zip(x, y, strict=True)]
        arr.markers.append(m)
        t = Marker()
        t.header, t.ns, t.id = header, "room_labels", k
        t.type, t.action = Marker.TEXT_VIEW_FACING, Marker.ADD
        t.pose.position.x, t.pose.position.y = float(np.mean(x)), float(np.mean(y))
        t.pose.position.z = 0.5
        t.pose.orientation.w = 1.0
        t.scale.z = 0.4
        t.color.r, t.color.g, t.color.b, t.color.a = r, g, b, 1.0
        t.text = label
        arr.markers.append(t)
    return arr


# -- mapping_node -----------------------------------------------------------------------------
def semantic_map_msg(semantic: SemanticMap, grid_msg: OccupancyGrid,
                     sight: npt.NDArray[np.bool_] | None = None) -> esc_msg.SemanticMap:
    """An ``esc_interfaces/SemanticMap`` of a core semantic map, with the header and grid
    geometry of its navigation map ``grid_msg``: object instances (positions in m in the
    map's frame, float32 scores, their extent's cells) and per-cell room ids and confidences
    in whole percent (:func:`esc.planner.view.room_percent`), and the sight layer ``sight``
    of the navigation map (:meth:`esc.mapping.mapper.Mapper.sight_blocked`) when given."""
    sem = esc_msg.SemanticMap()
    sem.header, sem.info = grid_msg.header, grid_msg.info
    for inst in semantic.instances:
        o = esc_msg.ObjectInstance()
        o.id, o.label, o.score, o.observations = (inst.id, inst.label, inst.score,
                                                  inst.observations)
        o.position = Point(x=inst.position[0], y=inst.position[1], z=inst.position[2])
        o.cells = sorted(inst.cells)
        sem.objects.append(o)
    sem.room_labels = list(semantic.room_labels)
    sem.room_ids = semantic.room_ids.tobytes()
    sem.room_confidence = room_percent(semantic).tobytes()
    if sight is not None:
        sem.sight_blocked = sight.astype(np.uint8).tobytes()
    return sem


def frontier_msg(f: Frontier) -> esc_msg.Frontier:
    """An ``esc_interfaces/Frontier`` of a mapped frontier (no score yet: ``total_loss`` NaN;
    a candidate when its path distance is finite)."""
    m = esc_msg.Frontier()
    m.id = f.id
    m.position = Point(x=f.position[0], y=f.position[1], z=0.0)
    m.size_cells = f.size_cells
    m.path_distance_m = f.path_distance_m
    m.candidate = math.isfinite(f.path_distance_m)
    m.total_loss = math.nan
    return m


def frontier_array_msg(fronts: list[Frontier], header: Any) -> esc_msg.FrontierArray:
    """The ``/esc/frontiers`` message: every frontier of one map, under its header."""
    out = esc_msg.FrontierArray()
    out.header = header
    out.frontiers = [frontier_msg(f) for f in fronts]
    return out


FRONTIER_MARKER_M = (0.1, 0.01, 0.6)  # sphere diameter: base, per frontier cell, largest


def frontier_markers(fronts: list[Frontier], header: Any) -> MarkerArray:
    """RViz spheres for ``/esc/frontiers/markers`` (namespace ``frontiers``, which the first
    marker clears), one per frontier, larger for longer frontiers."""
    base, per_cell, largest = FRONTIER_MARKER_M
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
        s = min(largest, base + per_cell * f.size_cells)
        m.scale.x = m.scale.y = m.scale.z = s
        m.color.r, m.color.g, m.color.b, m.color.a = 0.1, 0.6, 1.0, 0.8
        arr.markers.append(m)
    return arr


# -- planner_node -----------------------------------------------------------------------------
def pose_stamped_msg(x: float, y: float, yaw: float, stamp: Time,
                     frame_id: str) -> PoseStamped:
    """A planar ``PoseStamped``: position (m) and heading ``yaw`` (rad) in ``frame_id``."""
    pose = PoseStamped()
    pose.header.stamp, pose.header.frame_id = stamp, frame_id
    pose.pose.position.x, pose.pose.position.y = float(x), float(y)
    pose.pose.orientation = yaw_to_quaternion(yaw)
    return pose


def nav_action_msg(action: int, stamp_ns: int | None = None) -> esc_msg.NavAction:
    """An ``esc_interfaces/NavAction`` (``action``: :class:`esc.actions.NavAction`'s number),
    stamped with the observation it answers when ``stamp_ns`` is given."""
    msg = esc_msg.NavAction(action=int(action))
    if stamp_ns is not None:
        msg.header.stamp = ns_to_time(stamp_ns)
    return msg


def twist_msg(linear_x: float, angular_z: float) -> Twist:
    """A planar ``Twist``: forward speed (m/s) and turn rate (rad/s, counter-clockwise)."""
    cmd = Twist()
    cmd.linear.x, cmd.angular.z = float(linear_x), float(angular_z)
    return cmd


def scored_frontiers_msg(choice: Any, header: Any, solver: str) -> esc_msg.FrontierArray:
    """``/esc/frontiers/scored``: every candidate of a frontier choice
    (:class:`esc.planner.policy.FrontierChoice`) with its total loss and one loss per rule
    (``rule_names``, sorted), and which one was chosen."""
    arr = esc_msg.FrontierArray()
    arr.header = header
    names = sorted({n for cand in choice.candidates for n in cand.rules})
    arr.rule_names = names
    arr.method, arr.solver = choice.method, solver
    arr.has_choice, arr.chosen_id = True, int(choice.index)
    for i, cand in enumerate(choice.candidates):
        m = esc_msg.Frontier()
        m.id = i
        m.position.x, m.position.y = float(cand.x), float(cand.y)
        m.path_distance_m = float(cand.path_m)
        m.candidate = True
        m.total_loss = float(cand.loss)
        m.rule_losses = [float(cand.rules.get(n, 0.0)) for n in names]
        arr.frontiers.append(m)
    return arr


def scored_frontier_markers(choice: Any, header: Any) -> MarkerArray:
    """RViz spheres for ``/esc/frontiers/scored/markers`` (namespace ``scored_frontiers``,
    cleared first): the chosen candidate large and green, the others small and orange."""
    markers = MarkerArray()
    clear = Marker()  # this node's namespace only: mapping's frontiers stay
    clear.header, clear.ns, clear.action = header, "scored_frontiers", Marker.DELETEALL
    markers.markers.append(clear)
    for i, cand in enumerate(choice.candidates):
        mk = Marker()
        mk.header, mk.ns, mk.id = header, "scored_frontiers", i
        mk.type, mk.action = Marker.SPHERE, Marker.ADD
        mk.pose.position.x, mk.pose.position.y = float(cand.x), float(cand.y)
        mk.pose.orientation.w = 1.0
        mk.scale.x = mk.scale.y = mk.scale.z = 0.5 if i == choice.index else 0.25
        mk.color.a = 1.0
        mk.color.g = 1.0 if i == choice.index else 0.4
        mk.color.r = 0.0 if i == choice.index else 1.0
        markers.markers.append(mk)
    return markers


def find_object_feedback(phase: str, path_length_m: float, steps: int,
                         target_xy: tuple[float, float] | None, distance_remaining_m: float,
                         frame_id: str) -> Any:
    """The ``find_object`` action's feedback: the search's phase, path so far (m), steps, the
    current target in ``frame_id`` (``has_frontier`` false without one) and Nav2's distance
    remaining (m, NaN when Nav2 does not drive)."""
    from esc_interfaces.action import FindObject

    fb = FindObject.Feedback()
    fb.phase = phase
    fb.path_length_m = float(path_length_m)
    fb.steps = steps
    fb.has_frontier = target_xy is not None
    fb.distance_remaining_m = distance_remaining_m
    if target_xy is not None:
        fb.current_frontier.header.frame_id = frame_id
        fb.current_frontier.pose.position.x = float(target_xy[0])
        fb.current_frontier.pose.position.y = float(target_xy[1])
    return fb


def find_object_result(success: bool, reason: str, path_length_m: float, steps: int,
                       goal_xy: tuple[float, float] | None = None) -> Any:
    """The ``find_object`` action's result; ``goal_xy``: where the goal was detected (m)."""
    from esc_interfaces.action import FindObject

    result = FindObject.Result()
    result.success, result.reason = success, reason
    if goal_xy is not None:
        result.goal_detected = True
        result.goal_position.x, result.goal_position.y = (float(v) for v in goal_xy)
    result.path_length_m = float(path_length_m)
    result.steps = steps
    return result


# -- reasoning_node ---------------------------------------------------------------------------
def prior_table_msg(result: Any, stamp: Time) -> esc_msg.PriorTable:
    """An ``esc_interfaces/PriorTable`` of a :class:`esc.reasoning.service.PriorResult`."""
    table = esc_msg.PriorTable()
    table.header.stamp = stamp
    table.goal, table.kind = result.goal, result.kind
    table.labels = list(result.candidates)
    table.scores = [float(s) for s in result.scores]
    table.backend, table.model, table.prompt_version = (result.backend, result.model,
                                                        result.prompt_version)
    return table


def prior_scores(msg: Any) -> dict[str, float]:
    """Score per label of a ``PriorTable``.

    :raises ConversionError: when labels and scores disagree or a score is outside [0, 1].
    """
    if len(msg.labels) != len(msg.scores) or not all(0.0 <= s <= 1.0 for s in msg.scores):
        raise ConversionError("labels and scores disagree or a score is outside [0, 1]")
    return dict(zip(msg.labels, msg.scores, strict=True))


# -- sim_bridge_node --------------------------------------------------------------------------
NO_DISTANCE_M = 1e9  # what an infinite distance is written as (no path to the goal)


def episode_metrics_msg(episode: Any, reason: str, result: Any,
                        stamp: Time) -> esc_msg.EpisodeMetrics:
    """``/sim/episode_metrics`` of an episode (:class:`esc.sim.episodes.Episode`) that ended
    for ``reason``, with its :class:`esc.sim.metrics.EpisodeResult`; infinite distances are
    written as :data:`NO_DISTANCE_M`."""
    m = esc_msg.EpisodeMetrics()
    m.header.stamp = stamp
    m.episode_id, m.house_seed, m.goal = episode.episode_id, episode.house_seed, episode.goal
    m.reason, m.success, m.spl, m.softspl = reason, result.success, result.spl, result.softspl
    m.d0_m, m.distance_to_goal_m = result.d0_m, min(result.distance_to_goal_m, NO_DISTANCE_M)
    m.path_length_m, m.steps = result.path_length_m, result.steps
    m.goal_ever_in_view, m.stuck = result.goal_ever_in_view, result.stuck
    m.frontier_distances_m = [min(d, NO_DISTANCE_M) for d in result.frontier_distances_m]
    return m


def robot_tf_msg(x: float, y: float, yaw: float, base_T_link: Matrix, stamp: Time) -> Any:
    """The simulator's ``/tf`` of one step (a ``tf2_msgs/TFMessage``; needs tf2_msgs):
    ``odom -> base_link`` at the planar pose ``(x, y, yaw)`` (m, rad, in ``odom``) and
    ``base_link -> camera_link``, the 4x4 camera mount ``base_T_link`` (tilted by the LOOK
    actions: a joint)."""
    from tf2_msgs.msg import TFMessage

    return TFMessage(transforms=[
        matrix_to_transform(planar_T(x, y, yaw), ODOM_FRAME, BASE_FRAME, stamp),
        matrix_to_transform(base_T_link, BASE_FRAME, CAMERA_LINK, stamp)])


def static_tf_msg(stamp: Time) -> Any:
    """The simulator's ``/tf_static`` (a ``tf2_msgs/TFMessage``; needs tf2_msgs), the fixed
    part of the tree: ``map -> odom`` (identity: its odometry is perfect) and
    ``camera_link -> camera_color_optical_frame`` (the REP-103 rotation)."""
    from tf2_msgs.msg import TFMessage

    link_t_optical = np.eye(4)
    link_t_optical[:3, :3] = LINK_R_OPTICAL
    return TFMessage(transforms=[
        matrix_to_transform(np.eye(4), MAP_FRAME, ODOM_FRAME, stamp),
        matrix_to_transform(link_t_optical, CAMERA_LINK, OPTICAL_FRAME, stamp)])


def instance_table_msg(house_seed: int, instances: list[Any], stamp: Time,
                       frame_id: str = "map") -> esc_msg.InstanceTable:
    """``/sim/semantic/instance_table``: category, room and room type of every instance id
    of the simulated house (``instances``: :class:`esc.sim.world` instances, sorted by id)."""
    t = esc_msg.InstanceTable()
    t.header.stamp = stamp
    t.header.frame_id = frame_id
    t.house_seed = house_seed
    items = sorted(instances, key=lambda i: i.id)
    t.ids = [i.id for i in items]
    t.categories = [i.category for i in items]
    t.rooms = [i.room for i in items]
    t.room_types = [i.room_type for i in items]
    return t
