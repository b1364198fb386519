"""Conversions between ROS messages and numpy / core types: the only place that does them.

Every function validates what it reads and raises :class:`ConversionError` with a one-line
reason (wrong encoding, size mismatch, NaN pose, ...), so nodes can log it and go on.
"""

from __future__ import annotations

import array
import math
from typing import Any

import numpy as np
import numpy.typing as npt
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Quaternion
from nav_msgs.msg import MapMetaData, OccupancyGrid, Odometry
from sensor_msgs.msg import CameraInfo, Image

from esc.camera import CameraIntrinsics
from esc.frames import FrameError, Matrix, matrix_quaternion, quaternion_matrix
from esc.gridcells import GridGeometry
from esc.perception.detection import Detection

# Largest image we accept (elements), 4K RGB: protects the nodes from absurd messages.
MAX_IMAGE_PIXELS = 4096 * 2160
# Largest coordinate we accept in a pose (m): anything farther is a broken message.
MAX_COORD_M = 1e6


class ConversionError(ValueError):
    """A message that cannot be converted, with a one-line reason."""


_ENCODINGS: dict[str, tuple[np.dtype, int]] = {
    "rgb8": (np.dtype(np.uint8), 3),
    "bgr8": (np.dtype(np.uint8), 3),
    "mono8": (np.dtype(np.uint8), 1),
    "32FC1": (np.dtype(np.float32), 1),
    "16UC1": (np.dtype(np.uint16), 1),
    "32SC1": (np.dtype(np.int32), 1),
}


def time_to_ns(t: Time) -> int:
    """A ``builtin_interfaces/Time`` in integer nanoseconds."""
    return int(t.sec) * 1_000_000_000 + int(t.nanosec)


def ns_to_time(ns: int) -> Time:
    """Integer nanoseconds as a ``builtin_interfaces/Time``."""
    return Time(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000))


def image_to_array(msg: Image, expected: tuple[str, ...] | None = None) -> npt.NDArray:
    """The pixels of an image message as an (H, W) or (H, W, C) array (a copy).

    :param expected: encodings the caller accepts; any known encoding when None.
    :raises ConversionError: unknown or unexpected encoding, inconsistent size or step.
    """
    enc = msg.encoding
    if enc not in _ENCODINGS:
        raise ConversionError(f"unsupported image encoding {enc!r}")
    if expected is not None and enc not in expected:
        raise ConversionError(f"image encoding {enc!r}, expected one of {', '.join(expected)}")
    dtype, channels = _ENCODINGS[enc]
    h, w = int(msg.height), int(msg.width)
    if h < 1 or w < 1 or h * w > MAX_IMAGE_PIXELS:
        raise ConversionError(f"image size {w}x{h} outside 1..{MAX_IMAGE_PIXELS} pixels")
    row = w * channels * dtype.itemsize
    if msg.step < row:
        raise ConversionError(f"image step {msg.step} < width * pixel size {row}")
    data = msg.data
    if len(data) != msg.step * h:
        raise ConversionError(f"image data has {len(data)} bytes, expected step*height "
                              f"{msg.step * h}")
    buf = np.frombuffer(bytes(data), dtype=np.uint8).reshape(h, msg.step)[:, :row]
    arr = buf.copy().view(dtype.newbyteorder(">" if msg.is_bigendian else "<"))
    arr = arr.astype(dtype, copy=False)
    return arr.reshape(h, w, channels) if channels > 1 else arr.reshape(h, w)


def array_to_image(arr: npt.NDArray, encoding: str, stamp: Time, frame_id: str) -> Image:
    """An image message from an array whose dtype and channels match ``encoding``.

    :raises ConversionError: when the array does not fit the encoding.
    """
    if encoding not in _ENCODINGS:
        raise ConversionError(f"unsupported image encoding {encoding!r}")
    dtype, channels = _ENCODINGS[encoding]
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


