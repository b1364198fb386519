"""The last metres: goal hypotheses that persist, and a stop rule derived from the success rule.

The benchmark counts a STOP as a success when the robot stands at a *view point* of a goal
object: a navigable place within 1.0 m of the object's footprint that sees it (Habitat
ObjectNav; paper section 3.1; :mod:`esc.sim.metrics`). The agent's own version of that rule,
measured on its maps:

- **extent**: a hypothesis is one goal instance of the semantic map, with the cells its
  detections covered (:attr:`esc.planner.groundings.SemanticObject.cells`), not its centre;
- **view point**: a free cell, clear of obstacles by the robot radius, within
  ``view_distance_m - stop_margin_m`` of the extent (within ``view_distance_m`` itself where
  the map holds no such cell: the margin is kept where it can be), with a line of sight over
  the map to the
  extent's nearest cell: the ray crosses no cell where the camera saw structure above its own
  height (``MapView.sight``: walls, tall furniture; a sofa, a bed or a table is lower and does
  not hide what is on it);
- **stop rule**: STOP where the robot's cell is a view point by that rule (it need not be clear
  of obstacles: the robot stands there), once it faces the extent (it turns on the spot
  first if it must: the approach pose faces the object);
- **approach**: the driving field's sources are the view points; while none is mapped yet, the
  cells within reach of the extent that are still unknown (driving there maps them); when the
  surroundings are mapped and no view point can be reached, the hypothesis is unreachable.

Hypotheses persist (:class:`HypothesisTracker`): the instance being pursued stays the target
until it is reached or found unreachable (no view point, its approach budget spent, or no
progress); another instance takes over only when its score beats the pursued one's by
``hypothesis_switch_margin``. A hypothesis found unreachable is not pursued again, and the
search goes on: the next hypothesis, then frontiers; once no frontier is left, the dropped
hypotheses get one more try each (the map has grown since), and only then does the search end.

``approach: paper-v1`` keeps the first behaviour instead (:mod:`esc.planner.policy`: the
best-scoring instance of each frame, the cells within ``goal_stop_radius_m`` of its centre,
STOP near it once the approach budget is spent), so that committed records stay reproducible.

Frames: ``map``, metres; cells ``(i, j)`` = (row along y, column along x) of the navigation
grid, flat index ``i * cols + j``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import numpy as np
import numpy.typing as npt
from scipy import ndimage

from esc.geodesic import inflate
from esc.gridcells import GridGeometry
from esc.mapping.grid import FREE, OCCUPIED, UNKNOWN
from esc.planner.groundings import SemanticObject

APPROACHES = ("view-point", "paper-v1")


class PursuitEnd(StrEnum):
    """How the pursuit of one hypothesis ended (the episode records' vocabulary)."""

    REACHED = "reached"
    """The robot stood where the stop rule holds and stopped."""
    NO_VIEW_POINT = "no reachable view point"
    """Its surroundings are mapped and no view point can be reached (or no path leads)."""
    BUDGET = "approach budget spent"
    """``goal_budget_steps`` passed without reaching a view point."""
    STUCK = "no progress"
    """``stuck_steps`` without getting ``progress_radius_m`` from where the robot was."""
    REPLACED = "replaced by a stronger hypothesis"
    """Another instance's score passed this one's by the switch margin (it stays open)."""
    GONE = "gone from the map"
    """The semantic map no longer holds the instance (a cleared map)."""
    UNFINISHED = "episode ended"
    """The episode ended during the pursuit (step budget, cancel)."""


# The ends after which the hypothesis is not pursued again.
CLOSING = frozenset({PursuitEnd.REACHED, PursuitEnd.NO_VIEW_POINT, PursuitEnd.BUDGET,
                     PursuitEnd.STUCK, PursuitEnd.GONE})


@dataclass
class Pursuit:
    """One stretch of steps with a hypothesis as the target."""

    start_step: int
    end_step: int | None = None
    end: str = ""
    stop_m: float | None = None  # reached: the mapped distance to the extent at the STOP

    def as_dict(self) -> dict[str, Any]:
        """Plain dict (episode records)."""
        d: dict[str, Any] = {"start_step": self.start_step, "end_step": self.end_step,
                             "end": self.end}
        if self.stop_m is not None:
            d["stop_m"] = round(self.stop_m, 3)
        return d


@dataclass
class Hypothesis:
    """One goal instance of the semantic map, as the planner believes in it.

    :param key: the instance id (or, for an input without ids, its index, negated).
    :param first_step: the control step at which it was first in the semantic map.
    :param first_distance_m: robot to instance centre then, Euclidean, metres.
    :param true_goal: whether it is a true goal instance (set by the evaluator only).
    """

    key: int
    label: str
    score: float
    xy: tuple[float, float]
    cells: tuple[int, ...]
    first_step: int
    first_distance_m: float
    pursuits: list[Pursuit] = field(default_factory=list)
    closed: str = ""
    true_goal: bool | None = None
    reopened: bool = False  # opened once more when nothing was left to explore

    def as_dict(self) -> dict[str, Any]:
        """Plain dict (episode records)."""
        return {"instance": self.key, "score": round(self.score, 4),
                "xy": [round(self.xy[0], 3), round(self.xy[1], 3)],
                "first_step": self.first_step,
                "first_distance_m": round(self.first_distance_m, 3),
                "true_goal": self.true_goal, "closed": self.closed,
                "reopened": self.reopened, "pursuits": [p.as_dict() for p in self.pursuits]}


class HypothesisTracker:
    """The goal hypotheses of one search and the one being pursued.

    :param goal: the goal label.
    :param switch_margin: the score by which another open instance must beat the pursued
        one to take over.
    """

    def __init__(self, goal: str, switch_margin: float) -> None:
        self.goal, self.switch_margin = goal, switch_margin
        self.hypotheses: dict[int, Hypothesis] = {}
        self.active: Hypothesis | None = None

    def update(self, objects: Sequence[SemanticObject], step: int,
               robot_xy: tuple[float, float]) -> Hypothesis | None:
        """Take in this step's goal instances; return the hypothesis to pursue (None: none
        open)."""
        seen: set[int] = set()
        for n, o in enumerate(objects):
            if o.label != self.goal:
                continue
            key = o.id if o.id else -(n + 1)
            seen.add(key)
            h = self.hypotheses.get(key)
            if h is None:
                self.hypotheses[key] = Hypothesis(key, o.label, o.score, (o.x, o.y), o.cells,
                                                  step, math.dist(robot_xy, (o.x, o.y)))
            else:
                h.score, h.xy, h.cells = o.score, (o.x, o.y), o.cells
        a = self.active
        if a is not None and a.key not in seen:
            self.end(PursuitEnd.GONE, step)
        open_ = [h for h in self.hypotheses.values() if not h.closed and h.key in seen]
        if not open_:
            return self.active
        best = max(open_, key=lambda h: (h.score, -h.key))
        a = self.active
        if a is None:
            self._pursue(best, step)
        elif best is not a and best.score >= a.score + self.switch_margin:
            self.end(PursuitEnd.REPLACED, step)
            self._pursue(best, step)
        return self.active

    def _pursue(self, h: Hypothesis, step: int) -> None:
        h.pursuits.append(Pursuit(step))
        self.active = h

    def end(self, how: PursuitEnd, step: int) -> None:
        """End the active pursuit (closing the hypothesis unless it was only replaced)."""
        a = self.active
        if a is None:
            return
        if a.pursuits and a.pursuits[-1].end_step is None:
            a.pursuits[-1].end_step, a.pursuits[-1].end = step, str(how)
        if how in CLOSING:
            a.closed = str(how)
        self.active = None

    def reopen(self) -> bool:
        """Nothing is left to explore: open once more the hypotheses dropped for their budget,
        for no progress or for no reachable view point (the map has grown since), each at most
        once. True when one was opened."""
        again = [h for h in self.hypotheses.values()
                 if h.closed in (PursuitEnd.BUDGET, PursuitEnd.STUCK, PursuitEnd.NO_VIEW_POINT)
                 and not h.reopened]
        for h in again:
            h.closed, h.reopened = "", True
        return bool(again)

    def records(self) -> list[dict[str, Any]]:
        """Every hypothesis, in the order first seen (episode records)."""
        return [h.as_dict() for h in sorted(self.hypotheses.values(),
                                            key=lambda h: (h.first_step, h.key))]


@dataclass(frozen=True)
class ViewPoints:
    """The view points of one hypothesis over a window of the grid.

    :param window: ``(i0, j0)``, the grid cell of the window's corner.
    :param distance_m: per window cell, the distance to the extent's nearest cell, metres.
    :param nearest: per window cell, the grid ``(i, j)`` of that nearest extent cell (2, H, W).
    :param stand: cells where the stop rule holds (in reach, line of sight).
    :param sources: the approach's field sources: the view points the robot fits in, or,
        while there are none, the unknown cells in reach (driving there maps them).
    :param viewable: some view point is one the robot fits in.
    :param mapped_out: no view point the robot fits in, and no unknown cell left in reach.
    """

    window: tuple[int, int]
    distance_m: npt.NDArray[np.float64]
    nearest: npt.NDArray[np.int64]
    stand: npt.NDArray[np.bool_]
    sources: npt.NDArray[np.bool_]
    viewable: bool
    mapped_out: bool

    def holds_at(self, cell: tuple[int, int]) -> bool:
        """The stop rule at grid cell ``cell``."""
        i, j = cell[0] - self.window[0], cell[1] - self.window[1]
        h, w = self.stand.shape
        return 0 <= i < h and 0 <= j < w and bool(self.stand[i, j])

    def is_source(self, cell: tuple[int, int]) -> bool:
        """Whether grid cell ``cell`` is one of the approach's field sources."""
        i, j = cell[0] - self.window[0], cell[1] - self.window[1]
        h, w = self.sources.shape
        return 0 <= i < h and 0 <= j < w and bool(self.sources[i, j])

    def distance_at(self, cell: tuple[int, int]) -> float:
        """The distance (m) from grid cell ``cell`` to the extent (inf outside the window)."""
        i, j = cell[0] - self.window[0], cell[1] - self.window[1]
        h, w = self.distance_m.shape
        return float(self.distance_m[i, j]) if 0 <= i < h and 0 <= j < w else math.inf

    def facing(self, geometry: GridGeometry, xy: tuple[float, float]) -> float:
        """Yaw (rad, map frame) from ``xy`` towards the extent's cell nearest it."""
        i, j = geometry.cell(xy[0], xy[1])
        wi = min(max(i - self.window[0], 0), self.stand.shape[0] - 1)
        wj = min(max(j - self.window[1], 0), self.stand.shape[1] - 1)
        tx, ty = geometry.centre(int(self.nearest[0, wi, wj]), int(self.nearest[1, wi, wj]))
        return math.atan2(ty - xy[1], tx - xy[0])


def extent_cells(h: Hypothesis, geometry: GridGeometry) -> tuple[npt.NDArray[np.int64],
                                                                 npt.NDArray[np.int64]]:
    """The grid cells ``(i, j)`` of a hypothesis's extent (its centre's cell when it has none
    on the grid)."""
    assert geometry.shape is not None
    cols = geometry.shape[1]
    flat = np.asarray(h.cells, np.int64)
    i, j = flat // cols, flat % cols
    ok = geometry.contains(i, j)
    if not ok.any():
        ci, cj = geometry.cell(h.xy[0], h.xy[1])
        return np.array([ci], np.int64), np.array([cj], np.int64)
    return i[ok], j[ok]


def view_points(grid: npt.NDArray[np.int8], sight: npt.NDArray[np.bool_] | None,
                geometry: GridGeometry, h: Hypothesis, reach_m: float,
                clearance_m: float, view_m: float | None = None) -> ViewPoints:
    """The view points of hypothesis ``h`` (see the module's rules).

    :param grid: the occupancy grid (0 free, 100 occupied, -1 unknown).
    :param sight: cells a line of sight may not cross; None (an input without the layer):
        the occupied cells, which is stricter (a sofa then hides the cushion on it).
    :param reach_m: the stop rule's distance from the extent, metres
        (``view_distance_m - stop_margin_m``).
    :param clearance_m: the robot radius, metres: a view point must leave the robot room
        to stand there (the driving field reaches one in the planning margin's band through
        the free cells next to it).
    :param view_m: ``view_distance_m``, d_s itself (None: ``reach_m``): where no view point
        the robot fits in is mapped within ``reach_m``, those within ``view_m`` are the view
        points (and the stop rule's reach) instead; the margin is kept where the map allows.
    """
    res = geometry.resolution_m
    rows, cols = grid.shape
    outer = reach_m if view_m is None else max(view_m, reach_m)
    ei, ej = extent_cells(h, geometry)
    pad = math.ceil((outer + clearance_m) / res) + 2
    i0, j0 = max(int(ei.min()) - pad, 0), max(int(ej.min()) - pad, 0)
    i1, j1 = min(int(ei.max()) + pad + 1, rows), min(int(ej.max()) + pad + 1, cols)
    sub = grid[i0:i1, j0:j1]
    block = (sight[i0:i1, j0:j1] if sight is not None else sub == OCCUPIED).copy()
    mine = np.zeros(sub.shape, bool)
    mine[ei - i0, ej - j0] = True
    block &= ~mine  # the object's own cells do not hide it
    dist, idx = ndimage.distance_transform_edt(~mine, return_indices=True)
    dist_m = dist * res
    near = dist_m <= outer
    # Line of sight from each cell in reach to its nearest extent cell, sampled every half
    # cell (as esc.sim.navgrid.view_points does on the simulator's side).
    ci, cj = np.nonzero(near & ~mine)
    ti, tj = idx[0][ci, cj], idx[1][ci, cj]
    n = max(math.ceil(outer / (res / 2)) + 2, 2)
    t = np.linspace(0.0, 1.0, n)[None, :]
    pi = np.rint(ci[:, None] + (ti - ci)[:, None] * t).astype(np.int64)
    pj = np.rint(cj[:, None] + (tj - cj)[:, None] * t).astype(np.int64)
    blocked = block[pi, pj].any(axis=1) if ci.size else np.zeros(0, bool)
    seen = np.zeros(sub.shape, bool)
    seen[ci[~blocked], cj[~blocked]] = True
    seen |= near & mine  # standing over the object's own cell
    fits = ~inflate(sub == OCCUPIED, clearance_m, res)
    for within in dict.fromkeys((reach_m, outer)):  # the margin kept first, then d_s
        stand = seen & (sub != OCCUPIED) & (dist_m <= within)
        points = stand & (sub == FREE) & fits
        if points.any():
            break
    unknown = near & (sub == UNKNOWN) & fits
    sources = points if points.any() else unknown
    nearest = np.stack([idx[0] + i0, idx[1] + j0]).astype(np.int64)
    return ViewPoints((i0, j0), dist_m, nearest, stand, sources, bool(points.any()),
                      not points.any() and not unknown.any())


@dataclass(frozen=True)
class ApproachRule:
    """The approach's thresholds (from :class:`~esc.planner.config.PlannerConfig`).

    :param reach_m: ``view_distance_m - stop_margin_m``: the stop rule's distance, metres.
    :param clearance_m: the robot radius, metres.
    :param view_m: ``view_distance_m`` (d_s): the stop rule's distance where no view point
        within ``reach_m`` is mapped.
    :param switch_margin: ``hypothesis_switch_margin``.
    :param budget_steps: ``goal_budget_steps``: steps one pursuit may take.
    :param stuck_steps: ``stuck_steps``: steps without progress before a pursuit is dropped.
    :param face_tolerance_rad: ``heading_tolerance_deg``: where the stop rule holds, the
        robot first turns until it faces the extent within this, then STOPs.
    """

    reach_m: float
    clearance_m: float
    switch_margin: float
    budget_steps: int
    stuck_steps: int
    face_tolerance_rad: float
    view_m: float | None = None


@dataclass(frozen=True)
class ApproachStep:
    """The approach's decision for one step.

    :param hypothesis: the hypothesis pursued now (None: none open; explore).
    :param stop: the stop rule holds where the robot stands, and it faces the extent.
    :param points: its view points (None with no hypothesis).
    :param turn_rad: the stop rule holds, but the robot must first turn this much
        (counter-clockwise) to face the extent; 0 otherwise.
    """

    hypothesis: Hypothesis | None
    stop: bool = False
    points: ViewPoints | None = None
    turn_rad: float = 0.0


class Approach:
    """The view-point approach of one search (the module's rules).

    :param goal: the goal label.
    :param rule: its thresholds.
    """

    def __init__(self, goal: str, rule: ApproachRule) -> None:
        self.rule = rule
        self.tracker = HypothesisTracker(goal, rule.switch_margin)
        self.points: ViewPoints | None = None

    def step(self, pose: tuple[float, float, float], grid: npt.NDArray[np.int8],
             sight: npt.NDArray[np.bool_] | None, geometry: GridGeometry,
             objects: Sequence[SemanticObject], step: int, progress_step: int,
             may_stop: bool = True) -> ApproachStep:
        """Track the hypotheses, end a pursuit that cannot succeed, and say whether to STOP
        here (only when ``may_stop``) or where to drive.

        :param progress_step: the last step at which the robot made progress (moved
            ``progress_radius_m`` from where it was).
        """
        r = self.rule
        here = geometry.cell(pose[0], pose[1])
        for _ in range(len(self.tracker.hypotheses) + len(objects) + 1):
            h = self.tracker.update(objects, step, pose[:2])
            if h is None:
                self.points = None
                return ApproachStep(None)
            pts = view_points(grid, sight, geometry, h, r.reach_m, r.clearance_m, r.view_m)
            self.points = pts
            if may_stop and pts.holds_at(here):
                err = math.remainder(pts.facing(geometry, pose[:2]) - pose[2], math.tau)
                if abs(err) > r.face_tolerance_rad:
                    return ApproachStep(h, False, pts, err)
                self.tracker.end(PursuitEnd.REACHED, step)
                h.pursuits[-1].stop_m = pts.distance_at(here)
                return ApproachStep(h, True, pts)
            start = h.pursuits[-1].start_step
            if pts.mapped_out:
                self.tracker.end(PursuitEnd.NO_VIEW_POINT, step)
            elif step - start > r.budget_steps:
                self.tracker.end(PursuitEnd.BUDGET, step)
            elif step - max(progress_step, start) > r.stuck_steps:
                self.tracker.end(PursuitEnd.STUCK, step)
            else:
                return ApproachStep(h, False, pts)
        self.points = None
        return ApproachStep(None)

    def unreachable(self, step: int) -> None:
        """No path leads to the pursued hypothesis's view points: close it."""
        self.tracker.end(PursuitEnd.NO_VIEW_POINT, step)
        self.points = None

    def finish(self, step: int) -> None:
        """The episode ends: an open pursuit is recorded as unfinished."""
        self.tracker.end(PursuitEnd.UNFINISHED, step)

    def approach_pose(self, geometry: GridGeometry, robot_xy: tuple[float, float]
                      ) -> tuple[float, float, float] | None:
        """The approach pose for another navigation stack: the source cell nearest the robot
        (Euclidean), facing the extent's cell nearest it; None with no hypothesis."""
        pts = self.points
        if pts is None or not pts.sources.any():
            return None
        ii, jj = np.nonzero(pts.sources)
        xs, ys = geometry.centres(ii + pts.window[0], jj + pts.window[1])
        k = int(np.argmin(np.hypot(xs - robot_xy[0], ys - robot_xy[1])))
        x, y = float(xs[k]), float(ys[k])
        return x, y, pts.facing(geometry, (x, y))
