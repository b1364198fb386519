"""The view-point approach (esc.planner.approach) and its place in the policy, on literal maps.

Grids at 5 cm: 0 free, 100 occupied, -1 unknown; ``sight`` marks the cells where the camera
saw structure above its own height (walls here; a sofa is lower and hides nothing).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from esc.actions import NavAction
from esc.gridcells import GridGeometry
from esc.mapping.frontiers import extract_frontiers
from esc.planner.approach import (
    Hypothesis,
    HypothesisTracker,
    PursuitEnd,
    view_points,
)
from esc.planner.config import PlannerConfig
from esc.planner.groundings import SemanticObject
from esc.planner.policy import LOOK_AROUND_STEPS, Action, Agent, MapView

RES = 0.05
ORIGIN = (0.0, 0.0)


def walled(rows: int, cols: int) -> tuple[np.ndarray, np.ndarray]:
    """A free room of ``rows`` x ``cols`` cells inside one cell of wall."""
    g = np.zeros((rows, cols), np.int8)
    sight = np.zeros((rows, cols), bool)
    for a in (g, sight):
        a[0, :] = a[-1, :] = a[:, 0] = a[:, -1] = 100 if a is g else True
    return g, sight


def cells_of(geometry: GridGeometry, x0: float, y0: float, x1: float, y1: float
             ) -> tuple[int, ...]:
    """Flat indices of the cells whose centres lie in the box (metres)."""
    assert geometry.shape is not None
    rows, cols = geometry.shape
    ii, jj = np.mgrid[0:rows, 0:cols]
    xs, ys = geometry.centres(ii, jj)
    inside = (xs >= x0) & (xs <= x1) & (ys >= y0) & (ys <= y1)
    return tuple(int(v) for v in np.flatnonzero(inside))


def run(agent: Agent, grid: np.ndarray, sight: np.ndarray | None,
        pose: tuple[float, float, float], objects: list[SemanticObject], steps: int,
        frontiers: bool = True) -> tuple[tuple[float, float, float], list[Action]]:
    """Step ``agent`` with a kinematic robot on a fixed map: a forward step that would bring
    an occupied cell within the robot's radius (0.18 m) does not move it."""
    geometry = GridGeometry(ORIGIN, RES, grid.shape)
    ii, jj = np.nonzero(grid == 100)
    xs, ys = geometry.centres(ii, jj)
    actions = []
    for _ in range(steps):
        xy = pose[:2]
        v = MapView(grid, RES, ORIGIN,
                    (lambda xy=xy: extract_frontiers(grid, RES, ORIGIN, xy, 0.18, 5))
                    if frontiers else [], objects, None, sight)
        a = agent.step(pose, v)
        actions.append(a)
        if a.stop:
            break
        yaw = pose[2] + a.turn_rad
        x, y = pose[0] + a.forward_m * math.cos(yaw), pose[1] + a.forward_m * math.sin(yaw)
        if np.hypot(xs - x, ys - y).min() < 0.18:
            x, y = pose[0], pose[1]
        pose = (x, y, math.remainder(yaw, math.tau))
    return pose, actions


def sofa_room() -> tuple[np.ndarray, np.ndarray, GridGeometry, SemanticObject]:
    """A 6 x 4 m room; a sofa 2 m wide and 0.9 m deep against the far wall (y 3.05-3.95),
    occupied but lower than the camera; a cushion on it, 0.4 m square, its centre 0.6 m
    behind the sofa's front edge."""
    grid, sight = walled(81, 121)
    geometry = GridGeometry(ORIGIN, RES, grid.shape)
    i0, i1 = geometry.cell(0.0, 3.05)[0], geometry.cell(0.0, 3.95)[0]
    j0, j1 = geometry.cell(2.0, 0.0)[1], geometry.cell(4.0, 0.0)[1]
    grid[i0:i1 + 1, j0:j1 + 1] = 100
    cushion = SemanticObject("cushion", 0.8, 3.0, 3.65, 7,
                             cells_of(geometry, 2.8, 3.45, 3.2, 3.85))
    return grid, sight, geometry, cushion


