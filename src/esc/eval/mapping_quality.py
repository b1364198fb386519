"""How good the navigation map is: a scripted sweep of a simulated house vs its true free space.

The sweep visits, in every room, the navigable cells nearest the points of a ``spacing_m``
lattice and turns the robot a full circle in 30 degree steps at each, rendering and mapping
every step. (The floor closer than 1.4 m is below the camera's field of view — 0.88 m high,
63 degrees vertical — so one spot per room cannot see a room's floor.) Free-space IoU compares
the mapped free cells with the house's true free floor (inside a room, not under a wall or
furniture), on the same 5 cm grid.

With ``semantic=True`` the sweep also runs the ``sim`` detector with ``perfect`` settings on
every frame (all catalogue categories as the object prompt, the paper's room prompt, the 0.61
threshold) and fuses its detections into a semantic map as ``mapping_node`` does. Object error:
for each mapped instance, the horizontal distance from its position to the centre of the
nearest true object of its category (and, since a box centre's depth lands on the object's
visible surface, to the nearest point of that object's footprint). Extent spill: for each mapped
instance with an extent (the cells the planner's stop rule measures from), the 95th percentile
over its cells of the distance from the cell's centre to the nearest footprint of a true object
of its category: how much nearer than any such object the stop rule may think the robot is
(an instance fused from two chairs spills nothing). Room accuracy: of the mapped
free cells that carry a room label, the fraction whose label is the type of the room that
truly contains the cell (hallways, which are not in the prompt, count against it).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from esc.eval.scenes import FrameMaker, mapping_for_sim, sweep
from esc.mapping.config import MappingConfig
from esc.mapping.grid import FREE
from esc.mapping.mapper import Mapper, camera_pose
from esc.mapping.semantic import SemanticMap, fuse_frame
from esc.perception.detection import SemanticFrame, detect_frame
from esc.perception.prompts import ROOMS, THRESHOLD
from esc.perception.sim_detector import SimDetector, SimNoise
from esc.sim.config import SimConfig
from esc.sim.generate import generate_house
from esc.sim.house import House
from esc.sim.navgrid import NavGrid
from esc.sim.world import World
from esc.text import PhraseEmbedder


@dataclass
class SweepResult:
    """Accuracy of one house's map."""

    house_seed: int
    frames: int
    free_iou: float
    free_precision: float
    free_recall: float
    object_errors_m: list[float] = dataclasses.field(default_factory=list)
    object_surface_errors_m: list[float] = dataclasses.field(default_factory=list)
    extent_spill_m: list[float] = dataclasses.field(default_factory=list)
    objects_true_seen: int = 0
    objects_mapped: int = 0
    room_labelled_cells: int = 0
    room_correct_cells: int = 0
    mapped_free_cells: int = 0

    @property
    def room_accuracy(self) -> float:
        """Correct room labels / labelled mapped free cells."""
        return self.room_correct_cells / max(self.room_labelled_cells, 1)


def sweep_house(seed: int, sim: SimConfig | None = None, mapping: MappingConfig | None = None,
                spacing_m: float = 1.5, semantic: bool = False) -> SweepResult:
    """Map house ``seed`` with the scripted sweep; score its free space (and semantics)."""
    sim = sim or SimConfig(house_seed=seed)
    house = generate_house(seed, profile=sim.house_profile)
    truth = NavGrid.from_house(house, robot_radius=sim.robot_radius_m)
    rows, cols = truth.inside.shape
    base = mapping or MappingConfig()
    cfg = dataclasses.replace(base, resolution_m=truth.resolution, origin_x_m=truth.origin[0],
                              origin_y_m=truth.origin[1],
                              size_m=max(rows, cols) * truth.resolution,
                              max_jump_m=1e6)
    cfg = mapping_for_sim(cfg, sim)
    mapper = Mapper(cfg)
    world = World(sim, house)
    frames = 0
    sem = SemanticMap((cfg.cells, cfg.cells), cfg.resolution_m, (cfg.origin_x_m, cfg.origin_y_m))
    detector, frame_of = (_perfect_detector(sim.depth_max_m), FrameMaker(world)
                          ) if semantic else (None, None)
    objects = sorted({o.category for o in house.objects})
    seen: set[int] = set()
    try:
        for rgb, depth, ids in sweep(world, truth, spacing_m):
            mapper.update(depth, world.intrinsics, world.pose)
            frames += 1
            if detector is not None and frame_of is not None:
                seen |= _fuse_frame(detector, frame_of(ids, depth, frames), rgb, depth,
                                    world, cfg, sem, objects)
    finally:
        world.close()
    mapped = mapper.grid()[:rows, :cols] == FREE
    true_free = truth.inside & ~truth.obstacle
    inter = float((mapped & true_free).sum())
    union = float((mapped | true_free).sum())
    result = SweepResult(seed, frames, inter / union if union else 0.0,
                         inter / max(float(mapped.sum()), 1.0),
                         inter / max(float(true_free.sum()), 1.0))
    if semantic:
        _score_semantics(result, house, truth, sem, mapped, seen)
    return result


