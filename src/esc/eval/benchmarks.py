"""The measurements behind ``esc bench render|mapping|perception``; the command prints them.

Speed is measured against the first implementation of the same step (the ``reference``) in
the same run, interleaved call by call so that the machine's noise hits both alike, and
reported as medians and ratios (machines of one class differ 2.5-3x). Nothing here asserts a
speed; the tests assert correctness.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import partial
from typing import Any

import numpy as np


def interleaved_medians(calls: Mapping[str, Callable[[], object]], repeat: int,
                        before: Callable[[], object] | None = None) -> dict[str, float]:
    """Median wall time (s) of each call over ``repeat`` rounds; each round calls ``before``
    (untimed, e.g. a step of the world) and then every call once, in order."""
    times: dict[str, list[float]] = {name: [] for name in calls}
    for _ in range(repeat):
        if before is not None:
            before()
        for name, fn in calls.items():
            t0 = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - t0)
    return {name: float(np.median(v)) for name, v in times.items()}


@dataclass(frozen=True)
class RenderSpeed:
    """One image size's render medians (s per frame): RGB + depth + semantic (``current``),
    the first implementation (``reference``) and without the semantic pass."""

    width: int
    height: int
    renderer: str
    median_s: dict[str, float]


def render_speed(seed: int, frames: int, width: int, height: int, renderer: str = "auto"
                 ) -> RenderSpeed:
    """Render ``frames`` frames of house ``seed`` (the world turning between them) with each
    path of :class:`~esc.sim.world.World`."""
    from esc.sim.config import SimConfig
    from esc.sim.world import World

    world = World(SimConfig(image_width=width, image_height=height, house_seed=seed,
                            renderer=renderer))
    try:
        world.render()  # warm-up
        med = interleaved_medians(
            {"reference": world.render_reference, "current": world.render,
             "no_segmentation": partial(world.render, segmentation=False)},
            frames, before=lambda: world.step(0.0, 0.5))
        return RenderSpeed(width, height, world.renderer, med)
    finally:
        world.close()


@dataclass
class MappingSpeed:
    """Medians (s) of one map update (640x480 depth into the 40 m grid) and of the frontier
    extraction with path distances on an 800 x 800 map, each with its reference; whether
    the update's grid equals the reference's; the clusters found."""

    update_s: dict[str, float]
    same_grid: bool
    frontier_s: dict[str, float]
    clusters: int


def mapping_speed(seed: int, repeat: int) -> MappingSpeed:
    """Time the map update on a real depth frame of house ``seed`` and the frontier extraction
    on a fixed synthetic map (a 20 m square of known floor with 60 random obstacles)."""
    from esc.mapping.config import MappingConfig
    from esc.mapping.frontiers import extract_frontiers, extract_frontiers_reference
    from esc.mapping.mapper import Mapper
    from esc.sim.config import SimConfig
    from esc.sim.world import World

    world = World(SimConfig(house_seed=seed))
    try:
        _, depth, _ = world.render()
        k, pose = world.intrinsics, world.pose
    finally:
        world.close()
    mapper, reference = Mapper(MappingConfig()), Mapper(MappingConfig())
    update = interleaved_medians({"current": lambda: mapper.update(depth, k, pose),
                                  "reference": lambda: reference.update_reference(depth, k,
                                                                                  pose)},
                                 repeat)
    same = bool((mapper.grid() == reference.grid()).all())
    rng = np.random.default_rng(0)
    grid = np.full((800, 800), -1, np.int8)
    grid[200:600, 200:600] = 0
    for _ in range(60):  # furniture and walls
        i, j = rng.integers(200, 590, 2)
        grid[i:i + rng.integers(2, 30), j:j + rng.integers(2, 30)] = 100
    args = (grid, 0.05, (-20.0, -20.0), (0.0, 0.0), 0.18, 5)
    frontier = interleaved_medians({"current": lambda: extract_frontiers(*args),
                                    "reference": lambda: extract_frontiers_reference(*args)},
                                   repeat)
    return MappingSpeed(update, same, frontier, len(extract_frontiers(*args)))


@dataclass
class MappingAccuracy:
    """The scripted sweeps' accuracy over several houses (:mod:`esc.eval.mapping_quality`)."""

    free_iou: dict[int, float] = field(default_factory=dict)
    object_errors_m: list[float] = field(default_factory=list)
    object_surface_errors_m: list[float] = field(default_factory=list)
    extent_spill_m: list[float] = field(default_factory=list)
    rooms_correct: int = 0
    rooms_labelled: int = 0
    objects_seen: int = 0
    objects_mapped: int = 0


def mapping_accuracy(seeds: list[int], width: int, height: int,
                     progress: Callable[[Any], None] | None = None) -> MappingAccuracy:
    """Sweep each house (the ``sim`` detector on perfect settings feeding the semantic map);
    ``progress`` gets each house's :class:`~esc.eval.mapping_quality.SweepResult`."""
    from esc.eval.mapping_quality import sweep_house
    from esc.sim.config import SimConfig

    acc = MappingAccuracy()
    for seed in seeds:
        r = sweep_house(seed, SimConfig(house_seed=seed, image_width=width,
                                        image_height=height), semantic=True)
        acc.free_iou[seed] = r.free_iou
        acc.object_errors_m += r.object_errors_m
        acc.object_surface_errors_m += r.object_surface_errors_m
        acc.extent_spill_m += r.extent_spill_m
        acc.rooms_correct += r.room_correct_cells
        acc.rooms_labelled += r.room_labelled_cells
        acc.objects_seen += r.objects_true_seen
        acc.objects_mapped += r.objects_mapped
        if progress is not None:
            progress(r)
    return acc


def detector_quality_by_level(seeds: list[int], width: int, height: int,
                              progress: Callable[[str, int, Any], None] | None = None
                              ) -> dict[str, Any]:
    """The sim detector's counts at every named noise level over the sweeps of ``seeds``
    (each sweep rendered once for all levels); ``progress`` gets (level, house, quality)."""
    from esc.eval.detector_quality import DetectorQuality, score_frames, sweep_frames
    from esc.perception.sim_detector import NOISE_LEVELS
    from esc.text import PhraseEmbedder

    embedder = PhraseEmbedder()
    totals = {name: DetectorQuality() for name in NOISE_LEVELS}
    for seed in seeds:
        sweep = sweep_frames(seed, width, height)
        for name, noise in NOISE_LEVELS.items():
            q = score_frames(sweep, noise, embedder=embedder)
            totals[name].add(q)
            if progress is not None:
                progress(name, seed, q)
    return totals
