"""How often things really stand together in the generated houses: the calibrated oracle.

The PSL rules read a prior score ``s`` of (goal, label) against the neutral 0.5: at 0.5 the
positive and the negative rule of the label cancel, above it a detection of the label pulls the
choice towards its frontier, below it pushes away (:mod:`esc.planner.psl`). A score that is
*right for these rules* therefore says whether the label makes the goal more or less likely
than it is anywhere, and by how much. This module measures exactly that by Monte Carlo on
generated houses that no split uses (:data:`ORACLE_SEEDS`), in houses that hold the goal (an
episode's house always does):

* objects: ``p = P(an instance of the goal within d_o of an instance of X)`` (centres of the
  footprints, world frame, metres; ``d_o`` the planner's ``d_object_m``, 1.6 m), and
  ``p0`` the same for a navigable point drawn uniformly (a lattice of ``point_spacing_m``);
* rooms: ``p = P(a room of type R holds an instance of the goal)`` and ``p0`` the same for a
  room drawn uniformly among all the house's rooms (hallways included; the two rectangles of an
  L-shaped room are one room).

The stored score is ``c = p / (p + p0)``: 0.5 when the label says nothing (``p = p0``), towards 1
when the goal is far more likely by the label than anywhere, towards 0 when it is never there.
``p`` is estimated with ``PSEUDO_COUNT`` pseudo-observations at the base rate,
``(k + m p0) / (n + m)``, so a label seen a handful of times stays near 0.5 instead of
jumping to 0 or 1. Nothing here is fitted to any result: the construction follows from the
rules' neutral value and the houses alone. ``esc oracle estimate`` writes the versioned table
that the ``oracle`` prior backend reads (:mod:`esc.reasoning.oracle`).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from esc.sim.catalog import load_catalog
from esc.sim.generate import generate_house
from esc.sim.house import PROFILES, House
from esc.sim.navgrid import NavGrid

TABLE_FORMAT = "esc-oracle-table"
TABLE_VERSION = 1
ORACLE_SEEDS = range(50_000, 50_600)  # outside every split (esc.sim.episodes.SPLITS)
PSEUDO_COUNT = 10.0
D_OBJECT_M = 1.6  # the planner's d_object_m default (paper: d_o)
POINT_SPACING_M = 0.5

# Extra pseudo-instances for a house: (category, x, y, room name). Tests add a category placed
# independently of everything, whose score must come out at 0.5.
Extra = Callable[[House, NavGrid, np.random.Generator], list[tuple[str, float, float, str]]]


def _base(room: str) -> str:
    return room[:-2] if room.endswith("_l") else room


@dataclass
class Counts:
    """Hit and trial counts ``[k, n]`` of one estimate."""

    objects: dict[str, dict[str, list[int]]] = field(default_factory=dict)  # goal -> X -> k, n
    rooms: dict[str, dict[str, list[int]]] = field(default_factory=dict)  # goal -> R -> k, n
    base_points: dict[str, list[int]] = field(default_factory=dict)  # goal -> k, n
    base_rooms: dict[str, list[int]] = field(default_factory=dict)  # goal -> k, n
    houses: int = 0

    @staticmethod
    def _add(d: dict[str, list[int]], key: str, k: int, n: int) -> None:
        c = d.setdefault(key, [0, 0])
        c[0] += k
        c[1] += n


def count_house(house: House, counts: Counts, d_o: float = D_OBJECT_M,
                spacing_m: float = POINT_SPACING_M, extra: Extra | None = None,
                rng: np.random.Generator | None = None) -> None:
    """Add one house's co-occurrences to ``counts``."""
    nav = NavGrid.from_house(house)
    inst = [(o.category, o.center[0], o.center[1], _base(o.room)) for o in house.objects]
    if extra is not None:
        inst += extra(house, nav, rng or np.random.default_rng(house.seed))
    cats = np.array([c for c, *_ in inst])
    xy = np.array([(x, y) for _, x, y, _ in inst], float).reshape(-1, 2)
    rooms_of = [r for *_, r in inst]
    step = max(1, round(spacing_m / nav.resolution))
    ii, jj = np.nonzero(nav.navigable[::step, ::step])
    px, py = nav.to_world(ii * step, jj * step)
    points = np.stack([px, py], axis=1)
    room_names = sorted({_base(r.name) for r in house.rooms})
    room_type = {_base(r.name): r.type for r in house.rooms}
    counts.houses += 1
    for goal in sorted(set(cats.tolist())):
        g = xy[cats == goal]
        # the base rates: a random navigable point, a random room
        dp = np.min(np.hypot(points[:, None, 0] - g[None, :, 0],
                             points[:, None, 1] - g[None, :, 1]), axis=1)
        Counts._add(counts.base_points, goal, int((dp <= d_o).sum()), len(points))
        holds = {r for c, r in zip(cats.tolist(), rooms_of, strict=True) if c == goal}
        Counts._add(counts.base_rooms, goal, sum(r in holds for r in room_names),
                    len(room_names))
        mine_r = counts.rooms.setdefault(goal, {})
        for r in room_names:
            Counts._add(mine_r, room_type[r], int(r in holds), 1)
        mine_o = counts.objects.setdefault(goal, {})
        for c, x, y, _ in inst:
            if c == goal:
                continue
            d = np.hypot(g[:, 0] - x, g[:, 1] - y)
            Counts._add(mine_o, c, int(bool((d <= d_o).any())), 1)


