"""The semantic map: object instances and room labels over the navigation grid (section 3.1).

Objects: "we take the center of a bounding box and project it to a 2D location" — the box
centre's depth (median of a small window, robust to the box edge) is back-projected to a
map-frame point; a detection with the same label within ``merge_distance_m`` of an instance is
fused into it (position: score-weighted mean; score: the highest seen), else starts a new one.
Rooms: "we project all the pixels in a bounding box into a 2D map and record the projected
locations as the corresponding room" — every valid depth pixel of the box goes to its cell,
which takes the room label when the detection's confidence is at least the cell's current
one. Long-range rule (appendix A.4): an object whose box centre has no depth within range is
not recorded unless it is the goal, which the planner heads towards instead.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from esc.camera import CameraIntrinsics
from esc.mapping.projection import back_project


@dataclass
class Instance:
    """One object of the semantic map (map frame, metres)."""

    id: int
    label: str
    score: float
    position: tuple[float, float, float]
    observations: int
    weight: float  # sum of fused scores, for the running mean


def box_center_depth(depth_m: npt.NDArray[np.floating], cx: float, cy: float,
                     size_x: float, size_y: float, max_depth_m: float) -> float:
    """Median valid depth in the central fifth of a box, metres (NaN when none)."""
    h, w = depth_m.shape
    hx, hy = max(size_x / 10.0, 1.0), max(size_y / 10.0, 1.0)
    u0, u1 = int(max(math.floor(cx - hx), 0)), int(min(math.ceil(cx + hx) + 1, w))
    v0, v1 = int(max(math.floor(cy - hy), 0)), int(min(math.ceil(cy + hy) + 1, h))
    win = depth_m[v0:v1, u0:u1]
    ok = win[np.isfinite(win) & (win > 0) & (win < max_depth_m - 1e-3)]
    return float(np.median(ok)) if ok.size else math.nan


def pixel_to_map(u: float, v: float, z: float, k: CameraIntrinsics,
                 map_t_camera: npt.NDArray[np.float64]) -> tuple[float, float, float]:
    """Map-frame point of pixel ``(u, v)`` at z-depth ``z``."""
    p = np.array([(u - k.cx) * z / k.fx, (v - k.cy) * z / k.fy, z, 1.0])
    q = map_t_camera @ p
    return float(q[0]), float(q[1]), float(q[2])


class SemanticMap:
    """Object instances and per-cell room labels on the navigation map's grid.

    :param cells: (rows, cols), as the navigation map.
    :param resolution_m: cell side, metres.
    :param origin: map-frame corner of cell (0, 0), metres.
    :param merge_distance_m: same-label detections closer than this are one instance.
    """

    def __init__(self, cells: tuple[int, int], resolution_m: float,
                 origin: tuple[float, float], merge_distance_m: float = 0.8) -> None:
        self.cells, self.resolution_m, self.origin = cells, resolution_m, origin
        self.merge_distance_m = merge_distance_m
        self.instances: list[Instance] = []
        self.room_labels: list[str] = []
        self.room_ids = np.zeros(cells, np.uint8)  # 0 = none, k = room_labels[k - 1]
        self.room_confidence = np.zeros(cells, np.float32)

    def add_object(self, label: str, score: float, position: tuple[float, float, float]
                   ) -> Instance:
        """Fuse one object detection at a map-frame position."""
        best, best_d = None, self.merge_distance_m
        for inst in self.instances:
            if inst.label != label:
                continue
            d = math.dist(inst.position[:2], position[:2])
            if d <= best_d:
                best, best_d = inst, d
        if best is None:
            best = Instance(len(self.instances) + 1, label, score, position, 1, score)
            self.instances.append(best)
            return best
        w = best.weight + score
        best.position = tuple((np.asarray(best.position) * best.weight
                               + np.asarray(position) * score) / w)
        best.weight, best.score = w, max(best.score, score)
        best.observations += 1
        return best

    def add_room(self, label: str, score: float, xy: npt.NDArray[np.floating]) -> int:
        """Label the cells under map-frame points ``xy`` (N, 2) with a room; return cells set."""
        if label not in self.room_labels:
            if len(self.room_labels) >= 255:
                raise ValueError("more than 255 room labels")
            self.room_labels.append(label)
        rid = self.room_labels.index(label) + 1
        j = np.floor((xy[:, 0] - self.origin[0]) / self.resolution_m).astype(np.int64)
        i = np.floor((xy[:, 1] - self.origin[1]) / self.resolution_m).astype(np.int64)
        rows, cols = self.cells
        ok = (i >= 0) & (i < rows) & (j >= 0) & (j < cols)
        i, j = i[ok], j[ok]
        take = score >= self.room_confidence[i, j]
        i, j = i[take], j[take]
        self.room_ids[i, j] = rid
        self.room_confidence[i, j] = score
        return int(i.size)

    def add_room_box(self, label: str, score: float, depth_m: npt.NDArray[np.floating],
                     box: tuple[float, float, float, float], k: CameraIntrinsics,
                     map_t_camera: npt.NDArray[np.float64], max_depth_m: float) -> int:
        """Project every valid pixel of a room box ``(cx, cy, size_x, size_y)`` (px)."""
        cx, cy, sx, sy = box
        h, w = depth_m.shape
        u0, u1 = max(int(cx - sx / 2), 0), min(math.ceil(cx + sx / 2), w)
        v0, v1 = max(int(cy - sy / 2), 0), min(math.ceil(cy + sy / 2), h)
        if u0 >= u1 or v0 >= v1:
            return 0
        masked = np.full_like(depth_m, np.nan, dtype=np.float32)
        masked[v0:v1, u0:u1] = depth_m[v0:v1, u0:u1]
        pts = back_project(masked, k, map_t_camera, max_depth_m)
        return self.add_room(label, score, pts[:, :2])
