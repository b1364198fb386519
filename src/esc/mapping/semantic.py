"""The semantic map: object instances and room labels over the navigation grid (section 3.1).

Objects: "we take the center of a bounding box and project it to a 2D location" — the box
centre's depth (median of a small window, robust to the box edge) is back-projected to a
map-frame point; a detection with the same label within ``merge_distance_m`` of an instance is
fused into it (position: score-weighted mean; score: the highest seen), else starts a new one.
Each instance also keeps its **extent**: the cells under the box's pixels above the floor whose
depth lies within the object's own depth behind the front of what the box holds (its 25th
depth percentile above the floor; the object's depth: half the box's width in metres, at least
two cells), so the wall or the host behind it is left out, and a chair whose box centre sees
the wall through its frame is mapped at the chair. The union over its
detections is the footprint the planner's stop rule measures from (``Instance.cells``).
Rooms: "we project all the pixels in a bounding box into a 2D map and record the projected
locations as the corresponding room" — every valid depth pixel of the box goes to its cell,
which collects score-weighted votes per room (see :meth:`SemanticMap.add_room`; the paper
does not say how overlapping boxes are resolved). Long-range rule (appendix A.4): an object
whose box centre has no depth within range is not recorded unless it is the goal, which the
planner heads towards instead.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from esc.camera import CameraIntrinsics
from esc.gridcells import GridGeometry
from esc.mapping.projection import back_project
from esc.perception.detection import Detection


@dataclass
class Instance:
    """One object of the semantic map (map frame, metres)."""

    id: int
    label: str
    score: float
    position: tuple[float, float, float]
    observations: int
    weight: float  # sum of fused scores, for the running mean
    cells: set[int] = field(default_factory=set)  # extent: flat cell indices (i * cols + j)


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
                 map_T_camera: npt.NDArray[np.float64]) -> tuple[float, float, float]:
    """Map-frame point of pixel ``(u, v)`` at z-depth ``z``."""
    p = np.array([(u - k.cx) * z / k.fx, (v - k.cy) * z / k.fy, z, 1.0])
    q = map_T_camera @ p
    return float(q[0]), float(q[1]), float(q[2])


class SemanticMap:
    """Object instances and per-cell room labels on the navigation map's grid.

    :param cells: (rows, cols), as the navigation map.
    :param resolution_m: cell side, metres.
    :param origin: map-frame corner of cell (0, 0), metres.
    :param merge_distance_m: same-label detections closer than this are one instance.
    :param floor_band_m: an object's extent leaves out points lower than this (the floor).
    """

    def __init__(self, cells: tuple[int, int], resolution_m: float,
                 origin: tuple[float, float], merge_distance_m: float = 0.8,
                 floor_band_m: float = 0.1) -> None:
        self.cells, self.resolution_m, self.origin = cells, resolution_m, origin
        self.merge_distance_m = merge_distance_m
        self.floor_band_m = floor_band_m
        self.instances: list[Instance] = []
        self.room_labels: list[str] = []
        self.room_ids = np.zeros(cells, np.uint8)  # 0 = none, k = room_labels[k - 1]
        self.room_confidence = np.zeros(cells, np.float32)
        self._evidence: list[npt.NDArray[np.float32]] = []  # per room label, sum of scores
        self._counts: list[npt.NDArray[np.uint16]] = []  # per room label, detections

    @property
    def geometry(self) -> GridGeometry:
        """Where the grid lies (:mod:`esc.gridcells`)."""
        return GridGeometry(self.origin, self.resolution_m, self.cells)

    def add_object(self, label: str, score: float, position: tuple[float, float, float],
                   cells: npt.NDArray[np.int64] | None = None) -> Instance:
        """Fuse one object detection at a map-frame position (``cells``: the flat indices of
        its extent in this frame, :func:`object_cells`)."""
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
            if cells is not None:
                best.cells.update(cells.tolist())
            return best
        w = best.weight + score
        best.position = tuple((np.asarray(best.position) * best.weight
                               + np.asarray(position) * score) / w)
        best.weight, best.score = w, max(best.score, score)
        best.observations += 1
        if cells is not None:
            best.cells.update(cells.tolist())
        return best

    def add_room(self, label: str, score: float, xy: npt.NDArray[np.floating]) -> int:
        """Vote for a room at the cells under map-frame points ``xy`` (N, 2); cells touched.

        Each cell keeps, per room label, the sum and count of the scores of the detections
        that covered it (once per call however many points land in it). Its label is the
        room with the largest sum; its confidence the winner's mean score times the winner's
        share of the sum over all labels. A room seen through a doorway from its neighbour is
        outvoted once the robot looks at it from inside.
        """
        if label not in self.room_labels:
            if len(self.room_labels) >= 255:
                raise ValueError("more than 255 room labels")
            self.room_labels.append(label)
            self._evidence.append(np.zeros(self.cells, np.float32))
            self._counts.append(np.zeros(self.cells, np.uint16))
        rid = self.room_labels.index(label)
        geometry = GridGeometry(self.origin, self.resolution_m, self.cells)
        i, j = geometry.cells(xy[:, 0], xy[:, 1])
        cols = self.cells[1]
        ok = geometry.contains(i, j)
        flat = _unique_cells(i[ok] * cols + j[ok])
        if not flat.size:
            return 0
        i, j = flat // cols, flat % cols
        self._evidence[rid][i, j] += score
        counts = self._counts[rid]
        counts[i, j] = np.minimum(counts[i, j].astype(np.int64) + 1, 65535)
        ev = np.stack([e[i, j] for e in self._evidence])  # (labels, cells)
        win = np.argmax(ev, axis=0)
        cols_ = np.arange(flat.size)
        best = ev[win, cols_]
        n = np.stack([c[i, j] for c in self._counts])[win, cols_].astype(np.float32)
        self.room_ids[i, j] = (win + 1).astype(np.uint8)
        self.room_confidence[i, j] = (best / np.maximum(n, 1)) * best / np.maximum(
            ev.sum(axis=0), 1e-9)
        return int(flat.size)

    def add_room_box(self, label: str, score: float, depth_m: npt.NDArray[np.floating],
                     box: tuple[float, float, float, float], k: CameraIntrinsics,
                     map_T_camera: npt.NDArray[np.float64], max_depth_m: float) -> int:
        """Project every valid pixel of a room box ``(cx, cy, size_x, size_y)`` (px)."""
        cx, cy, sx, sy = box
        h, w = depth_m.shape
        u0, u1 = max(int(cx - sx / 2), 0), min(math.ceil(cx + sx / 2), w)
        v0, v1 = max(int(cy - sy / 2), 0), min(math.ceil(cy + sy / 2), h)
        if u0 >= u1 or v0 >= v1:
            return 0
        pts = back_project(depth_m, k, map_T_camera, max_depth_m, window=(u0, u1, v0, v1))
        return self.add_room(label, score, pts[:, :2])


FRONT_PERCENTILE = 25.0  # of an object box's depths above the floor: the object's front


def object_cells(depth_m: npt.NDArray[np.floating], box: tuple[float, float, float, float],
                 z_centre: float, k: CameraIntrinsics, map_T_camera: npt.NDArray[np.float64],
                 geometry: GridGeometry, max_depth_m: float, floor_band_m: float,
                 stride: int = 2) -> npt.NDArray[np.int64]:
    """The extent of one object detection: the flat cell indices (sorted, unique) under the
    pixels of ``box`` (``cx, cy, size_x, size_y``, px) whose point is above ``floor_band_m``
    and whose depth lies between two cells in front of the box's front (the
    :data:`FRONT_PERCENTILE` of those pixels' depths) and the object's own depth behind it,
    every ``stride``-th pixel.

    The object's depth is taken as half its width (the box's width at ``z_centre``, the box
    centre's depth, metres), at least two cells: what lies farther behind (the wall, the sofa
    a cushion sits on) is another surface. On ``esc bench mapping``'s sweeps of houses 300-302
    (2026-12-22) this front rule left an instance's cells a median 0.021 m beyond the nearest
    true object of its category (95th percentile per instance; p90 0.693 m, the wide objects
    against a wall), against 0.048 m (p90 1.216 m) measured from the box centre's depth.
    """
    if geometry.shape is None:
        raise ValueError("object_cells needs the grid's shape")
    cx, cy, sx, sy = box
    h, w = depth_m.shape
    u0, u1 = max(int(cx - sx / 2), 0), min(math.ceil(cx + sx / 2), w)
    v0, v1 = max(int(cy - sy / 2), 0), min(math.ceil(cy + sy / 2), h)
    if u0 >= u1 or v0 >= v1 or not math.isfinite(z_centre):
        return np.zeros(0, np.int64)
    band = max(0.5 * sx * z_centre / k.fx, 2.0 * geometry.resolution_m)
    vv, uu = np.mgrid[v0:v1:stride, u0:u1:stride]
    z = depth_m[vv, uu].astype(np.float64)
    with np.errstate(invalid="ignore"):
        ok = np.isfinite(z) & (z > 0) & (z < max_depth_m - 1e-3)
    if not ok.any():
        return np.zeros(0, np.int64)
    z, uu, vv = z[ok], uu[ok], vv[ok]
    p = np.stack([(uu - k.cx) * z / k.fx, (vv - k.cy) * z / k.fy, z, np.ones_like(z)])
    q = map_T_camera @ p
    above = q[2] >= floor_band_m
    if not above.any():
        return np.zeros(0, np.int64)
    front = float(np.percentile(z[above], FRONT_PERCENTILE))
    cell = geometry.resolution_m
    keep = above & (z >= front - 2.0 * cell) & (z <= front + band)
    i, j = geometry.cells(q[0][keep], q[1][keep])
    inside = geometry.contains(i, j)
    return _unique_cells(i[inside] * geometry.shape[1] + j[inside])


def _unique_cells(flat: npt.NDArray[np.integer]) -> npt.NDArray[np.int64]:
    """``np.unique(flat)`` of non-negative cell indices, by marking a window of the index
    range instead of sorting (the same sorted values; many times faster for a frame's
    points)."""
    if flat.size == 0:
        return np.zeros(0, np.int64)
    lo, hi = int(flat.min()), int(flat.max())
    mark = np.zeros(hi - lo + 1, bool)
    mark[flat - lo] = True
    return np.flatnonzero(mark).astype(np.int64) + lo


def fuse_detections(semantic: SemanticMap, detections: Sequence[Detection], rooms: bool,
                    depth_m: npt.NDArray[np.floating], k: CameraIntrinsics,
                    map_T_camera: npt.NDArray[np.float64], max_depth_m: float) -> int:
    """Put one frame's object (or room) detections into ``semantic``; return how many went in.

    Object boxes whose centre has no depth within range are skipped (the long-range rule).
    """
    used = 0
    for d in detections:
        if not all(math.isfinite(v) for v in (*d.box, d.score)):
            continue
        if rooms:
            used += semantic.add_room_box(d.label, d.score, depth_m, d.box, k, map_T_camera,
                                          max_depth_m) > 0
            continue
        z = box_center_depth(depth_m, *d.box, max_depth_m)
        if math.isfinite(z):
            cells = object_cells(depth_m, d.box, z, k, map_T_camera, semantic.geometry,
                                 max_depth_m, semantic.floor_band_m)
            semantic.add_object(d.label, d.score, pixel_to_map(d.box[0], d.box[1], z, k,
                                                               map_T_camera), cells)
            used += 1
    return used


def fuse_frame(semantic: SemanticMap, objects: Sequence[Detection], rooms: Sequence[Detection],
               depth_m: npt.NDArray[np.floating], k: CameraIntrinsics,
               map_T_camera: npt.NDArray[np.float64], max_depth_m: float) -> None:
    """Fuse one frame's object and room detections (perception's order) with the depth frame
    and the camera pose in ``map`` (``map_T_camera``, from TF or
    :func:`esc.mapping.mapper.camera_pose`) of the same stamp. mapping_node and the in-process
    evaluator both call this, so they cannot drift apart."""
    fuse_detections(semantic, objects, False, depth_m, k, map_T_camera, max_depth_m)
    fuse_detections(semantic, rooms, True, depth_m, k, map_T_camera, max_depth_m)
