"""The driving field's helpers: its window of the grid, its value under the robot, and the
waypoint it points to (:meth:`esc.planner.policy.Agent._drive`).

Frames: ``map``, metres; cells ``(i, j)`` of the navigation grid; a field is given over a
window whose corner is grid cell ``window = (i0, j0)``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from esc.gridcells import GridGeometry
from esc.mapping.grid import UNKNOWN

WINDOW_PAD_M = 2.0  # the window reaches this far beyond the robot, the target and the map


def field_window(grid: npt.NDArray[np.int8], cells: Sequence[tuple[int, int]],
                 resolution_m: float) -> tuple[int, int, int, int]:
    """``(i0, j0, i1, j1)``: the window of the grid round ``cells`` (the robot's, the
    target's) and the known cells, padded by :data:`WINDOW_PAD_M` (cropping keeps fast
    marching cheap)."""
    rows, cols = grid.shape
    known = grid != UNKNOWN
    known_rows = np.flatnonzero(known.any(axis=1))
    pts = list(cells)
    if known_rows.size:
        known_cols = np.flatnonzero(known.any(axis=0))
        pts += [(int(known_rows[0]), int(known_cols[0])),
                (int(known_rows[-1]), int(known_cols[-1]))]
    lo, hi = np.min(pts, axis=0), np.max(pts, axis=0)
    pad = int(WINDOW_PAD_M / resolution_m)
    i0, j0 = max(int(lo[0]) - pad, 0), max(int(lo[1]) - pad, 0)
    i1, j1 = min(int(hi[0]) + pad + 1, rows), min(int(hi[1]) + pad + 1, cols)
    return i0, j0, i1, j1


def value_at(field_: npt.NDArray[np.float64], window: tuple[int, int], geometry: GridGeometry,
             xy: tuple[float, float], radius_m: float = 0.15) -> float:
    """The field's least finite value within ``radius_m`` of ``xy`` (the robot may stand in
    the inflation band, where the field is infinite); inf when there is none."""
    i, j = geometry.cell(xy[0], xy[1])
    i, j = i - window[0], j - window[1]
    r = math.ceil(radius_m / geometry.resolution_m)
    patch = field_[max(i - r, 0):i + r + 1, max(j - r, 0):j + r + 1]
    finite = patch[np.isfinite(patch)]
    return float(finite.min()) if finite.size else math.inf


def waypoint(field_: npt.NDArray[np.float64], window: tuple[int, int], geometry: GridGeometry,
             pose: tuple[float, float, float], lookahead_m: float
             ) -> tuple[float, float] | None:
    """The centre of the lowest-distance cell within ``lookahead_m`` of the robot (None when
    the field is infinite there)."""
    res = geometry.resolution_m
    i, j = geometry.cell(pose[0], pose[1])
    i, j = i - window[0], j - window[1]
    r = math.ceil(lookahead_m / res)
    i0, j0 = max(i - r, 0), max(j - r, 0)
    patch = field_[i0:i + r + 1, j0:j + r + 1]
    if not np.isfinite(patch).any():
        return None
    pi, pj = np.mgrid[i0:i0 + patch.shape[0], j0:j0 + patch.shape[1]]
    inside = np.hypot(pi - i, pj - j) * res <= lookahead_m
    vals = np.where(inside & np.isfinite(patch), patch, np.inf)
    k = np.unravel_index(int(np.argmin(vals)), vals.shape)
    if not np.isfinite(vals[k]):
        return None
    ci, cj = int(pi[k]) + window[0], int(pj[k]) + window[1]
    return geometry.centre(ci, cj)
