"""The navigation policy and the groundings on hand-built maps (no simulator)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from esc.mapping.frontiers import extract_frontiers
from esc.planner.config import PlannerConfig
from esc.planner.groundings import RoomLayer, SemanticObject, ground, near_rooms, short_dist
from esc.planner.policy import LOOK_AROUND_STEPS, Agent, MapView

RES = 0.05
ORIGIN = (-1.0, -1.0)


def room(width_m: float = 6.0, height_m: float = 4.0) -> np.ndarray:
    """A known free room with walls, everything else unknown."""
    rows, cols = int(height_m / RES) + 40, int(width_m / RES) + 40
    g = np.full((rows, cols), -1, np.int8)
    g[20:-20, 20:-20] = 0
    g[19, 19:-19] = g[-20, 19:-19] = 100
    g[19:-19, 19] = g[19:-19, -20] = 100
    return g


def view(grid: np.ndarray, xy: tuple[float, float], objects: list[SemanticObject] | None = None,
         rooms: RoomLayer | None = None) -> MapView:
    return MapView(grid, RES, ORIGIN,
                   lambda: extract_frontiers(grid, RES, ORIGIN, xy, 0.18, 5), objects or [],
                   rooms)


def drive(agent: Agent, grid: np.ndarray, pose: tuple[float, float, float], steps: int,
          objects: list[SemanticObject] | None = None, blocked_x: float | None = None
          ) -> tuple[tuple[float, float, float], list]:
    """Apply the agent's actions with a kinematic robot; ``blocked_x``: an unseen wall there."""
    actions = []
    for _ in range(steps):
        a = agent.step(pose, view(grid, pose[:2], objects))
        actions.append(a)
        if a.stop:
            break
        yaw = pose[2] + a.turn_rad
        x = pose[0] + a.forward_m * math.cos(yaw)
        y = pose[1] + a.forward_m * math.sin(yaw)
        if blocked_x is not None and x > blocked_x and abs(y - 1.0) < 0.6:
            x, y = pose[0], pose[1]  # the robot bumps into what the map does not show
        pose = (x, y, math.remainder(yaw, math.tau))
    return pose, actions


def test_short_dist_and_near_rooms() -> None:
    assert short_dist([2.0, 4.0]).tolist() == [1.0, 0.5]
    assert short_dist([0.0, 0.1]).tolist() == [1.0, 0.5]  # 0 counts as one 5 cm cell
    ids = np.zeros((40, 40), np.uint8)
    conf = np.zeros((40, 40), np.float32)
    ids[:, 20:], conf[:, 20:] = 1, 0.8  # x >= 0 is the kitchen
    layer = RoomLayer(ids, conf, ("kitchen",), RES, ORIGIN)
    near = near_rooms(np.array([[-0.2, 0.0], [-0.7, 0.0]]), layer, ["bedroom", "kitchen"], 0.6)
    assert near.tolist() == [[0.0, pytest.approx(0.8)], [0.0, 0.0]]


def test_groundings_follow_the_maps() -> None:
    fronts = np.array([[0.0, 0.0], [5.0, 0.0]])
    objs = [SemanticObject("sink", 0.9, 1.0, 0.0), SemanticObject("sink", 0.7, 0.5, 0.0),
            SemanticObject("bed", 0.8, 5.0, 1.7)]
    g, olabels, rlabels = ground(fronts, [2.0, 4.0], objs, None, {"sink": 0.9, "bed": 0.1},
                                 {"bathroom": 1.0})
    assert olabels == ["bed", "sink"] and rlabels == ["bathroom"]
    assert g.near_obj.tolist() == [[0.0, 0.9], [0.0, 0.0]]  # the bed is 1.7 m away: not near
    assert g.short_dist.tolist() == [1.0, 0.5]
    assert g.cooccur_obj.tolist() == [0.1, 0.9]


# Where each approach stops from a goal given by its centre alone: paper-v1 within
# goal_stop_radius_m, view-point within view_distance_m - stop_margin_m of its one cell.
STOP_WITHIN = {"paper-v1": 0.5, "view-point": 1.0 - 0.25}


@pytest.mark.parametrize("approach", sorted(STOP_WITHIN))
def test_look_around_then_drive_to_a_visible_goal_and_stop(approach: str) -> None:
    grid = room()
    agent = Agent(PlannerConfig(method="gow", approach=approach), "toilet", {}, {})
    goal = [SemanticObject("toilet", 0.8, 4.0, 1.0)]
    pose, actions = drive(agent, grid, (0.5, 1.0, 0.0), 200, goal)
    assert all(a.turn_rad == pytest.approx(math.radians(30)) and not a.forward_m
               for a in actions[:LOOK_AROUND_STEPS])
    assert actions[-1].stop and actions[-1].reason == "at the goal"
    assert math.dist(pose[:2], (4.0, 1.0)) <= STOP_WITHIN[approach] + RES
    assert all(abs(a.forward_m) <= 0.25 + 1e-9 and abs(a.turn_rad) <= math.radians(30) + 1e-9
               for a in actions)