@pytest.mark.parametrize("action_space", ["discrete", "continuous"])
def test_a_cushion_on_a_sofa_paper_v1_never_stops_at_it_view_point_stops_beside_facing_it(
        action_space: str) -> None:
    grid, sight, _, cushion = sofa_room()
    start = (1.0, 1.0, 0.0)
    old = Agent(PlannerConfig(method="gow", approach="paper-v1", action_space=action_space),
                "cushion", {}, {})
    _, acts = run(old, grid, sight, start, [cushion], 400)
    assert not any(a.stop and a.reason == "at the goal" for a in acts)

    new = Agent(PlannerConfig(method="gow", action_space=action_space), "cushion", {}, {})
    pose, acts = run(new, grid, sight, start, [cushion], 400)
    assert acts[-1].stop and acts[-1].reason == "at the goal", acts[-1]
    assert pose[1] < 3.05 - 0.18  # beside the sofa, in front of it
    # within view_distance_m - stop_margin_m (0.75 m) of the cushion's extent
    assert math.dist(pose[:2], (min(max(pose[0], 2.8), 3.2), 3.45)) <= 0.75 + RES
    towards = math.atan2(3.45 - pose[1], min(max(pose[0], 2.8), 3.2) - pose[0])
    assert abs(math.remainder(towards - pose[2], math.tau)) <= math.radians(15) + 1e-6
    if action_space == "discrete":
        assert all(a.discrete in NavAction for a in acts)
    h = new.approach.tracker.records()
    assert [p["end"] for p in h[0]["pursuits"]] == [str(PursuitEnd.REACHED)]


def two_rooms() -> tuple[np.ndarray, np.ndarray, GridGeometry]:
    """Two rooms side by side, 3 m each, a wall between them at x 3.0 with no door; the left
    room is mapped except a strip of unknown floor at its left (a frontier), the right one
    unknown."""
    grid, sight = walled(61, 121)
    geometry = GridGeometry(ORIGIN, RES, grid.shape)
    jw = geometry.cell(3.0, 0.0)[1]
    grid[:, jw], sight[:, jw] = 100, True
    grid[1:-1, jw + 1:-1] = -1
    grid[1:-1, 1:8] = -1
    return grid, sight, geometry


def test_a_hypothesis_behind_a_wall_with_no_view_point_is_dropped_and_the_search_goes_on(
        ) -> None:
    grid, sight, geometry = two_rooms()
    # A towel on the far side of the wall, seen (say) through a gap the map does not hold.
    towel = SemanticObject("towel", 0.9, 3.1, 1.5, 3, cells_of(geometry, 3.06, 1.3, 3.12, 1.7))
    pts = view_points(grid, sight, geometry, Hypothesis(3, "towel", 0.9, (3.1, 1.5),
                                                        towel.cells, 0, 1.0), 0.75, 0.18)
    wi = geometry.cell(2.7, 1.5)
    assert not pts.holds_at(wi)  # beside the wall on the near side: no line of sight
    assert not pts.viewable and not pts.mapped_out  # the far side is still unknown

    agent = Agent(PlannerConfig(method="gow", action_space="discrete"), "towel", {}, {})
    _, acts = run(agent, grid, sight, (1.5, 1.5, 0.0), [towel], 60)
    assert not any(a.stop for a in acts), [a.reason for a in acts if a.stop]
    rec = agent.approach.tracker.records()[0]
    assert rec["closed"] == str(PursuitEnd.NO_VIEW_POINT)
    assert acts[-1].phase == "explore"  # the frontier on the left, after the towel
    assert agent.choices, "a frontier was chosen once the towel was dropped"


def test_a_wall_hides_what_a_sofa_does_not() -> None:
    grid, sight, geometry, cushion = sofa_room()
    h = Hypothesis(7, "cushion", 0.8, (3.0, 3.65), cushion.cells, 0, 1.0)
    pts = view_points(grid, sight, geometry, h, 0.75, 0.18)
    assert pts.holds_at(geometry.cell(3.0, 2.85)) and pts.viewable
    # With the occupied cells as sight blockers (an input without the sight layer) the sofa
    # hides the cushion: stricter, never laxer.
    strict = view_points(grid, None, geometry, h, 0.75, 0.18)
    assert not strict.holds_at(geometry.cell(3.0, 2.85))


