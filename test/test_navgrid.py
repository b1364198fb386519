"""Geodesic distances: straight lines in open space, a hand-computed detour, view points."""

from __future__ import annotations

import math

import numpy as np
import pytest

from esc.sim.house import House, ObjectInstance, Part, Room, build_walls
from esc.sim.metrics import GoalField
from esc.sim.navgrid import NavGrid


def _grid(navigable: np.ndarray, res: float = 0.05) -> NavGrid:
    shape = navigable.shape
    return NavGrid(res, (0.0, 0.0), navigable.copy(), ~navigable, navigable,
                   np.where(navigable, 0, -1).astype(np.int32), 0.0,
                   {"all": (slice(0, shape[0]), slice(0, shape[1]))})


def test_open_room_geodesic_is_euclidean() -> None:
    g = _grid(np.ones((120, 120), bool))  # 6 m x 6 m, nothing in it
    src = np.zeros_like(g.navigable)
    i, j = g.to_cell(3.0, 3.0)
    src[i, j] = True
    d = g.geodesic(src)
    sx, sy = g.to_world(i, j)
    for x, y in ((5.5, 3.0), (0.5, 0.5), (4.7, 1.1), (3.0, 5.9)):
        ci, cj = g.to_cell(x, y)
        cx, cy = g.to_world(ci, cj)
        euclid = math.hypot(cx - sx, cy - sy)
        assert d[ci, cj] == pytest.approx(euclid, rel=0.02, abs=0.05), (x, y)


def test_corridor_detour_is_hand_computed() -> None:
    # 5 m x 5 m; a wall at x in [2.45, 2.55] from y = 0 up to y = 4: go round its top end.
    nav = np.ones((100, 100), bool)
    nav[0:80, 49:51] = False
    g = _grid(nav)
    src = np.zeros_like(nav)
    si, sj = g.to_cell(1.0, 1.0)
    src[si, sj] = True
    d = g.geodesic(src)
    ti, tj = g.to_cell(4.0, 1.0)
    (sx, sy), (tx, ty) = g.to_world(si, sj), g.to_world(ti, tj)
    corner = (2.45, 4.0)  # the path bends round the wall's end
    corner2 = (2.55, 4.0)
    expected = math.dist((sx, sy), corner) + 0.1 + math.dist(corner2, (tx, ty))
    assert d[ti, tj] == pytest.approx(expected, rel=0.03)
    assert d[ti, tj] > math.dist((sx, sy), (tx, ty)) + 2.0


def test_unreachable_is_inf() -> None:
    nav = np.ones((40, 40), bool)
    nav[:, 20] = False  # a full wall
    g = _grid(nav)
    src = np.zeros_like(nav)
    src[5, 5] = True
    d = g.geodesic(src)
    assert math.isinf(d[5, 30]) and d[5, 5] == 0.0
    assert math.isinf(g.geodesic(np.zeros_like(nav))[5, 5])


def test_region_touching_the_source_only_at_a_corner_is_unreachable() -> None:
    # Found in val episode 111-5 (gow): a source cell whose only navigable neighbour is
    # diagonal made skfmm raise "no zero contour": FMM's front only crosses 4-neighbours.
    from esc.geodesic import geodesic_distance
    nav = np.array([[1, 0, 0, 0],
                    [0, 1, 1, 0],
                    [0, 1, 1, 0]], bool)
    src = np.zeros_like(nav)
    src[0, 0] = True
    d = geodesic_distance(nav, src, 1.0)
    assert d[0, 0] == 0.0
    assert np.isinf(d[1:, :]).all()
    # The same corner next to a reachable neighbour: the corner region stays inf, the rest
    # is measured.
    nav = np.array([[1, 1, 0, 0],
                    [0, 0, 1, 1]], bool)
    d = geodesic_distance(nav, src[:2], 1.0)
    assert d[0, 1] == pytest.approx(0.5)  # half a cell: skfmm measures to the zero contour
    assert np.isinf(d[1, :]).all()


def one_room_house(objects: list[ObjectInstance] | None = None) -> House:
    room = Room("living_room_1", "living room", (0.0, 0.0, 6.0, 4.0), (0.5, 0.4, 0.3),
                (0.9, 0.9, 0.9))
    return House(0, [room], [], build_walls([room], []), objects or [], (6.0, 4.0))


def toilet(x: float, y: float) -> ObjectInstance:
    return ObjectInstance(1, "toilet", "living_room_1",
                          (Part((x, y, 0.4), (0.2, 0.35, 0.4), (1, 1, 1)),))


def test_view_points_surround_the_object_and_respect_walls() -> None:
    house = one_room_house([toilet(3.0, 2.0)])
    nav = NavGrid.from_house(house)
    vp = nav.view_points(house.objects[0])
    ii, jj = np.nonzero(vp)
    xs, ys = nav.to_world(ii, jj)
    # within 1.0 m of the footprint [2.8, 3.2] x [1.65, 2.35]
    dx = np.maximum(np.maximum(2.8 - xs, xs - 3.2), 0)
    dy = np.maximum(np.maximum(1.65 - ys, ys - 2.35), 0)
    assert (np.hypot(dx, dy) <= 1.0 + 1e-9).all()
    assert vp.sum() > 100
    assert nav.navigable[vp].all()
    field = GoalField(house, nav, "toilet")
    # 0.95 m from the footprint: on a view point (up to half a cell diagonal away)
    assert field.at(3.0, 0.7) == pytest.approx(0.0, abs=0.036)
    assert field.at(3.0, 0.45) == pytest.approx(0.2, abs=0.06)  # 1.2 m: 0.2 m to go
    assert field.at(0.5, 2.0) == pytest.approx(2.3 - 1.0, abs=0.1)
    with pytest.raises(ValueError, match="not in house"):
        GoalField(house, nav, "bathtub")
