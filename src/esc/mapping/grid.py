"""The 2D navigation map built from back-projected depth (paper section 3.1).

Cells (row ``i`` along y, column ``j`` along x; cell (0, 0)'s corner at ``origin``, metres)
accumulate two counts: points near the floor (``z < floor_band_m``), which make a cell free,
and points in the robot's height band (``floor_band_m <= z <= robot_top_m``), which make it
occupied. Occupied wins over free; a cell with neither is unknown. Points above the robot are
ignored (it drives under them). Output follows nav_msgs/OccupancyGrid: 0 free, 100 occupied,
-1 unknown.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from esc.gridcells import GridGeometry

FREE, OCCUPIED, UNKNOWN = 0, 100, -1


@dataclass
class NavigationMap:
    """Accumulated free/occupied evidence on a fixed grid.

    :param cells: (rows, cols) of the grid.
    :param resolution_m: cell side, metres.
    :param origin: map-frame ``(x, y)`` of the corner of cell (0, 0), metres.
    :param floor_band_m: points below this height count as floor.
    :param robot_top_m: points between ``floor_band_m`` and this height are obstacles.
    :param min_obstacle_hits: obstacle points a cell needs to be occupied (rejects specks).

    ``sight_hits`` counts, per cell, the points seen higher than the camera (and below
    ``MappingConfig.sight_top_m``): structure that hides from the camera what lies behind it,
    as a wall or a wardrobe does and a sofa or a table does not. :meth:`sight_blocked` is the
    layer a line of sight over the map may not cross (the planner's view points).
    """

    cells: tuple[int, int]
    resolution_m: float
    origin: tuple[float, float]
    floor_band_m: float = 0.1
    robot_top_m: float = 1.05
    min_obstacle_hits: int = 2
    floor_hits: npt.NDArray[np.int32] = field(init=False)
    obstacle_hits: npt.NDArray[np.int32] = field(init=False)
    sight_hits: npt.NDArray[np.int32] = field(init=False)

    def __post_init__(self) -> None:
        if self.resolution_m <= 0:
            raise ValueError(f"resolution must be > 0, got {self.resolution_m}")
        self.floor_hits = np.zeros(self.cells, np.int32)
        self.obstacle_hits = np.zeros(self.cells, np.int32)
        self.sight_hits = np.zeros(self.cells, np.int32)

    @property
    def geometry(self) -> GridGeometry:
        """Where the grid lies (:mod:`esc.gridcells`)."""
        return GridGeometry(self.origin, self.resolution_m, self.cells)

    def to_cell(self, x: npt.ArrayLike, y: npt.ArrayLike) -> tuple[npt.NDArray[np.int64],
                                                                     npt.NDArray[np.int64]]:
        """Cell indices ``(i, j)`` of map-frame points (may lie outside the grid)."""
        return self.geometry.cells(x, y)

    def edge_margin_m(self, x: float, y: float) -> float:
        """Distance (m) from map-frame ``(x, y)`` to the nearest edge of the grid; negative
        outside it. Nothing beyond the edge is mapped, so no frontier can lead there."""
        rows, cols = self.cells
        x0, y0 = self.origin
        x1, y1 = x0 + cols * self.resolution_m, y0 + rows * self.resolution_m
        return float(min(x - x0, x1 - x, y - y0, y1 - y))

    def to_world(self, i: npt.ArrayLike, j: npt.ArrayLike) -> tuple[npt.NDArray[np.float64],
                                                                     npt.NDArray[np.float64]]:
        """Map-frame ``(x, y)`` of cell centres."""
        return self.geometry.centres(i, j)

    def integrate(self, points: npt.NDArray[np.floating]) -> int:
        """Add (N, 3) map-frame points; return how many fell on the grid."""
        if points.size == 0:
            return 0
        i, j = self.to_cell(points[:, 0], points[:, 1])
        z = points[:, 2]
        rows, cols = self.cells
        inside = (i >= 0) & (i < rows) & (j >= 0) & (j < cols) & np.isfinite(z)
        flat = i[inside] * cols + j[inside]
        zin = z[inside]
        floor = zin < self.floor_band_m
        obstacle = ~floor & (zin <= self.robot_top_m)
        for hits, sel in ((self.floor_hits, flat[floor]), (self.obstacle_hits, flat[obstacle])):
            if sel.size:  # count only over the span of cells the points touch
                lo, hi = int(sel.min()), int(sel.max()) + 1
                hits.reshape(-1)[lo:hi] += np.bincount(sel - lo, minlength=hi - lo).astype(
                    np.int32)
        return int(inside.sum())

    def integrate_xyz(self, x: npt.NDArray[np.float32], y: npt.NDArray[np.float32],
                      z: npt.NDArray[np.float32]) -> int:
        """:meth:`integrate` for coordinates given as three arrays (finite, map frame,
        metres): the same counts, in 32-bit index arithmetic. Every point of a cell adds to
        that cell's count in one ``bincount`` over the span of cells touched."""
        if x.size == 0:
            return 0
        rows, cols = self.cells
        inv = np.float32(1.0 / self.resolution_m)
        j = np.floor((x - np.float32(self.origin[0])) * inv).astype(np.int32)
        i = np.floor((y - np.float32(self.origin[1])) * inv).astype(np.int32)
        # Unsigned: a negative index wraps above the bound, one comparison per axis.
        inside = (i.view(np.uint32) < rows) & (j.view(np.uint32) < cols)
        flat = i * np.int32(cols) + j
        floor = z < np.float32(self.floor_band_m)
        obstacle = ~floor & (z <= np.float32(self.robot_top_m))
        for hits, sel in ((self.floor_hits, flat[inside & floor]),
                          (self.obstacle_hits, flat[inside & obstacle])):
            if sel.size:
                lo, hi = int(sel.min()), int(sel.max()) + 1
                hits.reshape(-1)[lo:hi] += np.bincount(sel - lo, minlength=hi - lo).astype(
                    np.int32)
        return int(np.count_nonzero(inside))

    def add_hits(self, floor_cells: npt.NDArray[np.int32],
                 obstacle_cells: npt.NDArray[np.int32],
                 sight_cells: npt.NDArray[np.int32] | None = None) -> None:
        """Count points by flat cell index (``i * cols + j``, on the grid): each cell's
        points are one addition, a ``bincount`` over the span of cells touched."""
        pairs = [(self.floor_hits, floor_cells), (self.obstacle_hits, obstacle_cells)]
        if sight_cells is not None:
            pairs.append((self.sight_hits, sight_cells))
        for hits, sel in pairs:
            if sel.size:
                lo, hi = int(sel.min()), int(sel.max()) + 1
                hits.reshape(-1)[lo:hi] += np.bincount(sel - lo, minlength=hi - lo).astype(
                    np.int32)

    def mark_free_disk(self, x: float, y: float, radius_m: float) -> None:
        """Count one floor hit in every cell within ``radius_m`` of ``(x, y)`` (the robot's
        own footprint: it stands there, so it is floor, though the camera cannot see it)."""
        lo_i, lo_j = self.to_cell(x - radius_m, y - radius_m)
        hi_i, hi_j = self.to_cell(x + radius_m, y + radius_m)
        rows, cols = self.cells
        i0, j0 = max(int(lo_i), 0), max(int(lo_j), 0)
        i1, j1 = min(int(hi_i), rows - 1), min(int(hi_j), cols - 1)
        if i0 > i1 or j0 > j1:
            return
        ii, jj = np.mgrid[i0:i1 + 1, j0:j1 + 1]
        cx, cy = self.to_world(ii, jj)
        inside = np.hypot(cx - x, cy - y) <= radius_m
        self.floor_hits[ii[inside], jj[inside]] += 1

    def grid(self) -> npt.NDArray[np.int8]:
        """The occupancy grid: 0 free, 100 occupied, -1 unknown."""
        out = np.full(self.cells, UNKNOWN, np.int8)
        out[self.floor_hits > 0] = FREE
        out[self.obstacle_hits >= self.min_obstacle_hits] = OCCUPIED
        return out

    def sight_blocked(self) -> npt.NDArray[np.bool_]:
        """Cells a line of sight over the map may not cross: as many sight points as an
        obstacle needs (``min_obstacle_hits``)."""
        return self.sight_hits >= self.min_obstacle_hits