def test_one_frame_of_a_slightly_higher_score_does_not_take_the_target_away() -> None:
    t = HypothesisTracker("chair", switch_margin=0.1)
    a = SemanticObject("chair", 0.80, 1.0, 0.0, 1)
    b = SemanticObject("chair", 0.85, 4.0, 0.0, 2)
    assert t.update([a], 1, (0.0, 0.0)).key == 1
    assert t.update([a, b], 2, (0.0, 0.0)).key == 1  # 0.05 higher: not enough
    assert t.update([a, b], 3, (0.0, 0.0)).key == 1
    b2 = SemanticObject("chair", 0.95, 4.0, 0.0, 2)
    assert t.update([a, b2], 4, (0.0, 0.0)).key == 2  # 0.15 higher: it takes over
    first = t.hypotheses[1]
    assert first.closed == "" and first.pursuits[0].end == str(PursuitEnd.REPLACED)


def test_the_agent_keeps_its_target_when_another_instance_peaks_for_one_frame() -> None:
    grid, sight = walled(81, 121)
    a = SemanticObject("chair", 0.80, 5.0, 3.0, 1)
    b = SemanticObject("chair", 0.85, 5.0, 0.6, 2)
    agent = Agent(PlannerConfig(method="gow"), "chair", {}, {})
    pose = (1.0, 2.0, 0.0)
    run(agent, grid, sight, pose, [a], LOOK_AROUND_STEPS + 1, frontiers=False)
    assert agent.state.goal_xy == (5.0, 3.0)
    run(agent, grid, sight, pose, [a, b], 1, frontiers=False)
    assert agent.state.goal_xy == (5.0, 3.0) and agent.approach.tracker.active.key == 1


def test_paper_v1_by_name_gives_the_old_actions() -> None:
    """The actions the code before the view-point approach (commit 15ccaef) took on this map
    (a goal given by its centre only, as then): (discrete action, reason) per step; 0 STOP,
    1 MOVE_FORWARD, 2 TURN_LEFT, 3 TURN_RIGHT."""
    grid, sight, _, _ = sofa_room()
    agent = Agent(PlannerConfig(method="gow", approach="paper-v1", action_space="discrete"),
                  "cushion", {}, {})
    goal = SemanticObject("cushion", 0.8, 4.5, 1.5, 7)
    _, acts = run(agent, grid, sight, (1.0, 1.0, 0.0), [goal], 60)
    got = [(int(a.discrete), a.reason) for a in acts]
    assert got == OLD_ACTIONS


OLD_ACTIONS: list[tuple[int, str]] = (
    [(2, "")] * 13 + [(1, "")] * 4 + [(3, "")] + [(1, "")] * 8 + [(3, ""), (1, ""),
                                                                 (0, "at the goal")])


def test_where_no_view_point_keeps_the_margin_the_view_distance_itself_is_used() -> None:
    """A cushion at the back of a deep sofa: the nearest cells the robot fits in are 0.83 m
    from its extent, beyond view_distance_m - stop_margin_m (0.75 m) but within d_s (1.0 m).
    The margin is kept where the map allows; here the view points within d_s are used, and the
    robot stops there instead of dropping the hypothesis."""
    grid, sight, geometry, _ = sofa_room()
    deep = SemanticObject("cushion", 0.8, 3.0, 3.8, 7, cells_of(geometry, 2.8, 3.7, 3.2, 3.9))
    h = Hypothesis(7, "cushion", 0.8, (3.0, 3.8), deep.cells, 0, 1.0)
    kept = view_points(grid, sight, geometry, h, 0.75, 0.18)
    assert not kept.viewable and kept.mapped_out  # with the margin alone: unreachable
    both = view_points(grid, sight, geometry, h, 0.75, 0.18, view_m=1.0)
    assert both.viewable and not both.mapped_out
    agent = Agent(PlannerConfig(method="gow", action_space="discrete"), "cushion", {}, {})
    pose, acts = run(agent, grid, sight, (1.0, 1.0, 0.0), [deep], 400)
    assert acts[-1].stop and acts[-1].reason == "at the goal", acts[-1]
    assert 0.75 < math.dist(pose[:2], (min(max(pose[0], 2.8), 3.2), 3.7)) <= 1.0 + RES
