"""ObjectNav metrics with Habitat's definitions, as small classes with ``reset`` and ``update``.

- success: the agent called STOP with geodesic distance to a view point of a goal instance
  under 0.1 m (view points: navigable positions within 1.0 m of the object that see it);
- SPL = S * d0 / max(d0, p), p the sum of the agent's Euclidean steps (Anderson et al. 2018);
- SoftSPL = max(0, 1 - dT / d0) * d0 / max(d0, p), dT the geodesic distance at the end;
- plus what the paper's error analysis (table 4) needs: whether a goal instance was ever in
  view, whether the agent was stuck (within 1 m for 400 consecutive steps), and the distance
  from each chosen frontier to the nearest goal view point and to the nearest goal object
  (table 4's FrontierDist: "the average distance between chosen frontiers and the closest goal
  object"; see :meth:`GoalField.object_distance_at`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import numpy as np
import numpy.typing as npt

from esc.sim.house import House
from esc.sim.navgrid import NavGrid


class EpisodeEnd(StrEnum):
    """Why the simulator ended an episode (``EpisodeMetrics.reason``)."""

    STOPPED = "stopped"  # the agent called STOP
    MAX_STEPS = "max_steps"  # the step budget is spent


SUCCESS_DISTANCE_M = 0.1
MAX_STEPS = 500
STUCK_STEPS = 400
STUCK_RADIUS_M = 1.0
# A goal counts as "in view" when at least this fraction of the image shows one of its
# instances (20 pixels at 640x480): a speck is not a sighting.
IN_VIEW_MIN_FRACTION = 20 / (640 * 480)


class GoalField:
    """Geodesic distance from everywhere to the nearest view point of any goal instance.

    :raises ValueError: when the house has no instance of ``goal`` with a view point, or its
        view points cannot be reached from anywhere else.
    """

    def __init__(self, house: House, nav: NavGrid, goal: str) -> None:
        instances = house.instances_of(goal)
        if not instances:
            raise ValueError(f"goal {goal!r} is not in house {house.seed} (it has: "
                             f"{', '.join(house.categories())})")
        views = np.zeros(nav.navigable.shape, bool)
        for o in instances:
            views |= nav.view_points(o)
        if not views.any():
            raise ValueError(f"goal {goal!r} in house {house.seed} has no navigable view point")
        self.goal, self.nav, self.view_points = goal, nav, views
        self.distance = nav.geodesic(views)
        if not (np.isfinite(self.distance) & (self.distance > 0)).any():
            # Only the view points themselves are reachable: an island of a few cells (say
            # behind furniture) cut off from the rest of the navigable space.
            raise ValueError(f"goal {goal!r} in house {house.seed}: no navigable cell outside "
                             "its view points reaches them")
        self.instance_ids = {o.id for o in instances}
        self.centers = np.array([o.center[:2] for o in instances])
        self._instances = instances
        self._object_field: tuple[npt.NDArray[np.float64], float] | None = None

    def object_distance_at(self, x: float, y: float) -> float:
        """Distance (m) from ``(x, y)`` to the nearest goal object (our reading of the paper's
        table 4, which leaves the path open): geodesic over the navigable floor to the cells
        nearest an instance's footprint (within 0.1 m of the closest any navigable cell gets
        to it), plus that closest approach, so an object the robot can stand 0.3 m from
        counts 0.3 m from there; exact to within that 0.1 m rim and half a grid cell. Computed
        once per episode."""
        if self._object_field is None:
            nav = self.nav
            ii, jj = np.nonzero(nav.navigable)
            xs, ys = nav.to_world(ii, jj)
            gap = np.full(ii.shape, np.inf)
            for o in self._instances:
                (x0, y0, _), (x1, y1, _) = o.bounds
                gap = np.minimum(gap, np.hypot(xs - np.clip(xs, x0, x1),
                                               ys - np.clip(ys, y0, y1)))
            closest = float(gap.min())
            foot = np.zeros(nav.navigable.shape, bool)
            near = gap <= closest + 0.1
            foot[ii[near], jj[near]] = True
            self._object_field = (nav.geodesic(foot), closest)
        field_, closest = self._object_field
        return _field_at(self.nav, field_, x, y) + closest

    def at(self, x: float, y: float) -> float:
        """Geodesic distance (m) from ``(x, y)``: via the nearest navigable cell within 0.15 m,
        since the robot may stand closer to an obstacle than the inflated grid allows."""
        return _field_at(self.nav, self.distance, x, y)


def _field_at(nav: NavGrid, distance: npt.NDArray[np.float64], x: float, y: float) -> float:
    """A geodesic field's value at ``(x, y)`` via the nearest navigable cell within 0.15 m."""
    i, j = nav.to_cell(x, y)
    r = int(np.ceil(0.15 / nav.resolution))
    h, w = nav.navigable.shape
    i0, i1, j0, j1 = max(i - r, 0), min(i + r + 1, h), max(j - r, 0), min(j + r + 1, w)
    if i0 >= i1 or j0 >= j1:
        return math.inf
    d = distance[i0:i1, j0:j1]
    ii, jj = np.mgrid[i0:i1, j0:j1]
    cx, cy = nav.to_world(ii, jj)
    total = d + np.hypot(cx - x, cy - y)
    return float(total.min())


