"""Decoding of ROS messages into numpy arrays and core types (ROS-free, duck-typed).

The functions read messages by their field names only, so they take rclpy's message objects
(the nodes, through :mod:`esc.ros.convert`, which re-exports them) and rosbags' deserialised
ones (``esc demo``'s report, :mod:`esc.demo`) alike, with the same checks. Every function
validates what it reads and raises :class:`ConversionError` with a one-line reason (wrong
encoding, size mismatch, NaN pose, ...), so a caller can log it and go on. Building messages
is :mod:`esc.ros.convert`'s.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt

from esc.camera import CameraIntrinsics
from esc.frames import FrameError, Matrix, quaternion_matrix
from esc.gridcells import GridGeometry
from esc.perception.detection import Detection

# Largest image we accept (elements), 4K RGB: protects the nodes from absurd messages.
MAX_IMAGE_PIXELS = 4096 * 2160
# Largest coordinate we accept in a pose (m): anything farther is a broken message.
MAX_COORD_M = 1e6


class ConversionError(ValueError):
    """A message that cannot be converted, with a one-line reason."""


# Image encodings understood: numpy dtype and channels of each.
ENCODINGS: dict[str, tuple[np.dtype, int]] = {
    "rgb8": (np.dtype(np.uint8), 3),
    "bgr8": (np.dtype(np.uint8), 3),
    "mono8": (np.dtype(np.uint8), 1),
    "32FC1": (np.dtype(np.float32), 1),
    "16UC1": (np.dtype(np.uint16), 1),
    "32SC1": (np.dtype(np.int32), 1),
}


def time_to_ns(t: Any) -> int:
    """A ``builtin_interfaces/Time`` in integer nanoseconds."""
    return int(t.sec) * 1_000_000_000 + int(t.nanosec)



def image_to_array(msg: Any, expected: tuple[str, ...] | None = None) -> npt.NDArray[Any]:
    """The pixels of an image message as an (H, W) or (H, W, C) array (a copy).

    :param expected: encodings the caller accepts; any known encoding when None.
    :raises ConversionError: unknown or unexpected encoding, inconsistent size or step.
    """
    enc = msg.encoding
    if enc not in ENCODINGS:
        raise ConversionError(f"unsupported image encoding {enc!r}")
    if expected is not None and enc not in expected:
        raise ConversionError(f"image encoding {enc!r}, expected one of {', '.join(expected)}")
    dtype, channels = ENCODINGS[enc]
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



def depth_to_metres(msg: Any) -> npt.NDArray[np.float32]:
    """A depth image in metres (NaN = no reading): 32FC1 metres, or 16UC1 millimetres with 0 for
    no reading (what RealSense, Kinect-style and OAK drivers publish, REP 118).

    :raises ConversionError: another encoding, or a size that does not match its fields.
    """
    from esc.mapping.mapper import depth_from_16uc1

    raw = image_to_array(msg, expected=("32FC1", "16UC1"))
    if msg.encoding == "16UC1":
        return depth_from_16uc1(raw)
    return raw



def intrinsics_from_msg(msg: Any) -> CameraIntrinsics:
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



def quaternion_to_yaw(q: Any) -> float:
    """Yaw (rotation about +z, radians in (-pi, pi]) of a quaternion."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))



def odometry_to_pose2d(msg: Any) -> tuple[float, float, float]:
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


def twist_values(msg: Any) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """``(linear, angular)`` of a ``geometry_msgs/Twist``, each ``(x, y, z)`` (m/s, rad/s),
    unchecked (:func:`esc.sim.referee.cmd_vel_refusal` checks a command)."""
    lin, ang = msg.linear, msg.angular
    return (float(lin.x), float(lin.y), float(lin.z)), (float(ang.x), float(ang.y), float(ang.z))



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



