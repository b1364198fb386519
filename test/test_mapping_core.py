"""The mapper's core on small literal cases: projection, the free/occupied rule, frontiers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from esc.camera import CameraIntrinsics
from esc.mapping.frontiers import extract_frontiers, frontier_mask
from esc.mapping.grid import FREE, OCCUPIED, UNKNOWN, NavigationMap
from esc.mapping.projection import back_project, map_T_camera

K = CameraIntrinsics.from_hfov(64, 48, 79.0)


def test_centre_pixel_lands_straight_ahead() -> None:
    depth = np.full((48, 64), 2.0, np.float32)
    pts = back_project(depth, K, map_T_camera(1.0, 0.5, 0.0, 0.88), max_depth_m=5.0)
    assert pts.shape == (48 * 64, 3)
    # pixel (u, v) = (cx, cy) sits between four pixels; the four nearest lie 2 m ahead.
    near = pts[np.argsort(np.hypot(pts[:, 1] - 0.5, pts[:, 2] - 0.88))[:4]]
    assert np.allclose(near[:, 0], 3.0, atol=1e-5)
    # z-depth: every point of a fronto-parallel plane is 2 m ahead along x
    assert np.allclose(pts[:, 0], 3.0, atol=1e-5)


@pytest.mark.parametrize("yaw", [0.0, math.pi / 2, -2.5])
def test_yaw_rotates_the_points(yaw: float) -> None:
    depth = np.full((48, 64), np.inf, np.float32)
    depth[24, 32] = 1.5  # one pixel just right of / below the optical centre (cx = 31.5)
    pts = back_project(depth, K, map_T_camera(0.0, 0.0, yaw, 0.88), max_depth_m=5.0)
    assert pts.shape == (1, 3)
    forward = np.array([math.cos(yaw), math.sin(yaw)])
    right = np.array([math.sin(yaw), -math.cos(yaw)])
    xy = pts[0, :2]
    assert xy @ forward == pytest.approx(1.5, abs=1e-5)
    assert xy @ right == pytest.approx(0.5 * 1.5 / K.fx, abs=1e-5)
    assert pts[0, 2] == pytest.approx(0.88 - 0.5 * 1.5 / K.fy, abs=1e-5)


def test_invalid_depth_is_skipped() -> None:
    depth = np.array([[np.nan, np.inf, -1.0, 0.0], [5.0, 4.99, 1.0, 2.0]], np.float32)
    k = CameraIntrinsics(4, 2, 2.0, 2.0, 1.5, 0.5)
    pts = back_project(depth, k, map_T_camera(0, 0, 0, 0.88), max_depth_m=5.0)
    assert sorted(pts[:, 0].tolist()) == pytest.approx([1.0, 2.0, 4.99])  # 5.0: out of range
    with pytest.raises(ValueError, match="camera_info says"):
        back_project(depth, K, np.eye(4), 5.0)


def _wall_scene() -> NavigationMap:
    """A 2 m x 2 m map, 10 cm cells; floor points in front, a wall at x = 1.5."""
    m = NavigationMap((20, 20), 0.1, (0.0, 0.0))
    floor = np.array([(x, y, 0.0) for x in np.arange(0.05, 1.45, 0.1)
                      for y in np.arange(0.55, 1.45, 0.1)])
    wall = np.array([(1.55, y, z) for y in np.arange(0.55, 1.45, 0.1)
                     for z in (0.3, 0.6, 0.9, 1.5)])
    m.integrate(np.vstack([floor, wall]))
    return m


def test_free_occupied_unknown_rule() -> None:
    g = _wall_scene().grid()
    assert g[10, 5] == FREE  # floor in front of the wall
    assert g[10, 15] == OCCUPIED  # wall cell: 3 hits in the robot's height band
    assert g[2, 2] == UNKNOWN  # never seen
    assert g[10, 16] == UNKNOWN  # behind the wall
    m = NavigationMap((20, 20), 0.1, (0.0, 0.0))
    m.integrate(np.array([[0.55, 0.55, 1.6], [0.55, 0.55, 1.9]]))  # above the robot: ignored
    m.integrate(np.array([[0.75, 0.55, 0.5]]))  # a single speck: not an obstacle yet
    assert m.grid()[5, 5] == UNKNOWN and m.grid()[5, 7] == UNKNOWN
    m.integrate(np.array([[0.75, 0.55, 0.0]]))
    assert m.grid()[5, 7] == FREE


def test_box_on_the_floor_blocks_only_its_cells() -> None:
    m = NavigationMap((10, 10), 0.1, (0.0, 0.0))
    floor = np.array([(x, y, 0.0) for x in np.arange(0.05, 1.0, 0.1)
                      for y in np.arange(0.05, 1.0, 0.1)])
    box = np.array([(x, y, 0.4) for x in (0.45, 0.55) for y in (0.45, 0.55)] * 3)
    m.integrate(np.vstack([floor, box]))
    g = m.grid()
    assert (g[4:6, 4:6] == OCCUPIED).all()
    assert (g == OCCUPIED).sum() == 4 and (g == FREE).sum() == 96


def test_frontier_cells_and_clusters() -> None:
    g = _wall_scene().grid()
    mask = frontier_mask(g)
    assert mask[5, 5] and mask[13, 5]  # free rows next to the unknown band above and below
    assert not mask[10, 5]  # interior free cell
    assert not mask[10, 15]  # occupied is never a frontier
    fronts = extract_frontiers(g, 0.1, (0.0, 0.0), robot_xy=(0.25, 1.0), robot_radius_m=0.0,
                               min_size_cells=3)
    # The seen floor's bottom row, top row and right column (the 10 cm gap before the wall is
    # unknown) form one 8-connected cluster: 14 + 14 + 7 cells.
    assert [f.size_cells for f in fronts] == [35]
    for f in fronts:
        assert 0 <= f.path_distance_m < 2.5
        assert g[f.cell] == FREE


def test_doorway_frontier_distance_goes_through_the_door() -> None:
    # 10 cm cells, 4 m x 2 m. A wall at x = 2.0 with a doorway at y in [0.8, 1.2]; the robot
    # has seen all of the left room and a strip beyond the door.
    g = np.full((20, 40), UNKNOWN, np.int8)
    g[:, :20] = FREE
    g[:, 20] = OCCUPIED
    g[8:12, 20] = FREE
    g[8:12, 21:25] = FREE
    fronts = extract_frontiers(g, 0.1, (0.0, 0.0), robot_xy=(0.55, 0.15), robot_radius_m=0.0,
                               min_size_cells=2)
    beyond = [f for f in fronts if f.position[0] > 2.0]
    assert len(beyond) == 1
    f = beyond[0]
    # straight to the doorway, then along the strip
    expected = math.dist((0.55, 0.15), (2.05, 0.85)) + math.dist((2.05, 0.85), f.position)
    assert f.path_distance_m == pytest.approx(expected, rel=0.1)
    # a robot 0.15 m wide still fits the 0.4 m doorway; a 0.25 m one does not
    wide = extract_frontiers(g, 0.1, (0.0, 0.0), (0.55, 0.15), robot_radius_m=0.25,
                             min_size_cells=2)
    assert all(math.isinf(w.path_distance_m) for w in wide if w.position[0] > 2.0)


def test_small_clusters_are_dropped() -> None:
    g = np.full((10, 10), UNKNOWN, np.int8)
    g[5, 5] = FREE  # a lone free cell next to unknown: one frontier cell
    assert extract_frontiers(g, 0.1, (0, 0), (0.55, 0.55), 0.0, min_size_cells=2) == []
    assert len(extract_frontiers(g, 0.1, (0, 0), (0.55, 0.55), 0.0, min_size_cells=1)) == 1


def test_free_rays_fill_the_blind_ring_up_to_the_wall() -> None:
    from esc.mapping.config import MappingConfig
    from esc.mapping.mapper import Mapper

    k = CameraIntrinsics.from_hfov(160, 120, 79.0)
    # A wall 2 m ahead filling the upper image; the floor in the lower rows ends at the wall.
    depth = np.full((120, 160), 2.0, np.float32)
    for v in range(120):
        if v > k.cy:
            depth[v, :] = min(2.0, 0.88 * k.fy / (v - k.cy))
    cfg = MappingConfig(size_m=6.0, origin_x_m=-3.0, origin_y_m=-3.0)
    with_rays = Mapper(cfg)
    with_rays.update(depth, k, (0.0, 0.0, 0.0))
    g = with_rays.grid()
    i = int(3.0 / 0.05)  # y = 0
    assert (g[i, int(3.3 / 0.05):int(4.85 / 0.05)] == FREE).all()  # 0.3 .. 1.85 m ahead
    assert g[i, int(5.02 / 0.05)] == OCCUPIED  # the wall at 2 m
    assert g[i, int(5.3 / 0.05)] == UNKNOWN  # behind it
    import dataclasses

    no_rays = Mapper(dataclasses.replace(cfg, carve_free_rays=False))
    no_rays.update(depth, k, (0.0, 0.0, 0.0))
    assert no_rays.grid()[i, int(3.5 / 0.05)] == UNKNOWN  # 0.5 m ahead: below the image


def test_edge_margin_inside_and_outside() -> None:
    m = NavigationMap((40, 20), 0.05, (-0.5, -1.0))  # x in [-0.5, 0.5], y in [-1, 1] m
    assert m.edge_margin_m(0.0, 0.0) == pytest.approx(0.5)
    assert m.edge_margin_m(0.4, 0.9) == pytest.approx(0.1)
    assert m.edge_margin_m(0.7, 0.0) == pytest.approx(-0.2)  # outside: negative


def test_the_sight_layer_holds_what_stands_above_the_camera_and_not_a_low_obstacle() -> None:
    """A frame of a wall 2 m ahead (x 3.0) above a sofa-high box 1 m ahead (x 2.0): only the
    wall's points above the camera (0.88 m) and below sight_top_m count as hiding."""
    from esc.mapping.projection import depth_cells

    t = map_T_camera(1.0, 0.0, 0.0, 0.88)
    depth = np.full((48, 64), 2.0, np.float32)
    depth[30:, :] = 1.0  # the lower rows: the box's front at 1 m (below the camera)
    shape = (40, 40)
    floor, obstacle, sight, _ = depth_cells(depth, K, t, 5.0, 0.1, 1.05, 0.1, (0.0, -2.0),
                                            shape, sight_top_m=1.8)
    m = NavigationMap(shape, 0.1, (0.0, -2.0))
    m.add_hits(floor, obstacle, sight)
    blocked = m.sight_blocked()
    cols = np.flatnonzero(blocked.any(axis=0))
    assert cols.size and set(cols.tolist()) == {30}  # the wall's column of cells, x 3.0-3.1
    assert not blocked[:, 20].any()  # the box at x 2.0 hides nothing
    assert (m.grid()[:, 20] == OCCUPIED).any()  # and is an obstacle all the same
    none = depth_cells(depth, K, t, 5.0, 0.1, 1.05, 0.1, (0.0, -2.0), shape)[2]
    assert none.size == 0  # sight_top_m 0: no sight points