@dataclass
class StepInfo:
    """What one control step tells the metrics."""

    x: float
    y: float
    stopped: bool = False
    goal_pixels_fraction: float = 0.0
    chosen_frontier: tuple[float, float] | None = None


@dataclass
class EpisodeResult:
    """Final values of every metric of one episode."""

    success: bool
    spl: float
    softspl: float
    d0_m: float
    distance_to_goal_m: float
    path_length_m: float
    steps: int
    stopped: bool
    goal_ever_in_view: bool
    stuck: bool
    frontier_distances_m: list[float] = field(default_factory=list)
    # None: not measured (the node graph's EpisodeMetrics message does not carry it).
    frontier_object_distances_m: list[float] | None = field(default_factory=list)

    def as_dict(self) -> dict[str, Any]:
        """Plain dict for JSON."""
        return dict(self.__dict__)


class Metric:
    """Base of one metric: ``reset`` at episode start, ``update`` after every step."""

    name = ""
    depends: tuple[str, ...] = ()
    value: Any = None

    def reset(self, field_: GoalField, d0: float, start: tuple[float, float],
              metrics: dict[str, Metric]) -> None:
        """Start a new episode."""

    def update(self, step: StepInfo, metrics: dict[str, Metric]) -> None:
        """Take one step into account."""


class DistanceToGoal(Metric):
    """Geodesic distance to the nearest goal view point, metres."""

    name = "distance_to_goal"

    def reset(self, field_: GoalField, d0: float, start: tuple[float, float],
              metrics: dict[str, Metric]) -> None:
        self.field = field_
        self.value = field_.at(*start)

    def update(self, step: StepInfo, metrics: dict[str, Metric]) -> None:
        self.value = self.field.at(step.x, step.y)


class PathLength(Metric):
    """Sum of the agent's Euclidean steps, metres."""

    name = "path_length"

    def reset(self, field_: GoalField, d0: float, start: tuple[float, float],
              metrics: dict[str, Metric]) -> None:
        self.value, self.last = 0.0, start

    def update(self, step: StepInfo, metrics: dict[str, Metric]) -> None:
        self.value += math.dist(self.last, (step.x, step.y))
        self.last = (step.x, step.y)


class Success(Metric):
    """STOP called within 0.1 m (geodesic) of a goal view point."""

    name = "success"
    depends = ("distance_to_goal",)

    def reset(self, field_: GoalField, d0: float, start: tuple[float, float],
              metrics: dict[str, Metric]) -> None:
        self.value = False

    def update(self, step: StepInfo, metrics: dict[str, Metric]) -> None:
        if step.stopped:
            self.value = metrics["distance_to_goal"].value < SUCCESS_DISTANCE_M


class SPL(Metric):
    """Success weighted by (normalised inverse) path length."""

    name = "spl"
    depends = ("success", "path_length")

    def reset(self, field_: GoalField, d0: float, start: tuple[float, float],
              metrics: dict[str, Metric]) -> None:
        self.d0, self.value = d0, 0.0

    def update(self, step: StepInfo, metrics: dict[str, Metric]) -> None:
        p = metrics["path_length"].value
        self.value = float(metrics["success"].value) * self.d0 / max(self.d0, p)


class SoftSPL(Metric):
    """Progress towards the goal weighted by path length, with or without success."""

    name = "softspl"
    depends = ("distance_to_goal", "path_length")

    def reset(self, field_: GoalField, d0: float, start: tuple[float, float],
              metrics: dict[str, Metric]) -> None:
        self.d0, self.value = d0, 0.0

    def update(self, step: StepInfo, metrics: dict[str, Metric]) -> None:
        p, dt = metrics["path_length"].value, metrics["distance_to_goal"].value
        progress = max(0.0, 1.0 - dt / self.d0) if math.isfinite(dt) else 0.0
        self.value = progress * self.d0 / max(self.d0, p)