def msg_to_grid(msg: Any) -> npt.NDArray[np.int8]:
    """The (height, width) int8 array of an ``OccupancyGrid``.

    :raises ConversionError: when the data length does not match width * height.
    """
    h, w = int(msg.info.height), int(msg.info.width)
    data = np.asarray(msg.data, dtype=np.int8)
    if data.size != h * w:
        raise ConversionError(f"grid data has {data.size} cells, expected {w}x{h}")
    return data.reshape(h, w)



MAX_NAME_CHARS = 100  # longest category or room name accepted in an instance table


def _table_name(text: str) -> bool:
    """A category or room name: printable, not blank, no outer spaces, at most
    :data:`MAX_NAME_CHARS` characters."""
    return (0 < len(text) <= MAX_NAME_CHARS and text.isprintable()
            and text == text.strip())


def instance_table(msg: Any) -> tuple[dict[int, str], dict[int, str], dict[int, str]]:
    """Categories, room types and room names by instance id of an ``InstanceTable``.

    A house's table is published once and latched, so a table accepted in error would stay
    until the next house: everything is checked (issue 31: ``esc bench fuzz`` found that a
    malformed table whose arrays had equal lengths — an empty one — replaced the real one,
    and the simulated detector found nothing for the rest of the episode).

    :raises ConversionError: arrays of different lengths, no instances, a repeated id, a
        name that is blank, too long or not printable, or a house seed outside
        0 … 2^31 − 1.
    """
    n = len(msg.ids)
    if not (len(msg.categories) == len(msg.room_types) == len(msg.rooms) == n):
        raise ConversionError(f"instance table with {n} ids but {len(msg.categories)} "
                              f"categories, {len(msg.room_types)} room types and "
                              f"{len(msg.rooms)} rooms")
    if n == 0:
        raise ConversionError("instance table with no instances")
    if not 0 <= int(msg.house_seed) < 2**31:
        raise ConversionError(f"instance table of house seed {int(msg.house_seed)}: "
                              "expected 0 .. 2^31 - 1")
    ids = [int(i) for i in msg.ids]
    if len(set(ids)) != n:
        raise ConversionError(f"instance table with {n - len(set(ids))} repeated ids")
    for field, what in (("categories", "category"), ("rooms", "room"),
                        ("room_types", "room type")):
        bad = next((t for t in getattr(msg, field) if not _table_name(t)), None)
        if bad is not None:
            raise ConversionError(f"instance table with a {what} name {bad[:40]!r}: "
                                  f"expected printable text of 1 .. {MAX_NAME_CHARS} "
                                  "characters")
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
    from esc.planner.groundings import SemanticObject
    from esc.planner.policy import MapView
    from esc.planner.view import rooms_from_percent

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
        percent = np.frombuffer(bytes(semantic_msg.room_confidence), np.uint8).reshape(
            grid.shape)
        rooms = rooms_from_percent(ids, percent, tuple(semantic_msg.room_labels), res, origin)
    if len(semantic_msg.sight_blocked) not in (0, n):
        raise ConversionError(f"semantic map sight layer of {len(semantic_msg.sight_blocked)} "
                              f"cells for a {grid.shape[1]}x{grid.shape[0]} map")
    sight = None
    if len(semantic_msg.sight_blocked) == n:
        sight = np.frombuffer(bytes(semantic_msg.sight_blocked), np.uint8).reshape(
            grid.shape) != 0
    # An extent cell off the grid is dropped (the planner reads only cells of this grid).
    objects = [SemanticObject(o.label, float(o.score), float(o.position.x),
                              float(o.position.y), int(o.id),
                              tuple(int(c) for c in o.cells if int(c) < n))
               for o in semantic_msg.objects
               if math.isfinite(o.position.x) and math.isfinite(o.position.y)]
    fronts = []
    for f in frontiers_msg.frontiers:
        x, y = float(f.position.x), float(f.position.y)
        i, j = geometry.cell(x, y)
        fronts.append(Frontier(int(f.id), (x, y), int(f.size_cells), float(f.path_distance_m),
                               (i, j)))
    return MapView(grid, res, origin, fronts, objects, rooms, sight)
