"""The fast paths of issue 12 give what their references (the first implementations, kept for
``esc bench decision``) give, on small random maps: frontiers, geodesic distances, room
groundings. Speed is measured by the benchmarks, not here."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from esc.geodesic import geodesic_distance, geodesic_distance_reference
from esc.mapping.frontiers import Frontier, extract_frontiers, extract_frontiers_reference
from esc.mapping.grid import FREE, OCCUPIED, UNKNOWN
from esc.planner.groundings import RoomLayer, near_rooms, near_rooms_reference


def _house(seed: int, n: int = 120) -> np.ndarray:
    """A known patch with rooms and clutter inside an unknown grid (cells of 5 cm)."""
    rng = np.random.default_rng(seed)
    g = np.full((n, n), UNKNOWN, np.int8)
    i0, j0 = rng.integers(5, 30, 2)
    i1, j1 = i0 + rng.integers(40, 80), j0 + rng.integers(40, 80)
    g[i0:i1, j0:j1] = FREE
    g[i0:i1, (j0 + j1) // 2] = OCCUPIED  # a wall with a door
    door = rng.integers(i0 + 5, i1 - 15)
    g[door:door + 14, (j0 + j1) // 2] = FREE
    for _ in range(8):
        a, b = rng.integers(i0, i1), rng.integers(j0, j1)
        g[a:a + rng.integers(2, 8), b:b + rng.integers(2, 8)] = OCCUPIED
    for _ in range(4):  # unknown holes inside the known part
        a, b = rng.integers(i0, i1), rng.integers(j0, j1)
        g[a:a + 6, b:b + 6] = UNKNOWN
    return g


def _same(got: list[Frontier], want: list[Frontier]) -> None:
    """Equal but for the last bits of the distances (the window moves the origin the cell
    centres are computed from: 1e-16 m seen)."""
    assert [dataclasses.replace(f, path_distance_m=0.0) for f in got] == \
        [dataclasses.replace(f, path_distance_m=0.0) for f in want]
    for a, b in zip(got, want, strict=True):
        assert a.path_distance_m == pytest.approx(b.path_distance_m, rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("seed", range(12))
def test_frontiers_are_the_reference_ones(seed: int) -> None:
    g = _house(seed)
    free = np.argwhere(g == FREE)
    i, j = free[len(free) // 3]
    for robot in ((j * 0.05 + 0.025 - 3.0, i * 0.05 + 0.025 - 3.0), (-2.9, -2.9)):
        _same(extract_frontiers(g, 0.05, (-3.0, -3.0), robot, 0.18, 5),
              extract_frontiers_reference(g, 0.05, (-3.0, -3.0), robot, 0.18, 5))


def test_an_unknown_grid_has_no_frontiers_and_the_edge_stays_no_neighbour() -> None:
    g = np.full((30, 30), UNKNOWN, np.int8)
    assert extract_frontiers(g, 0.1, (0.0, 0.0), (1.0, 1.0), 0.0) == []
    g[:, :12] = FREE  # known up to the grid's own edge
    _same(extract_frontiers(g, 0.1, (0.0, 0.0), (0.5, 1.5), 0.0, 3),
          extract_frontiers_reference(g, 0.1, (0.0, 0.0), (0.5, 1.5), 0.0, 3))


@pytest.mark.parametrize("seed", range(6))
def test_geodesic_distance_is_the_reference_one(seed: int) -> None:
    rng = np.random.default_rng(seed)
    nav = rng.random((60, 70)) > 0.25
    nav[:, 35] = False  # two halves: the far one unreachable
    src = np.zeros_like(nav)
    src[rng.integers(0, 60), rng.integers(0, 35)] = True
    got = geodesic_distance(nav, src, 0.05)
    want = geodesic_distance_reference(nav, src, 0.05)
    assert np.array_equal(np.isinf(got), np.isinf(want))
    assert np.array_equal(got[np.isfinite(got)], want[np.isfinite(want)])


@pytest.mark.parametrize("stride", [2, 3])
def test_coarse_distances_keep_every_reachable_frontier_reachable(stride: int) -> None:
    """A coarse cell is navigable when any of its cells is: no passage closes, so a frontier
    reachable at full resolution stays reachable. Its distance may differ either way (a gap of
    unknown between two free regions may open a shorter way; a block reached only across a
    corner, a longer one: up to 1 m seen at stride 3), which is why stride 1 is the default."""
    for seed in range(6):
        g = _house(seed)
        free = np.argwhere(g == FREE)
        i, j = free[len(free) // 3]
        robot = (j * 0.05 + 0.025 - 3.0, i * 0.05 + 0.025 - 3.0)
        exact = extract_frontiers(g, 0.05, (-3.0, -3.0), robot, 0.18, 5)
        coarse = extract_frontiers(g, 0.05, (-3.0, -3.0), robot, 0.18, 5, stride)
        assert [f.position for f in coarse] == [f.position for f in exact]
        for a, b in zip(coarse, exact, strict=True):
            if math.isfinite(b.path_distance_m):
                assert math.isfinite(a.path_distance_m)


def test_distance_stride_below_one_is_refused() -> None:
    with pytest.raises(ValueError, match="distance_stride"):
        extract_frontiers(_house(0), 0.05, (0.0, 0.0), (1.0, 1.0), 0.18, 5, 0)


@pytest.mark.parametrize("seed", range(5))
def test_room_groundings_are_the_reference_ones(seed: int) -> None:
    rng = np.random.default_rng(seed)
    ids = rng.integers(0, 4, (50, 60)).astype(np.uint8)
    conf = rng.random((50, 60)).astype(np.float32)
    rooms = RoomLayer(ids, conf, ("bathroom", "kitchen", "bedroom"), 0.05, (-1.0, -0.5))
    xy = rng.uniform(-2.0, 3.0, (17, 2))  # some off the layer
    labels = ["bedroom", "living room", "bathroom", "kitchen"]
    got = near_rooms(xy, rooms, labels, 0.6)
    assert np.array_equal(got, near_rooms_reference(xy, rooms, labels, 0.6))
    assert near_rooms(xy[:0], rooms, labels, 0.6).shape == (0, 4)


def test_map_update_gives_the_reference_map() -> None:
    """The separable projection (no per-point gather) against the (N, 3) reference, on frames
    of a rendered house: the same occupancy grid; the hit counts differ only where float32
    rounding moves a point across a cell border."""
    from esc.mapping.config import MappingConfig
    from esc.mapping.mapper import Mapper
    from esc.sim.config import SimConfig
    from esc.sim.world import World

    world = World(SimConfig(house_seed=5, image_width=160, image_height=120))
    try:
        fast, ref = Mapper(MappingConfig()), Mapper(MappingConfig())
        for _ in range(8):
            _, depth, _ = world.render()
            depth[::7, ::5] = np.nan  # holes, as a real sensor has
            n_fast = fast.update(depth, world.intrinsics, world.pose, check_jump=False).points
            n_ref = ref.update_reference(depth, world.intrinsics, world.pose)
            assert n_fast == n_ref
            world.step(0.25, 0.4)
    finally:
        world.close()
    assert np.array_equal(fast.grid(), ref.grid())
    known = ref.map.floor_hits + ref.map.obstacle_hits > 0
    moved = (fast.map.floor_hits != ref.map.floor_hits) | \
        (fast.map.obstacle_hits != ref.map.obstacle_hits)
    assert moved.sum() <= 0.01 * known.sum()


@pytest.mark.parametrize("size", [(160, 120), (400, 300)])  # TinyRenderer; EGL when it loads
def test_render_gives_the_reference_images(size: tuple[int, int]) -> None:
    from esc.sim.config import SimConfig
    from esc.sim.world import World

    world = World(SimConfig(house_seed=3, image_width=size[0], image_height=size[1]))
    try:
        for _ in range(3):
            rgb, depth, ids = world.render()
            rgb_r, depth_r, ids_r = world.render_reference()
            assert np.array_equal(rgb, rgb_r) and np.array_equal(ids, ids_r)
            assert depth.dtype == np.float32 and np.array_equal(depth, depth_r)
            world.step(0.2, 0.5)
        # Without the semantic pass: no ids, the same depth. (The colour image too with
        # TinyRenderer; with EGL the first frame after a switch between the two kinds of call
        # is shaded slightly differently, its state carrying over, so colour is not compared.)
        rgb, depth, _ = world.render()
        rgb_n, depth_n, ids_n = world.render(segmentation=False)
        assert ids_n is None and np.array_equal(depth_n, depth)
        if world.renderer == "tiny":
            assert np.array_equal(rgb_n, rgb)
    finally:
        world.close()


def test_exact_fast_paths_equal_their_references() -> None:
    """The evaluation's sort-free uniques and the windowed back-projection give exactly what
    np.unique and masking gave (the benchmark's trajectories depend on it)."""
    from esc.camera import CameraIntrinsics
    from esc.mapping.projection import back_project
    from esc.mapping.semantic import _unique_cells
    from esc.perception.sim_detector import _unique_inverse

    rng = np.random.default_rng(5)
    for _ in range(20):
        ids = rng.choice([0, 3, 1000, 1004, 2003, 77], size=(24, 32)).astype(np.int64)
        keys, inv = np.unique(ids, return_inverse=True)
        k2, inv2 = _unique_inverse(ids)
        assert np.array_equal(keys, k2) and np.array_equal(inv.ravel(), inv2)
        flat = rng.integers(0, 10_000, size=500)
        assert np.array_equal(np.unique(flat), _unique_cells(flat))
    k = CameraIntrinsics.from_hfov(32, 24, 79.0)
    depth = rng.uniform(0.2, 6.0, size=(24, 32)).astype(np.float32)
    depth[3, 4] = np.nan
    t = np.eye(4)
    t[:3, 3] = (1.0, 2.0, 0.9)
    masked = np.full_like(depth, np.nan)
    masked[5:20, 7:30] = depth[5:20, 7:30]
    assert np.array_equal(back_project(masked, k, t, 5.0),
                          back_project(depth, k, t, 5.0, window=(7, 30, 5, 20)))
