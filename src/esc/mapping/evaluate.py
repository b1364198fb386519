"""How good the navigation map is: a scripted sweep of a simulated house vs its true free space.

The sweep visits, in every room, the navigable cells nearest the points of a ``spacing_m``
lattice and turns the robot a full circle in 30 degree steps at each, rendering and mapping
every step. (The floor closer than 1.4 m is below the camera's field of view — 0.88 m high,
63 degrees vertical — so one spot per room cannot see a room's floor.) Free-space IoU compares
the mapped free cells with the house's true free floor (inside a room, not under a wall or
furniture), on the same 5 cm grid.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from esc.mapping.config import MappingConfig
from esc.mapping.grid import FREE
from esc.mapping.mapper import Mapper
from esc.sim.config import SimConfig
from esc.sim.house import generate_house
from esc.sim.navgrid import NavGrid
from esc.sim.world import World


@dataclass
class SweepResult:
    """Accuracy of one house's map."""

    house_seed: int
    frames: int
    free_iou: float
    free_precision: float
    free_recall: float


def sweep_points(house: object, truth: NavGrid, spacing_m: float) -> list[tuple[float, float]]:
    """Navigable viewpoints on a lattice over every room."""
    ii, jj = np.nonzero(truth.navigable)
    xs, ys = truth.to_world(ii, jj)
    out: list[tuple[float, float]] = []
    for room in house.rooms:  # type: ignore[attr-defined]
        x0, y0, x1, y1 = room.rect
        for gx in np.arange(x0 + spacing_m / 2, x1, spacing_m):
            for gy in np.arange(y0 + spacing_m / 2, y1, spacing_m):
                d = np.hypot(xs - gx, ys - gy)
                k = int(np.argmin(d))
                if d[k] < spacing_m / 2 and (float(xs[k]), float(ys[k])) not in out:
                    out.append((float(xs[k]), float(ys[k])))
    return out


def sweep_house(seed: int, sim: SimConfig | None = None, mapping: MappingConfig | None = None,
                spacing_m: float = 1.5) -> SweepResult:
    """Map house ``seed`` with the scripted sweep and score its free space."""
    house = generate_house(seed)
    sim = sim or SimConfig(house_seed=seed)
    truth = NavGrid.from_house(house, robot_radius=sim.robot_radius_m)
    rows, cols = truth.inside.shape
    base = mapping or MappingConfig()
    cfg = dataclasses.replace(base, resolution_m=truth.resolution, origin_x_m=truth.origin[0],
                              origin_y_m=truth.origin[1],
                              size_m=max(rows, cols) * truth.resolution,
                              max_jump_m=1e6, camera_height_m=sim.camera_height_m,
                              depth_max_m=sim.depth_max_m)
    mapper = Mapper(cfg)
    world = World(sim, house)
    frames = 0
    try:
        for x, y in sweep_points(house, truth, spacing_m):
            world.pose = (x, y, 0.0)
            for _ in range(12):
                world.step(0.0, math.radians(30))
                _, depth, _ = world.render()
                mapper.update(depth, world.intrinsics, world.pose)
                frames += 1
    finally:
        world.close()
    mapped = mapper.grid()[:rows, :cols] == FREE
    true_free = truth.inside & ~truth.obstacle
    inter = float((mapped & true_free).sum())
    union = float((mapped | true_free).sum())
    return SweepResult(seed, frames, inter / union if union else 0.0,
                       inter / max(float(mapped.sum()), 1.0),
                       inter / max(float(true_free.sum()), 1.0))