class GoalEverInView(Metric):
    """Whether a goal instance ever filled at least ``IN_VIEW_MIN_FRACTION`` of the image."""

    name = "goal_ever_in_view"

    def reset(self, field_: GoalField, d0: float, start: tuple[float, float],
              metrics: dict[str, Metric]) -> None:
        self.value = False

    def update(self, step: StepInfo, metrics: dict[str, Metric]) -> None:
        self.value = self.value or step.goal_pixels_fraction >= IN_VIEW_MIN_FRACTION


class Stuck(Metric):
    """Within 1 m of one spot for 400 consecutive steps (the paper's planning error)."""

    name = "stuck"

    def reset(self, field_: GoalField, d0: float, start: tuple[float, float],
              metrics: dict[str, Metric]) -> None:
        self.value, self.trace = False, [start]

    def update(self, step: StepInfo, metrics: dict[str, Metric]) -> None:
        self.trace.append((step.x, step.y))
        if not self.value and len(self.trace) > STUCK_STEPS:
            window = np.asarray(self.trace[-(STUCK_STEPS + 1):])
            self.value = bool(np.hypot(*(window - window[0]).T).max() <= STUCK_RADIUS_M)


class FrontierDistance(Metric):
    """Geodesic distance from each newly chosen frontier to the nearest goal view point."""

    name = "frontier_distances"
    depends = ("distance_to_goal",)

    def reset(self, field_: GoalField, d0: float, start: tuple[float, float],
              metrics: dict[str, Metric]) -> None:
        self.field, self.value = field_, []
        self.last: tuple[float, float] | None = None

    def update(self, step: StepInfo, metrics: dict[str, Metric]) -> None:
        if step.chosen_frontier is not None and step.chosen_frontier != self.last:
            self.last = step.chosen_frontier
            self.value.append(self._distance(*step.chosen_frontier))

    def _distance(self, x: float, y: float) -> float:
        return self.field.at(x, y)


class FrontierObjectDistance(FrontierDistance):
    """Distance from each newly chosen frontier to the nearest goal object (table 4)."""

    name = "frontier_object_distances"

    def _distance(self, x: float, y: float) -> float:
        return self.field.object_distance_at(x, y)


def default_metrics() -> list[Metric]:
    """The metrics of an ObjectNav episode, each after the ones it depends on."""
    return [DistanceToGoal(), PathLength(), Success(), SPL(), SoftSPL(), GoalEverInView(),
            Stuck(), FrontierDistance(), FrontierObjectDistance()]


class EpisodeMeter:
    """Runs the metrics of one episode.

    :param field_: distances to the goal's view points in this house.
    :param d0: geodesic distance from the start to the nearest view point, metres (> 0).
    :param start: start position ``(x, y)``.
    """

    def __init__(self, field_: GoalField, d0: float, start: tuple[float, float],
                 max_steps: int = MAX_STEPS) -> None:
        if not d0 > 0:
            raise ValueError(f"d0 must be > 0, got {d0}")
        self.metrics = {m.name: m for m in default_metrics()}
        for m in self.metrics.values():
            m.reset(field_, d0, start, self.metrics)
        self.d0, self.steps, self.max_steps, self.stopped = d0, 0, max_steps, False

    @property
    def done(self) -> bool:
        """STOP was called or the step budget is spent."""
        return self.stopped or self.steps >= self.max_steps

    def update(self, step: StepInfo) -> None:
        """Take one step (the last one may carry ``stopped``)."""
        if self.done:
            raise RuntimeError("episode already over")
        self.steps += 1
        self.stopped = step.stopped
        for m in self.metrics.values():
            m.update(step, self.metrics)

    def result(self) -> EpisodeResult:
        """The metric values now."""
        v = {k: m.value for k, m in self.metrics.items()}
        return EpisodeResult(
            success=bool(v["success"]), spl=float(v["spl"]), softspl=float(v["softspl"]),
            d0_m=self.d0, distance_to_goal_m=float(v["distance_to_goal"]),
            path_length_m=float(v["path_length"]), steps=self.steps, stopped=self.stopped,
            goal_ever_in_view=bool(v["goal_ever_in_view"]), stuck=bool(v["stuck"]),
            frontier_distances_m=[float(x) for x in v["frontier_distances"]],
            frontier_object_distances_m=[float(x) for x in v["frontier_object_distances"]])


def goal_pixel_fraction(instance_image: npt.NDArray[np.int32], goal_ids: set[int]) -> float:
    """Fraction of pixels that show one of ``goal_ids``."""
    if instance_image.size == 0 or not goal_ids:
        return 0.0
    return float(np.isin(instance_image, list(goal_ids)).mean())
