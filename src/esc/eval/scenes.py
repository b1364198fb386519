"""What the in-process evaluators share about a simulated scene: the semantic sensor's frame of
a :class:`~esc.sim.world.World`, the mapping settings of its camera, and the scripted sweep.

The nodes never import this: on the ROS graph the sim bridge publishes the same camera mount
on ``/tf_static`` and the instance ids beside the image, and the nodes read them from there.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from esc.mapping.config import MappingConfig
from esc.perception.detection import SemanticFrame
from esc.sim.config import SimConfig

if TYPE_CHECKING:
    from esc.sim.house import House
    from esc.sim.navgrid import NavGrid
    from esc.sim.world import World

SWEEP_TURNS = 12  # turns per sweep viewpoint: one full circle ...
SWEEP_TURN_RAD = math.radians(30)  # ... in 30 degree steps, Habitat's TURN_LEFT


def mapping_for_sim(c: MappingConfig, sim: SimConfig) -> MappingConfig:
    """``c`` with the simulated camera's mount and range (the in-process evaluators map with
    the mount the bridge publishes on /tf_static)."""
    return dataclasses.replace(c, camera_height_m=sim.camera_height_m,
                               camera_forward_m=sim.camera_forward_m,
                               camera_pitch_deg=sim.camera_pitch_deg,
                               depth_max_m=sim.depth_max_m)


class FrameMaker:
    """Builds the semantic sensor's :class:`SemanticFrame` of ``world``'s renders (the truth
    the ``sim`` detector reads), with the world's instance tables read once."""

    def __init__(self, world: World) -> None:
        inst = world.instances.values()
        self.categories = {i.id: i.category for i in inst}
        self.room_types = {i.id: i.room_type for i in inst}
        self.rooms = {i.id: i.room for i in inst}
        self.house_seed = world.house.seed

    def __call__(self, ids: npt.NDArray[np.integer], depth: npt.NDArray[np.floating],
                 stamp_ns: int) -> SemanticFrame:
        """The frame of one render (``stamp_ns`` seeds the detector's per-frame noise)."""
        return SemanticFrame(ids, depth, self.categories, self.room_types, self.rooms,
                             self.house_seed, stamp_ns)


def sweep_points(house: House, truth: NavGrid, spacing_m: float) -> list[tuple[float, float]]:
    """Navigable viewpoints (map frame, m) on a ``spacing_m`` lattice over every room: per
    lattice point the nearest navigable cell centre within half a spacing, each once."""
    ii, jj = np.nonzero(truth.navigable)
    xs, ys = truth.to_world(ii, jj)
    out: list[tuple[float, float]] = []
    for room in house.rooms:
        x0, y0, x1, y1 = room.rect
        for gx in np.arange(x0 + spacing_m / 2, x1, spacing_m):
            for gy in np.arange(y0 + spacing_m / 2, y1, spacing_m):
                d = np.hypot(xs - gx, ys - gy)
                k = int(np.argmin(d))
                if d[k] < spacing_m / 2 and (float(xs[k]), float(ys[k])) not in out:
                    out.append((float(xs[k]), float(ys[k])))
    return out


def sweep(world: World, truth: NavGrid, spacing_m: float
          ) -> Iterator[tuple[npt.NDArray[np.uint8], npt.NDArray[np.float32],
                              npt.NDArray[np.int32]]]:
    """The scripted sweep of ``world``'s house: at every :func:`sweep_points` viewpoint, a full
    turn of :data:`SWEEP_TURNS` steps of :data:`SWEEP_TURN_RAD`; yields each step's render
    (RGB, depth in m, instance ids) with the world at that step's pose."""
    for x, y in sweep_points(world.house, truth, spacing_m):
        world.pose = (x, y, 0.0)
        for _ in range(SWEEP_TURNS):
            world.step(0.0, SWEEP_TURN_RAD)
            yield world.render()