def _perfect_detector(max_depth_m: float) -> SimDetector:
    return SimDetector(PhraseEmbedder(), SimNoise(perfect=True), max_depth_m)


def _fuse_frame(detector: SimDetector, frame: SemanticFrame, rgb: npt.NDArray[np.uint8],
                depth: npt.NDArray[np.float32], world: World, cfg: MappingConfig,
                sem: SemanticMap, objects: list[str]) -> set[int]:
    """Detect and fuse one frame with the functions perception_node and mapping_node call;
    ids of the true objects detected."""
    dets_o, dets_r = detect_frame(detector, rgb, objects, list(ROOMS), frame, THRESHOLD)
    fuse_frame(sem, dets_o, dets_r, depth, world.intrinsics, camera_pose(cfg, world.pose),
               cfg.depth_max_m)
    return {d.instance_id for d in dets_o}


def _score_semantics(result: SweepResult, house: House, truth: NavGrid, sem: SemanticMap,
                     mapped: npt.NDArray[np.bool_], seen: set[int]) -> None:
    by_cat: dict[str, list[tuple[tuple[float, float], tuple[float, float, float, float]]]] = {}
    for o in house.objects:
        lo, hi = o.bounds
        by_cat.setdefault(o.category, []).append((o.center[:2], (lo[0], lo[1], hi[0], hi[1])))
    for inst in sem.instances:
        cands = by_cat.get(inst.label, [])
        if not cands:
            continue
        x, y = inst.position[:2]
        result.object_errors_m.append(min(math.dist((x, y), c) for c, _ in cands))
        result.object_surface_errors_m.append(min(
            math.hypot(max(b[0] - x, 0.0, x - b[2]), max(b[1] - y, 0.0, y - b[3]))
            for _, b in cands))
        if inst.cells:
            cols = sem.cells[1]
            flat = np.array(sorted(inst.cells))
            cx, cy = sem.geometry.centres(flat // cols, flat % cols)
            d = np.min([np.hypot(np.maximum(np.maximum(b[0] - cx, 0.0), cx - b[2]),
                                 np.maximum(np.maximum(b[1] - cy, 0.0), cy - b[3]))
                        for _, b in cands], axis=0)
            result.extent_spill_m.append(float(np.percentile(d, 95)))
    result.objects_true_seen = len(seen - {0})
    result.objects_mapped = len(sem.instances)
    rows, cols = truth.inside.shape
    ids = sem.room_ids[:rows, :cols]
    labelled = mapped & (ids > 0)
    ii, jj = np.nonzero(labelled)
    xs, ys = truth.to_world(ii, jj)
    correct = 0
    for i, j, x, y in zip(ii, jj, xs, ys, strict=True):
        room = house.room_at(float(x), float(y))
        correct += room is not None and sem.room_labels[int(ids[i, j]) - 1] == room.type
    result.room_labelled_cells, result.room_correct_cells = int(ii.size), int(correct)
    result.mapped_free_cells = int(mapped.sum())
