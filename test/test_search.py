"""planner_node's search (esc.planner.search, ROS-free) on hand-built maps: what a step asks
the node to publish, say and do."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from esc.mapping.frontiers import extract_frontiers
from esc.planner.config import PlannerConfig
from esc.planner.inputs import NO_FRONTIER_MAPS, PlannerInputs
from esc.planner.outcome import StopReason
from esc.planner.policy import FIRST_EXPLORE_STEP, LOOK_AROUND_STEPS, MapView
from esc.planner.priors import PriorTables
from esc.planner.search import Outcome, Search

RES = 0.05
ORIGIN = (-1.0, -1.0)
POSE = (2.0, 1.0, 0.0)


def closed_room() -> np.ndarray:
    """A 4 m x 2 m free room with walls all round, seen whole: no frontier."""
    g = np.full((80, 120), -1, np.int8)
    g[20:60, 20:100] = 0
    g[19, 19:101] = g[60, 19:101] = 100
    g[19:61, 19] = g[19:61, 100] = 100
    return g


def open_room() -> np.ndarray:
    """The same room with its east wall missing: unknown space beyond, one frontier."""
    g = closed_room()
    g[20:60, 100] = 0
    return g


def view(grid: np.ndarray, xy: tuple[float, float]) -> MapView:
    return MapView(grid, RES, ORIGIN, lambda: extract_frontiers(grid, RES, ORIGIN, xy, 0.18, 5))


def search(lockstep: bool = True, **changes: object) -> Search:
    cfg = dataclasses.replace(PlannerConfig(), method="gow", lockstep=lockstep, **changes)
    return Search(cfg, PlannerInputs(lockstep, 1.0, 1.0))


def run_until(s: Search, grid: np.ndarray, steps: int, stamp0: int = 1) -> list[Outcome]:
    """Steps on the same map and pose until the search finishes (or ``steps`` run out)."""
    out = []
    for i in range(steps):
        o = s.step(POSE, view(grid, POSE[:2]), None, stamp0 + i)
        out.append(o)
        if o.finish is not None:
            break
    return out


def test_a_method_that_reads_priors_waits_for_both_tables() -> None:
    cfg = dataclasses.replace(PlannerConfig(), method="esc")
    s = Search(cfg, PlannerInputs(True, 1.0, 1.0))
    tables = PriorTables()
    tables.put("object", "bed", {"pillow": 0.9})
    assert s.start("bed", tables, POSE) == "waiting for the prior tables of 'bed'"
    assert s.agent is None
    tables.put("room", "bed", {"bedroom": 1.0})
    assert s.start("bed", tables, POSE) is None and s.agent is not None
    assert s.driver is None  # cmd_vel: the agent drives
    gow = search()
    assert gow.start("bed", PriorTables(), POSE) is None and gow.agent is not None


def test_look_around_commands_then_a_frontier_choice_is_published_and_said() -> None:
    s = search()
    s.start("bed", PriorTables(), POSE)
    outs = run_until(s, open_room(), FIRST_EXPLORE_STEP)
    turns = outs[:LOOK_AROUND_STEPS]
    assert all(o.command is not None and o.command.turn_rad != 0.0 for o in turns)
    assert all(o.choice is None and o.finish is None and not o.hold for o in turns)
    first = outs[LOOK_AROUND_STEPS]
    assert first.choice is not None and first.choice.x > 3.5  # the open east side
    said = [line.text for line in first.lines]
    assert said[0].startswith(f"frontier ({first.choice.x:.2f}, {first.choice.y:.2f}) of 1 ")
    assert said[-1] == "look-around done: exploring"
    assert s.path_length_m == pytest.approx(sum(abs(o.command.forward_m) for o in outs
                                                if o.command is not None))
    assert s.progress().steps == FIRST_EXPLORE_STEP and s.progress().phase == "explore"


def test_a_live_no_frontier_stop_waits_for_maps_that_agree() -> None:
    s = search(lockstep=False)
    s.start("bed", PriorTables(), POSE)
    outs = run_until(s, closed_room(), LOOK_AROUND_STEPS + NO_FRONTIER_MAPS + 2)
    held = [o for o in outs if o.hold]
    assert len(held) == NO_FRONTIER_MAPS - 1  # each on another map stamp
    assert all(o.finish is None and o.command is None for o in held)
    assert held[0].lines[-1].text.startswith(f"{StopReason.NO_FRONTIER} on this map")
    end = outs[-1]
    assert end.finish is not None and end.finish.reason == StopReason.NO_FRONTIER
    # Lockstep ends at once, as the benchmark's agent does.
    s2 = search(lockstep=True)
    s2.start("bed", PriorTables(), POSE)
    outs2 = run_until(s2, closed_room(), LOOK_AROUND_STEPS + 3)
    assert not any(o.hold for o in outs2) and outs2[-1].finish is not None


def test_a_policy_that_raises_ends_the_search_with_the_reason() -> None:
    s = search()

    class Broken:
        def step(self, *_a: object) -> object:
            raise KeyError("a policy bug")

    s.agent = Broken()  # type: ignore[assignment]
    o = s.step(POSE, view(open_room(), POSE[:2]), None, 1)
    assert o.drop == "policy_failed" and o.finish is not None and o.finish.stop
    assert o.finish.reason == "policy failed: KeyError: 'a policy bug'"
    assert [(line.level, line.text) for line in o.lines] == [
        ("error", "policy failed: KeyError: 'a policy bug'; the search ends")]


def test_goal_pose_targets_path_and_nav2_results() -> None:
    s = search(lockstep=False, drive="navigate_to_pose")
    s.start("bed", PriorTables(), POSE)
    assert s.driver is not None
    first = s.step(POSE, view(open_room(), POSE[:2]), None, 1)
    assert first.target is not None and first.phase == "look_around" and first.command is None
    assert first.lines[-1].text.endswith("for NavigateToPose [look_around]")
    moved = (POSE[0] + 0.3, POSE[1] + 0.4, POSE[2])
    s.step(moved, view(open_room(), moved[:2]), None, 2)
    assert s.path_length_m == pytest.approx(0.5)  # the poses' distance, not a command's
    aborted = s.step(moved, view(open_room(), moved[:2]), None, 3, ("aborted", ""))
    assert aborted.lines[0].level == "warn"
    assert aborted.lines[0].text.startswith("NavigateToPose aborted: ")
    canceled = s.step(moved, view(open_room(), moved[:2]), None, 4, ("canceled", " (code 5)"))
    assert canceled.finish is not None
    assert canceled.finish.reason == StopReason.NAVIGATION_CANCELED
    assert canceled.target is None and canceled.choice is None
    s.new_goal()
    assert s.agent is None and s.path_length_m == 0.0 and s.progress().phase == "starting"
    assert math.isnan(s.progress().distance_remaining_m)


def test_a_goal_hypothesis_with_no_way_to_it_is_said_pursued_then_dropped() -> None:
    from esc.planner.groundings import SemanticObject

    s = search(action_space="discrete")
    s.start("towel", PriorTables(), POSE)
    towel = SemanticObject("towel", 0.9, 4.3, 0.5, 5)  # beyond the closed room's east wall
    grid = closed_room()
    said: list[str] = []
    for i in range(LOOK_AROUND_STEPS + 3):
        v = MapView(grid, RES, ORIGIN, [], [towel])
        o = s.step(POSE, v, None, i + 1)
        said += [line.text for line in o.lines]
        if o.finish is not None:
            break
    assert any(t.startswith("pursuing towel #5 (score 0.90)") for t in said), said
    assert any("towel #5 at (4.30, 0.50) dropped: no reachable view point; the search goes on"
               in t for t in said), said
    assert o.finish is not None and o.finish.reason == StopReason.NO_FRONTIER