def depth_to_metres(msg: Image) -> npt.NDArray[np.float32]:
    """A depth image in metres (NaN = no reading): 32FC1 metres, or 16UC1 millimetres with 0 for
    no reading (what RealSense, Kinect-style and OAK drivers publish, REP 118).

    :raises ConversionError: another encoding, or a size that does not match its fields.
    """
    from esc.mapping.mapper import depth_from_16uc1

    raw = image_to_array(msg, expected=("32FC1", "16UC1"))
    if msg.encoding == "16UC1":
        return depth_from_16uc1(raw)
    return raw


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


def intrinsics_from_msg(msg: CameraInfo) -> CameraIntrinsics:
    """Intrinsics from a ``CameraInfo`` (its K matrix).

    :raises ConversionError: for a zero or non-finite K, or a zero size.
    """
    k = list(msg.k)
    if len(k) != 9 or not all(math.isfinite(v) for v in k):
        raise ConversionError("camera_info K is not 9 finite numbers")
    try:
        return CameraIntrinsics(int(msg.width), int(msg.height), k[0], k[4], k[2], k[5])
    except ValueError as exc:
        raise ConversionError(f"camera_info: {exc}") from None


def yaw_to_quaternion(yaw: float) -> Quaternion:
    """A rotation about +z by ``yaw`` radians."""
    return Quaternion(x=0.0, y=0.0, z=math.sin(yaw / 2.0), w=math.cos(yaw / 2.0))


def quaternion_to_yaw(q: Quaternion) -> float:
    """Yaw (rotation about +z, radians in (-pi, pi]) of a quaternion."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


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


def odometry_to_pose2d(msg: Odometry) -> tuple[float, float, float]:
    """``(x, y, yaw)`` of an odometry message, metres and radians.

    :raises ConversionError: for a non-finite pose or a non-unit quaternion.
    """
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    vals = (p.x, p.y, p.z, q.x, q.y, q.z, q.w)
    if not all(math.isfinite(v) for v in vals):
        raise ConversionError("odometry pose is not finite")
    if not all(abs(v) <= MAX_COORD_M for v in (p.x, p.y, p.z)):
        raise ConversionError(f"odometry position beyond {MAX_COORD_M:g} m")
    if not all(abs(v) <= 2.0 for v in (q.x, q.y, q.z, q.w)):  # squares must not overflow
        raise ConversionError("odometry quaternion is not a unit quaternion")
    norm = math.sqrt(q.x**2 + q.y**2 + q.z**2 + q.w**2)
    if abs(norm - 1.0) > 1e-3:
        raise ConversionError(f"odometry quaternion norm {norm:.4f} is not 1")
    return float(p.x), float(p.y), quaternion_to_yaw(q)


def transform_to_matrix(msg: Any) -> Matrix:
    """The 4x4 ``parent_T_child`` of a ``geometry_msgs/TransformStamped``.

    :raises ConversionError: for a non-finite translation or a non-unit rotation.
    """
    v, q = msg.transform.translation, msg.transform.rotation
    if not all(math.isfinite(a) and abs(a) < 1e9 for a in (v.x, v.y, v.z)):
        raise ConversionError("translation is not finite")
    try:
        r = quaternion_matrix(q.x, q.y, q.z, q.w)
    except FrameError as exc:
        raise ConversionError(str(exc)) from None
    t = np.eye(4)
    t[:3, :3] = r
    t[:3, 3] = (v.x, v.y, v.z)
    return t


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


def msg_to_grid(msg: OccupancyGrid) -> npt.NDArray[np.int8]:
    """The (height, width) int8 array of an ``OccupancyGrid``.

    :raises ConversionError: when the data length does not match width * height.
    """
    h, w = int(msg.info.height), int(msg.info.width)
    data = np.asarray(msg.data, dtype=np.int8)
    if data.size != h * w:
        raise ConversionError(f"grid data has {data.size} cells, expected {w}x{h}")
    return data.reshape(h, w)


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
    from esc_interfaces.msg import DetectionInfo

    msg = DetectionInfo()
    msg.header.stamp, msg.header.frame_id = stamp, frame_id
    msg.goal = goal
    msg.object_phrases, msg.room_phrases = list(object_phrases), list(room_phrases)
    msg.backend, msg.model, msg.threshold = backend, model, float(threshold)
    return msg


def instance_table(msg: Any) -> tuple[dict[int, str], dict[int, str], dict[int, str]]:
    """Categories, room types and room names by instance id of an ``InstanceTable``."""
    n = len(msg.ids)
    if not (len(msg.categories) == len(msg.room_types) == len(msg.rooms) == n):
        raise ConversionError(f"instance table with {n} ids but {len(msg.categories)} "
                              f"categories, {len(msg.room_types)} room types and "
                              f"{len(msg.rooms)} rooms")
    ids = [int(i) for i in msg.ids]
    return (dict(zip(ids, msg.categories, strict=True)),
            dict(zip(ids, msg.room_types, strict=True)),
            dict(zip(ids, msg.rooms, strict=True)))


def detections_from_msg(msg: Any) -> list[Detection]:
    """Core detections of a ``Detection2DArray``: each one's best hypothesis."""
    out = []
    for det in msg.detections:
        if not det.results:
            continue
        hyp = max(det.results, key=lambda r: r.hypothesis.score).hypothesis
        b = det.bbox
        out.append(Detection(hyp.class_id, float(hyp.score),
                             (float(b.center.position.x), float(b.center.position.y),
                              float(b.size_x), float(b.size_y))))
    return out


