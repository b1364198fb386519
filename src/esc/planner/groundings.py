"""Ground the PSL atoms from the maps, the frontiers and the prior tables (paper section 3.3).

All positions in the ``map`` frame, metres.

- ``IsNearObj(F, O)``: the confidence of the most confident instance labelled O within
  ``d_o`` (1.6 m) of frontier F, else 0.
- ``IsNearRoom(F, R)``: the highest confidence of the map cells labelled R within ``d_r``
  (0.6 m) of F, else 0.
- ``ShortDist(F)``: ``d_min / d_F``, the shortest candidate path distance over F's: 1 for the
  nearest candidate, 0.5 for one twice as far, towards 0 for far ones (a normalised inverse
  path distance; scale-free, so the same rule weight means the same in a small flat and a big
  house).
- ``IsCooccur``: the prior tables' scores, by label.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from esc.gridcells import GridGeometry
from esc.planner.psl import Groundings


@dataclass(frozen=True)
class SemanticObject:
    """One instance of the semantic map.

    :param x: centre, map frame, metres (``y`` likewise).
    :param id: the semantic map's instance id (0: not given).
    :param cells: its extent, flat indices ``i * cols + j`` into the navigation grid the
        planner gets with it (empty: not given).
    """

    label: str
    score: float
    x: float
    y: float
    id: int = 0
    cells: tuple[int, ...] = ()


@dataclass(frozen=True)
class RoomLayer:
    """Room labels on the navigation grid: ``ids`` 0 = none, k = ``labels[k - 1]``;
    ``confidence`` in [0, 1]; ``origin`` the map-frame corner of cell (0, 0)."""

    ids: npt.NDArray[np.uint8]
    confidence: npt.NDArray[np.float32]
    labels: tuple[str, ...]
    resolution_m: float
    origin: tuple[float, float]


def short_dist(path_distances_m: Sequence[float]) -> npt.NDArray[np.float64]:
    """``d_min / d`` for finite positive distances (a distance of 0 counts as one cell).

    >>> short_dist([2.0, 4.0, 8.0]).tolist()
    [1.0, 0.5, 0.25]
    """
    d = np.maximum(np.asarray(path_distances_m, np.float64), 0.05)
    if d.size == 0:
        return d
    return float(d.min()) / d


def near_objects(frontiers_xy: npt.NDArray[np.float64], objects: Sequence[SemanticObject],
                 labels: Sequence[str], d_o: float) -> npt.NDArray[np.float64]:
    """(F, O) ``IsNearObj``."""
    out = np.zeros((len(frontiers_xy), len(labels)))
    index = {lab: k for k, lab in enumerate(labels)}
    for ob in objects:
        k = index.get(ob.label)
        if k is None:
            continue
        d = np.hypot(frontiers_xy[:, 0] - ob.x, frontiers_xy[:, 1] - ob.y)
        out[:, k] = np.maximum(out[:, k], np.where(d <= d_o, ob.score, 0.0))
    return out


def near_rooms(frontiers_xy: npt.NDArray[np.float64], rooms: RoomLayer | None,
               labels: Sequence[str], d_r: float) -> npt.NDArray[np.float64]:
    """(F, R) ``IsNearRoom``: max confidence of each room's cells within ``d_r``."""
    out = np.zeros((len(frontiers_xy), len(labels)))
    if rooms is None or not rooms.labels or len(frontiers_xy) == 0:
        return out
    col = {lab: labels.index(lab) for lab in rooms.labels if lab in labels}
    if not col:
        return out
    res, (ox, oy) = rooms.resolution_m, rooms.origin
    r = max(math.ceil(d_r / res), 0)
    di, dj = np.mgrid[-r:r + 1, -r:r + 1]
    disk = (di * res) ** 2 + (dj * res) ** 2 <= d_r ** 2 + 1e-9
    di, dj = di[disk], dj[disk]
    rows, cols = rooms.ids.shape
    # Every frontier's disk at once: (F, D) cells; off-grid cells read as "no room".
    xy = np.asarray(frontiers_xy, np.float64).reshape(-1, 2)
    geometry = GridGeometry((ox, oy), res, (rows, cols))
    ci, cj = geometry.cells(xy[:, 0], xy[:, 1])
    i, j = ci[:, None] + di[None, :], cj[:, None] + dj[None, :]
    ok = geometry.contains(i, j)
    ic, jc = np.where(ok, i, 0), np.where(ok, j, 0)
    ids = np.where(ok, rooms.ids[ic, jc], 0).astype(np.int64)
    conf = np.where(ok, rooms.confidence[ic, jc], 0.0).astype(np.float64)
    for k, lab in enumerate(rooms.labels, start=1):
        c = col.get(lab)
        if c is None:
            continue
        sel = ids == k
        hit = sel.any(axis=1)
        if hit.any():
            best = np.where(sel, conf, -np.inf).max(axis=1)
            out[:, c] = np.where(hit, np.maximum(out[:, c], best), out[:, c])
    return out


def near_rooms_reference(frontiers_xy: npt.NDArray[np.float64], rooms: RoomLayer | None,
               labels: Sequence[str], d_r: float) -> npt.NDArray[np.float64]:
    """:func:`near_rooms` as first written, one frontier at a time: the reference of
    ``esc bench decision`` and of the tests."""
    out = np.zeros((len(frontiers_xy), len(labels)))
    if rooms is None or not rooms.labels:
        return out
    col = {lab: labels.index(lab) for lab in rooms.labels if lab in labels}
    if not col:
        return out
    res, (ox, oy) = rooms.resolution_m, rooms.origin
    r = max(math.ceil(d_r / res), 0)
    di, dj = np.mgrid[-r:r + 1, -r:r + 1]
    disk = (di * res) ** 2 + (dj * res) ** 2 <= d_r ** 2 + 1e-9
    di, dj = di[disk], dj[disk]
    rows, cols = rooms.ids.shape
    geometry = GridGeometry((ox, oy), res, (rows, cols))
    for f, (x, y) in enumerate(frontiers_xy):
        ci, cj = geometry.cell(float(x), float(y))
        i, j = ci + di, cj + dj
        ok = geometry.contains(i, j)
        ids = rooms.ids[i[ok], j[ok]].astype(np.int64)
        conf = rooms.confidence[i[ok], j[ok]].astype(np.float64)
        for k, lab in enumerate(rooms.labels, start=1):
            c = col.get(lab)
            if c is None:
                continue
            sel = ids == k
            if sel.any():
                out[f, c] = max(out[f, c], float(conf[sel].max()))
    return out



def ground(frontiers_xy: npt.NDArray[np.float64], path_distances_m: Sequence[float],
           objects: Sequence[SemanticObject], rooms: RoomLayer | None,
           object_prior: Mapping[str, float], room_prior: Mapping[str, float],
           d_o: float = 1.6, d_r: float = 0.6) -> tuple[Groundings, list[str], list[str]]:
    """The groundings of every rule for the candidate frontiers; also the object and room
    labels in the order of the columns."""
    obj_labels = sorted(object_prior)
    room_labels = sorted(room_prior)
    xy = np.asarray(frontiers_xy, np.float64).reshape(-1, 2)
    g = Groundings(
        cooccur_obj=np.array([object_prior[o] for o in obj_labels], np.float64),
        cooccur_room=np.array([room_prior[r] for r in room_labels], np.float64),
        near_obj=near_objects(xy, objects, obj_labels, d_o),
        near_room=near_rooms(xy, rooms, room_labels, d_r),
        short_dist=short_dist(path_distances_m))
    return g, obj_labels, room_labels
