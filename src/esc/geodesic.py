"""Geodesic distances on a grid with the fast marching method (scikit-fmm).

FMM (Sethian 1996) solves the eikonal equation on the grid; unlike 8-connected Dijkstra, whose
paths off the grid axes are up to 8% too long, its error shrinks with the cell size. Used for
the benchmark's true distances (:mod:`esc.sim.navgrid`) and the mapper's frontier distances.
"""

from __future__ import annotations

import cv2
import numpy as np
import numpy.typing as npt
import skfmm


def geodesic_distance(navigable: npt.NDArray[np.bool_], sources: npt.NDArray[np.bool_],
                      resolution_m: float) -> npt.NDArray[np.float64]:
    """Distance (m) from every navigable cell to the nearest source cell.

    :param navigable: cells a path may cross.
    :param sources: cells to measure to (only navigable ones count).
    :return: 0 on sources; ``inf`` off the navigable cells and where no source is reachable
        (8-connected components). Cells FMM's 4-connected front cannot reach, such as a
        region joined to the rest only at a corner, are ``inf`` too.
    """
    if navigable.shape != sources.shape:
        raise ValueError(f"shapes differ: {navigable.shape} vs {sources.shape}")
    src = sources & navigable
    out = np.full(navigable.shape, np.inf)
    if not src.any():
        return out
    n, lab = cv2.connectedComponents(navigable.astype(np.uint8), connectivity=8)
    keep = np.zeros(n, bool)
    keep[lab[src]] = True  # the components holding a source (0, the background, never does)
    keep[0] = False
    reach = keep[lab]
    # FMM's stencil is 4-connected: the front starts only where a source has a reachable
    # 4-neighbour. Without one (nothing but sources, or a region touching them only at a
    # corner, as in val episode 111-5) skfmm finds no zero contour and raises.
    cross = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))
    front = cv2.dilate(src.astype(np.uint8), cross).astype(bool) & reach & ~src
    if not front.any():
        out[src] = 0.0
        return out
    # March only over the bounding box of the reachable cells (one cell of margin): the
    # same cells, fewer to set up and read back.
    rows = np.flatnonzero(reach.any(axis=1))
    cols = np.flatnonzero(reach.any(axis=0))
    i0, i1 = max(int(rows[0]) - 1, 0), int(rows[-1]) + 2
    j0, j1 = max(int(cols[0]) - 1, 0), int(cols[-1]) + 2
    r, s = reach[i0:i1, j0:j1], src[i0:i1, j0:j1]
    phi = np.where(s, -1.0, 1.0)
    d = skfmm.distance(np.ma.MaskedArray(phi, ~r), dx=resolution_m)
    dist = np.ma.filled(d, np.inf).astype(np.float64)
    # skfmm measures to the zero level set, half a cell outside the sources.
    dist = np.where(s, 0.0, np.maximum(dist, 0.0))
    window = out[i0:i1, j0:j1]
    window[r] = dist[r]
    return out


def geodesic_distance_reference(navigable: npt.NDArray[np.bool_], sources: npt.NDArray[np.bool_],
                      resolution_m: float) -> npt.NDArray[np.float64]:
    """:func:`geodesic_distance` as first written (the whole grid): the reference of
    ``esc bench decision`` and of the tests."""
    if navigable.shape != sources.shape:
        raise ValueError(f"shapes differ: {navigable.shape} vs {sources.shape}")
    src = sources & navigable
    out = np.full(navigable.shape, np.inf)
    if not src.any():
        return out
    _, lab = cv2.connectedComponents(navigable.astype(np.uint8), connectivity=8)
    reach = np.isin(lab, np.unique(lab[src])) & navigable
    # FMM's stencil is 4-connected: the front starts only where a source has a reachable
    # 4-neighbour. Without one (nothing but sources, or a region touching them only at a
    # corner, as in val episode 111-5) skfmm finds no zero contour and raises.
    cross = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))
    front = cv2.dilate(src.astype(np.uint8), cross).astype(bool) & reach & ~src
    if not front.any():
        out[src] = 0.0
        return out
    phi = np.where(src, -1.0, 1.0)
    d = skfmm.distance(np.ma.MaskedArray(phi, ~reach), dx=resolution_m)
    dist = np.ma.filled(d, np.inf).astype(np.float64)
    # skfmm measures to the zero level set, half a cell outside the sources.
    dist = np.where(src, 0.0, np.maximum(dist, 0.0))
    out[reach] = dist[reach]
    return out



def inflate(occupied: npt.NDArray[np.bool_], radius_m: float,
            resolution_m: float) -> npt.NDArray[np.bool_]:
    """Cells within ``radius_m`` of an occupied cell (a disk dilation)."""
    k = int(np.ceil(radius_m / resolution_m))
    if k <= 0:
        return occupied.copy()
    disk = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * k + 1, 2 * k + 1))
    return cv2.dilate(occupied.astype(np.uint8), disk).astype(bool)