def planner_view(grid_msg: Any, semantic_msg: Any, frontiers_msg: Any) -> Any:
    """The planner's :class:`esc.planner.policy.MapView` of one step's three map messages.

    :raises ConversionError: when their sizes or frames disagree.
    """
    from esc.mapping.frontiers import Frontier
    from esc.planner.groundings import RoomLayer, SemanticObject
    from esc.planner.policy import MapView

    grid = msg_to_grid(grid_msg)
    info = grid_msg.info
    res = float(info.resolution)
    if not (math.isfinite(res) and res > 0):
        raise ConversionError(f"map resolution must be a positive number of metres, got {res}")
    origin = (float(info.origin.position.x), float(info.origin.position.y))
    geometry = GridGeometry(origin, res)
    frames = {grid_msg.header.frame_id, semantic_msg.header.frame_id,
              frontiers_msg.header.frame_id}
    if len(frames) != 1:
        raise ConversionError(f"map, semantic map and frontiers in different frames {frames}")
    n = grid.size
    if len(semantic_msg.room_ids) not in (0, n) or len(semantic_msg.room_confidence) not in (
            0, n):
        raise ConversionError(f"semantic map layers of {len(semantic_msg.room_ids)} cells for "
                              f"a {grid.shape[1]}x{grid.shape[0]} map")
    rooms = None
    if len(semantic_msg.room_ids) == n and semantic_msg.room_labels:
        ids = np.frombuffer(bytes(semantic_msg.room_ids), np.uint8).reshape(grid.shape)
        conf = np.frombuffer(bytes(semantic_msg.room_confidence), np.uint8).reshape(
            grid.shape).astype(np.float32) / np.float32(100.0)
        rooms = RoomLayer(ids.copy(), conf, tuple(semantic_msg.room_labels), res, origin)
    objects = [SemanticObject(o.label, float(o.score), float(o.position.x),
                              float(o.position.y)) for o in semantic_msg.objects
               if math.isfinite(o.position.x) and math.isfinite(o.position.y)]
    fronts = []
    for f in frontiers_msg.frontiers:
        x, y = float(f.position.x), float(f.position.y)
        i, j = geometry.cell(x, y)
        fronts.append(Frontier(int(f.id), (x, y), int(f.size_cells), float(f.path_distance_m),
                               (i, j)))
    return MapView(grid, res, origin, fronts, objects, rooms)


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
    from visualization_msgs.msg import Marker, MarkerArray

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
    from geometry_msgs.msg import Point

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