def test_recovers_from_an_obstacle_the_map_misses() -> None:
    grid = room()
    agent = Agent(PlannerConfig(method="gow"), "toilet", {}, {})
    goal = [SemanticObject("toilet", 0.8, 4.0, 1.0)]
    pose, actions = drive(agent, grid, (0.5, 1.0, 0.0), 400, goal, blocked_x=2.0)
    assert agent._blocked, "three bumps should mark the cell ahead as blocked"
    assert actions[-1].stop  # it went round (or gave up near the goal), it did not hang
    assert math.dist(pose[:2], (4.0, 1.0)) < 2.5


def test_frontier_methods() -> None:
    grid = np.full((120, 200), -1, np.int8)
    grid[40:80, 20:180] = 0  # a corridor open at both ends: two frontiers
    grid[39, 19:181] = grid[80, 19:181] = 100
    pose = (-1.0 + 60 * RES, -1.0 + 60 * RES, 0.0)  # 2 m from its left end, 6 m from its right
    v = view(grid, pose[:2])
    fronts = v.get_frontiers()
    assert len(fronts) == 2
    base = PlannerConfig()
    gow = Agent(dataclasses.replace(base, method="gow"), "toilet", {}, {})
    gow.state.steps = LOOK_AROUND_STEPS
    a = gow.step(pose, view(grid, pose[:2]))
    near = min(fronts, key=lambda f: f.path_distance_m)
    assert a.choice is not None and (a.choice.x, a.choice.y) == near.position
    picks = set()
    for seed in range(6):
        rnd = Agent(dataclasses.replace(base, method="random-frontier"), "toilet", {}, {}, seed)
        rnd.state.steps = LOOK_AROUND_STEPS
        c = rnd.step(pose, view(grid, pose[:2])).choice
        again = Agent(dataclasses.replace(base, method="random-frontier"), "toilet", {}, {},
                      seed)
        again.state.steps = LOOK_AROUND_STEPS
        assert c is not None and again.step(pose, view(grid, pose[:2])).choice.x == c.x
        picks.add(c.x)
    assert len(picks) == 2  # both frontiers get picked over seeds
    # ESC: a bed near the far frontier and a prior that says the goal is near beds.
    far = max(fronts, key=lambda f: f.path_distance_m)
    bed = [SemanticObject("bed", 0.9, far.position[0] - 0.5, far.position[1])]
    esc = Agent(dataclasses.replace(base, method="esc-object"), "pillow",
                {"bed": 1.0, "sink": 0.0}, {"bedroom": 1.0})
    esc.state.steps = LOOK_AROUND_STEPS
    a = esc.step(pose, view(grid, pose[:2], bed))
    assert a.choice is not None and (a.choice.x, a.choice.y) == far.position
    assert a.choice.rules["object_pos"] < a.choice.candidates[1 - a.choice.index].rules[
        "object_pos"] or a.choice.loss < min(c.loss for i, c in enumerate(
            a.choice.candidates) if i != a.choice.index)


def test_the_counterfactual_says_when_the_prior_decided() -> None:
    grid = np.full((120, 200), -1, np.int8)
    grid[40:80, 20:180] = 0  # the corridor of test_frontier_methods: a near and a far frontier
    grid[39, 19:181] = grid[80, 19:181] = 100
    pose = (-1.0 + 60 * RES, -1.0 + 60 * RES, 0.0)
    fronts = view(grid, pose[:2]).get_frontiers()
    far = max(fronts, key=lambda f: f.path_distance_m)
    bed = [SemanticObject("bed", 0.9, far.position[0] - 0.5, far.position[1])]

    def choose(prior: dict[str, float], counterfactual: bool = True) -> object:
        agent = Agent(dataclasses.replace(PlannerConfig(), method="esc-object"), "pillow",
                      prior, {"bedroom": 0.5}, counterfactual=counterfactual)
        agent.state.steps = LOOK_AROUND_STEPS
        return agent.step(pose, view(grid, pose[:2], bed)).choice

    led = choose({"bed": 1.0, "sink": 0.0})  # the prior pulls to the far frontier
    assert led is not None and (led.x, led.y) == far.position
    assert led.uniform_index is not None and led.uniform_index != led.index  # uniform: near
    flat = choose({"bed": 0.5, "sink": 0.5})  # the prior is uniform itself: never differs
    assert flat is not None and flat.uniform_index == flat.index
    assert choose({"bed": 1.0, "sink": 0.0}, counterfactual=False).uniform_index is None


