"""Frontiers: known free cells next to unknown ones, clustered, with their path distance.

A frontier cell is free (0) and has an unknown (-1) 4-neighbour. Frontier cells are grouped
into 8-connected clusters; clusters smaller than ``min_size_cells`` are dropped (noise at the
edge of the depth range). Each cluster's position is its cell nearest the cluster mean (so it
lies on the frontier even when the cluster is curved). Path distances are geodesic from the
robot over free cells at least the robot radius away from occupied ones, by fast marching
(:mod:`esc.geodesic`); unreachable clusters get ``inf``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
import numpy.typing as npt

from esc.geodesic import geodesic_distance, inflate
from esc.mapping.grid import FREE, OCCUPIED, UNKNOWN


@dataclass(frozen=True)
class Frontier:
    """One frontier cluster.

    :param id: index in this extraction (ids are not stable across map updates).
    :param position: map-frame ``(x, y)`` of its representative cell centre, metres.
    :param size_cells: number of frontier cells.
    :param path_distance_m: geodesic distance from the robot, metres (``inf`` if unreachable).
    """

    id: int
    position: tuple[float, float]
    size_cells: int
    path_distance_m: float
    cell: tuple[int, int]


def frontier_mask(grid: npt.NDArray[np.int8]) -> npt.NDArray[np.bool_]:
    """Free cells with at least one unknown 4-neighbour.

    >>> g = np.array([[0, 0, -1], [0, 100, -1], [0, 0, 0]], np.int8)
    >>> frontier_mask(g).astype(int)
    array([[0, 1, 0],
           [0, 0, 0],
           [0, 0, 1]])
    """
    unknown = grid == UNKNOWN
    near = np.zeros_like(unknown)
    near[1:, :] |= unknown[:-1, :]
    near[:-1, :] |= unknown[1:, :]
    near[:, 1:] |= unknown[:, :-1]
    near[:, :-1] |= unknown[:, 1:]
    out: npt.NDArray[np.bool_] = (grid == FREE) & near
    return out


def extract_frontiers(grid: npt.NDArray[np.int8], resolution_m: float,
                      origin: tuple[float, float], robot_xy: tuple[float, float],
                      robot_radius_m: float, min_size_cells: int = 5) -> list[Frontier]:
    """Frontier clusters of ``grid`` with their path distances from ``robot_xy``.

    :param grid: occupancy grid (0 free, 100 occupied, -1 unknown), rows along y.
    :param origin: map-frame corner of cell (0, 0), metres.
    """
    mask = frontier_mask(grid)
    n, lab, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=8)
    navigable = (grid == FREE) & ~inflate(grid == OCCUPIED, robot_radius_m, resolution_m)
    dist = _distance_from(navigable, robot_xy, resolution_m, origin)
    out: list[Frontier] = []
    for k in range(1, n):
        size = int(stats[k, cv2.CC_STAT_AREA])
        if size < min_size_cells:
            continue
        ii, jj = np.nonzero(lab == k)
        c = int(np.argmin((ii - ii.mean()) ** 2 + (jj - jj.mean()) ** 2))
        i, j = int(ii[c]), int(jj[c])
        d = float(dist[i, j])
        if not math.isfinite(d):  # inside the inflation band: reach it via its cluster
            d = float(np.min(dist[ii, jj]))
        if not math.isfinite(d):
            d = _near_distance(dist, i, j, robot_radius_m, resolution_m)
        x = origin[0] + (j + 0.5) * resolution_m
        y = origin[1] + (i + 0.5) * resolution_m
        out.append(Frontier(len(out), (x, y), size, d, (i, j)))
    return out


def _distance_from(navigable: npt.NDArray[np.bool_], xy: tuple[float, float],
                   resolution_m: float, origin: tuple[float, float]) -> npt.NDArray[np.float64]:
    i = math.floor((xy[1] - origin[1]) / resolution_m)
    j = math.floor((xy[0] - origin[0]) / resolution_m)
    rows, cols = navigable.shape
    src = np.zeros_like(navigable)
    # The robot may stand in the inflation band (its radius vs the grid): start from the
    # nearest navigable cell within 0.3 m and add the step to it.
    r = math.ceil(0.3 / resolution_m)
    i0, i1, j0, j1 = max(i - r, 0), min(i + r + 1, rows), max(j - r, 0), min(j + r + 1, cols)
    if i0 >= i1 or j0 >= j1:
        return np.full(navigable.shape, np.inf)
    pi, pj = np.nonzero(navigable[i0:i1, j0:j1])
    if pi.size == 0:
        return np.full(navigable.shape, np.inf)
    cx = origin[0] + (pj + j0 + 0.5) * resolution_m
    cy = origin[1] + (pi + i0 + 0.5) * resolution_m
    k = int(np.argmin(np.hypot(cx - xy[0], cy - xy[1])))
    src[pi[k] + i0, pj[k] + j0] = True
    offset = float(np.hypot(cx[k] - xy[0], cy[k] - xy[1]))
    return geodesic_distance(navigable, src, resolution_m) + offset


def _near_distance(dist: npt.NDArray[np.float64], i: int, j: int, radius_m: float,
                   resolution_m: float) -> float:
    r = math.ceil((radius_m + resolution_m) / resolution_m)
    patch = dist[max(i - r, 0):i + r + 1, max(j - r, 0):j + r + 1]
    finite = patch[np.isfinite(patch)]
    return float(finite.min() + radius_m) if finite.size else math.inf
