"""The planner's view of the maps, quantised exactly as the mapping node's messages carry it.

``esc eval --graph inproc`` and the ROS graph must take the same decisions: both build the
planner's inputs through these functions (object scores as float32, room confidences in whole
percent, as in ``esc_interfaces/SemanticMap``).
"""

from __future__ import annotations

import math

import numpy as np

from esc.mapping.frontiers import Frontier
from esc.mapping.semantic import SemanticMap
from esc.perception.detection import Detection
from esc.planner.groundings import RoomLayer, SemanticObject


def quantised_objects(semantic: SemanticMap) -> list[SemanticObject]:
    """The semantic map's instances with float32 scores."""
    return [SemanticObject(i.label, float(np.float32(i.score)), float(i.position[0]),
                           float(i.position[1]), i.id, tuple(sorted(i.cells)))
            for i in semantic.instances]


def room_percent(semantic: SemanticMap) -> np.ndarray:
    """Room confidences in whole percent (uint8), as published."""
    return np.clip(np.round(semantic.room_confidence * 100), 0, 100).astype(np.uint8)


def message_resolution(resolution_m: float) -> float:
    """A cell size as ``nav_msgs/MapMetaData.resolution`` (float32) carries it."""
    return float(np.float32(resolution_m))


def rooms_from_percent(room_ids: np.ndarray, percent: np.ndarray, labels: tuple[str, ...],
                       resolution_m: float, origin: tuple[float, float]) -> RoomLayer:
    """A room layer from per-cell room ids (uint8, 0: none) and confidences in whole percent
    (uint8), as ``esc_interfaces/SemanticMap`` carries them (cell size in m, origin in m)."""
    conf = percent.astype(np.float32) / np.float32(100.0)
    return RoomLayer(room_ids.copy(), conf, labels, resolution_m, origin)


def quantised_rooms(semantic: SemanticMap) -> RoomLayer:
    """The room layer with confidences read back from whole percent (and the float32 cell
    size of the map message)."""
    return rooms_from_percent(semantic.room_ids, room_percent(semantic),
                              tuple(semantic.room_labels),
                              message_resolution(semantic.resolution_m), semantic.origin)


def quantised_frontiers(frontiers: list[Frontier]) -> list[Frontier]:
    """Frontiers with float32 path distances (``esc_interfaces/Frontier.path_distance_m``)."""
    return [Frontier(f.id, f.position, f.size_cells, float(np.float32(f.path_distance_m)),
                     f.cell) for f in frontiers]


def far_goal_bearing(detections: list[Detection], goal: str, fx: float, cx: float
                     ) -> float | None:
    """Bearing (rad, counter-clockwise from the camera axis) of the best detection of
    ``goal`` in this frame, None when there is none. The policy uses it only while the
    semantic map holds no goal instance, i.e. when the goal was seen beyond the depth range
    (appendix A.4's long-distance goal)."""
    cand = [d for d in detections if d.label == goal]
    if not cand or not fx > 0:
        return None
    best = max(cand, key=lambda d: d.score)
    return float(-math.atan2(best.box[0] - cx, fx))


def odometry_pose(pose: tuple[float, float, float]) -> tuple[float, float, float]:
    """``pose`` as it reads after a trip through ``nav_msgs/Odometry`` (yaw to a quaternion
    and back, bit for bit as :mod:`esc.ros.convert` does), so in-process runs see what the
    nodes see."""
    x, y, yaw = pose
    qz, qw = math.sin(yaw / 2.0), math.cos(yaw / 2.0)
    return (float(x), float(y),
            math.atan2(2.0 * (qw * qz + 0.0 * 0.0), 1.0 - 2.0 * (0.0 * 0.0 + qz * qz)))