def test_gives_up_when_nothing_is_left_and_at_the_step_budget() -> None:
    grid = np.zeros((60, 60), np.int8)  # all known, all free: no frontier
    agent = Agent(PlannerConfig(method="gow"), "toilet", {}, {})
    agent.state.steps = LOOK_AROUND_STEPS
    a = agent.step((0.5, 0.5, 0.0), view(grid, (0.5, 0.5)))
    assert a.stop and "no reachable frontier" in a.reason
    budget = Agent(dataclasses.replace(PlannerConfig(), max_steps=3, method="gow"), "toilet",
                   {}, {})
    out = [budget.step((0.5, 0.5, 0.0), view(grid, (0.5, 0.5))) for _ in range(4)]
    assert out[-1].stop and "budget" in out[-1].reason


def test_rule_weights_are_the_papers_unless_configured() -> None:
    paper = Agent(PlannerConfig(), "toilet", {}, {})
    assert {r.name: r.weight for r in paper._rules(True, True)} == {
        "object_pos": 1.0, "object_neg": 1.0, "room_pos": 1.0, "room_neg": 1.0,
        "short_dist": 2.0, "sum_constraint": None}
    assert {r.name: r.weight for r in paper._rules(False, True)}["short_dist"] == 1.0
    tuned = Agent(dataclasses.replace(PlannerConfig(), room_weight=3.0, distance_weight=0.5),
                  "toilet", {}, {})
    w = {r.name: r.weight for r in tuned._rules(True, True)}
    assert (w["room_pos"], w["room_neg"], w["short_dist"], w["object_pos"]) == (3.0, 3.0, 0.5,
                                                                               1.0)


@pytest.mark.parametrize("approach", sorted(STOP_WITHIN))
def test_goal_pose_driver_looks_around_then_sends_frontiers_then_the_approach(
        approach: str) -> None:
    from esc.planner.goalpose import LOOK_AROUND_GOALS, GoalPoseDriver, approach_point
    from esc.planner.policy import make_agent

    grid = room()
    grid[20:-20, -20:] = -1  # the room's east part is unknown: a frontier there
    grid[20:-20, -21] = 0
    cfg = dataclasses.replace(PlannerConfig(), method="gow", approach=approach)
    pose = (1.0, 1.0, 0.0)
    driver = GoalPoseDriver(make_agent(cfg, "bed", {}, {}, pose))
    targets = []
    for _ in range(LOOK_AROUND_GOALS):  # the other stack turns the robot on the spot
        nav = driver.step(pose, view(grid, pose[:2]))
        assert nav.phase == "look_around" and nav.new_target and not nav.stop
        assert nav.target is not None and nav.target[:2] == pose[:2]
        targets.append(nav.target[2])
        pose = nav.target
    assert [round(math.degrees(t)) % 360 for t in targets] == [120, 240, 0]
    nav = driver.step(pose, view(grid, pose[:2]))
    assert nav.phase == "explore" and nav.choice is not None and nav.target is not None
    assert nav.target[:2] == (nav.choice.x, nav.choice.y)
    again = driver.step(pose, view(grid, pose[:2]))
    assert not again.new_target and again.target == nav.target  # the same target stays
    # The goal appears: the approach pose is free, within the stop radius, facing the goal.
    bed = SemanticObject("bed", 0.9, 3.0, 2.0)
    nav = driver.step(pose, view(grid, pose[:2], [bed]))
    assert nav.phase == "goal" and nav.new_target and nav.target is not None
    x, y, yaw = nav.target
    assert math.dist((x, y), (3.0, 2.0)) <= STOP_WITHIN[approach] + RES / 2
    assert grid[math.floor((y - ORIGIN[1]) / RES), math.floor((x - ORIGIN[0]) / RES)] == 0
    if approach == "paper-v1":
        assert yaw == pytest.approx(math.atan2(2.0 - y, 3.0 - x))
        assert (x, y) == approach_point(view(grid, pose[:2]), (3.0, 2.0), pose[:2],
                                        cfg.goal_stop_radius_m)
    else:  # facing the bed's one mapped cell, whose centre is within half a cell of (3, 2)
        assert abs(math.remainder(yaw - math.atan2(2.0 - y, 3.0 - x), math.tau)) < 0.05
    stop = driver.step((x, y, yaw), view(grid, (x, y), [bed]))
    assert stop.stop and stop.reason == "at the goal"