def calibrated(k: int, n: int, k0: int, n0: int, m: float = PSEUDO_COUNT) -> float:
    """``c = p / (p + p0)`` with ``p0 = k0 / n0`` and ``p = (k + m p0) / (n + m)``.

    >>> calibrated(10, 100, 10, 100)   # as likely as anywhere: says nothing
    0.5
    >>> round(calibrated(50, 100, 10, 100), 2)  # five times the base rate
    0.82
    >>> calibrated(0, 0, 0, 100)       # never seen: neutral
    0.5
    """
    p0 = k0 / n0 if n0 else 0.0
    p = (k + m * p0) / (n + m) if n + m > 0 else p0
    if p + p0 <= 0:
        return 0.5
    return round(p / (p + p0), 6)


def table_from_counts(counts: Counts, m: float = PSEUDO_COUNT) -> dict[str, dict[str, dict[str,
                                                                                       float]]]:
    """goal -> kind -> label -> calibrated score."""
    out: dict[str, dict[str, dict[str, float]]] = {}
    for goal in sorted(counts.base_points):
        k0, n0 = counts.base_points[goal]
        k0r, n0r = counts.base_rooms[goal]
        out[goal] = {
            "object": {x: calibrated(k, n, k0, n0, m)
                       for x, (k, n) in sorted(counts.objects.get(goal, {}).items())},
            "room": {r: calibrated(k, n, k0r, n0r, m)
                     for r, (k, n) in sorted(counts.rooms.get(goal, {}).items())
                     if r != "hallway"}}
    return out


def estimate(seeds: Iterable[int], profile: str = "home", d_o: float = D_OBJECT_M,
             spacing_m: float = POINT_SPACING_M, extra: Extra | None = None,
             progress: Callable[[int, int], None] | None = None) -> Counts:
    """Count co-occurrences over the houses of ``seeds``."""
    seeds = list(seeds)
    counts = Counts()
    for i, s in enumerate(seeds):
        count_house(generate_house(s, profile=profile), counts, d_o, spacing_m, extra,
                    np.random.default_rng([s, 11]))
        if progress is not None:
            progress(i + 1, len(seeds))
    return counts


def table_document(counts: Counts, seeds: Sequence[int], profile: str, d_o: float,
                   spacing_m: float, seconds: float) -> dict[str, Any]:
    """The JSON document ``esc oracle estimate`` writes (format and fields: docs/reasoning.md)."""
    return {"format": TABLE_FORMAT, "version": TABLE_VERSION, "profile": profile,
            "generator_version": PROFILES[profile],
            "catalog_objects": sorted(load_catalog().objects),
            "seeds": [min(seeds), max(seeds)], "houses": counts.houses, "d_object_m": d_o,
            "point_spacing_m": spacing_m, "pseudo_count": PSEUDO_COUNT,
            "estimated_s": round(seconds, 1),
            "scores": table_from_counts(counts),
            "evidence": {"object": counts.objects, "room": counts.rooms,
                         "base_points": counts.base_points, "base_rooms": counts.base_rooms}}


def write_table(path: Path, seeds: Sequence[int] = tuple(ORACLE_SEEDS), profile: str = "home",
                d_o: float = D_OBJECT_M, spacing_m: float = POINT_SPACING_M,
                progress: Callable[[int, int], None] | None = None) -> dict[str, Any]:
    """Estimate and write the table; returns the document."""
    t0 = time.perf_counter()
    counts = estimate(seeds, profile, d_o, spacing_m, progress=progress)
    doc = table_document(counts, seeds, profile, d_o, spacing_m, time.perf_counter() - t0)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(doc, sort_keys=True, separators=(",", ":")) + "\n")
    return doc