@pytest.mark.parametrize("approach", sorted(STOP_WITHIN))
def test_discrete_actions_reach_the_goal_with_whole_steps(approach: str) -> None:
    """In the benchmark's action space every step is one of Habitat's actions, at its full
    size: MOVE_FORWARD 0.25 m, TURN_LEFT / TURN_RIGHT 30 degrees, or STOP."""
    from esc.actions import NavAction

    grid = room()
    agent = Agent(PlannerConfig(method="gow", action_space="discrete", approach=approach),
                  "toilet", {}, {})
    goal = [SemanticObject("toilet", 0.8, 4.0, 2.5)]
    pose, actions = drive(agent, grid, (0.5, 1.0, 0.0), 200, goal)
    assert [a.discrete for a in actions[:LOOK_AROUND_STEPS]] == \
        [NavAction.TURN_LEFT] * LOOK_AROUND_STEPS
    assert actions[-1].stop and actions[-1].discrete is NavAction.STOP
    assert actions[-1].reason == "at the goal"
    assert math.dist(pose[:2], (4.0, 2.5)) <= STOP_WITHIN[approach] + RES
    moves = {NavAction.MOVE_FORWARD: (0.25, 0.0), NavAction.TURN_LEFT: (0.0, math.radians(30)),
             NavAction.TURN_RIGHT: (0.0, -math.radians(30))}
    for a in actions[:-1]:
        assert a.discrete in moves
        assert (a.forward_m, a.turn_rad) == pytest.approx(moves[a.discrete])
    kinds = {a.discrete for a in actions}
    assert NavAction.MOVE_FORWARD in kinds
    assert not kinds & {NavAction.LOOK_UP, NavAction.LOOK_DOWN}  # the policy never tilts


@pytest.mark.parametrize("approach", sorted(STOP_WITHIN))
def test_goal_pose_driver_takes_the_navigation_stacks_results(approach: str) -> None:
    """NavigateToPose's outcome steers the search: succeeded ends the target, aborted
    blacklists it (another frontier follows), an unreachable approach pose ends the search."""
    from esc.planner.goalpose import LOOK_AROUND_GOALS, GoalPoseDriver
    from esc.planner.policy import make_agent

    grid = room(8.0, 4.0)
    grid[20:-20, -20:] = -1  # two unknown patches: two frontiers, east and west
    grid[20:-20, -21] = 0
    grid[20:-20, :20] = -1
    grid[20:-20, 20] = 0
    cfg = dataclasses.replace(PlannerConfig(), method="gow", approach=approach)
    pose = (4.0, 2.0, 0.0)
    driver = GoalPoseDriver(make_agent(cfg, "bed", {}, {}, pose))
    first = driver.step(pose, view(grid, pose[:2]))
    assert first.phase == "look_around"
    driver.reached()  # the stack turned the robot: the next heading, sent even if equal
    second = driver.step(pose, view(grid, pose[:2]))
    assert second.phase == "look_around" and second.new_target
    assert second.target != first.target
    assert driver.unreachable() == "the in-place turn is skipped"
    for _ in range(LOOK_AROUND_GOALS):
        nav = driver.step(pose, view(grid, pose[:2]))
        if nav.phase != "look_around":
            break
        driver.reached()
    assert nav.phase == "explore" and nav.choice is not None and nav.target is not None
    chosen = nav.target[:2]
    said = driver.unreachable()  # Nav2 aborted: blacklisted, the other frontier next
    assert said == f"frontier ({chosen[0]:.2f}, {chosen[1]:.2f}) marked unreachable"
    assert driver.agent.state.blacklist == [chosen]
    other = driver.step(pose, view(grid, pose[:2]))
    assert other.phase == "explore" and other.new_target and other.target is not None
    assert math.dist(other.target[:2], chosen) > 2.0
    driver.reached()  # succeeded: a new choice at once, even away from frontier_reached_m
    assert driver.agent.state.target is None
    bed = SemanticObject("bed", 0.9, 6.0, 2.0)
    nav = driver.step(pose, view(grid, pose[:2], [bed]))
    assert nav.phase == "goal" and nav.new_target
    if approach == "paper-v1":
        # The goal's approach pose is unreachable: the search ends near it, with that reason.
        assert driver.unreachable().startswith("the goal's approach pose is unreachable")
        stop = driver.step(pose, view(grid, pose[:2], [bed]))
        assert stop.stop and stop.reason == "goal not reachable; stopping near it"
    else:  # that hypothesis is dropped, and the search goes on with the frontiers
        assert driver.unreachable() == \
            "the goal's view point is unreachable: that hypothesis is dropped"
        on = driver.step(pose, view(grid, pose[:2], [bed]))
        assert not on.stop and on.phase == "explore"
