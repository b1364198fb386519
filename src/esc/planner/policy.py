"""The navigation policy of ESC (paper algorithm 1 and its deterministic local policies).

One :class:`Agent` per episode. Each control step it gets the robot pose and what the mapping
node publishes (navigation grid, semantic objects, room layer, frontiers), and returns one
action. With ``action_space: discrete`` (the benchmark's, Habitat's) that is one of
MOVE_FORWARD 0.25 m, TURN_LEFT / TURN_RIGHT 30 degrees or STOP (:class:`esc.actions.NavAction`;
the policy never tilts the camera); with ``continuous`` (a robot's ``/cmd_vel``) a turn of up
to 30 degrees and a forward motion of up to 0.25 m in the same step:

1. **look around**: a full turn in 30 degree steps;
2. **explore**: pick a frontier when none is active, the active one is reached or gone, or
   it has taken too long (then it is blacklisted); methods: ``esc`` (object and room rules),
   ``esc-object``, ``esc-room`` (PSL, :mod:`esc.planner.psl`), ``gow`` (the closest frontier
   at least ``d_f`` away) and ``random-frontier``; drive there along the fast-marching
   distance field over the cells not within the robot radius (+ margin) of an obstacle
   (unknown cells count as traversable);
3. **goal**: once the semantic map holds the goal, approach it (:mod:`esc.planner.approach`:
   to a view point of a persistent hypothesis, else search on; ``paper-v1``: STOP within
   ``goal_stop_radius_m`` of the best instance's centre);
4. **far goal**: a goal detected beyond the depth range (no instance in the map, appendix A.4's
   long-distance rule) is a bearing: drive a few metres towards it and look again;
5. **stuck**: a forward step that moves less than half its length counts as blocked;
   ``blocked_bumps`` in a row mark the cell ahead as an obstacle (the map missed it) and the
   plan is redone; a target pursued without getting ``progress_radius_m`` from anywhere
   recent for ``stuck_steps`` is dropped;
6. give up after ``max_steps``.

Every threshold a user may tune is a :class:`~esc.planner.config.PlannerConfig` field (a
planner_node parameter, with its unit and range); what stays here are the action sizes and the
grid geometry of the path planner.

Frames: ``map`` = the odometry frame, metres and radians, x forward at yaw 0.
"""

from __future__ import annotations

import dataclasses
import math
import time
import zlib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from esc.actions import NavAction
from esc.geodesic import geodesic_distance, inflate
from esc.gridcells import GridGeometry
from esc.mapping.frontiers import Frontier, frontier_mask
from esc.mapping.grid import OCCUPIED
from esc.planner.approach import Approach, ApproachRule, ViewPoints
from esc.planner.choice import Candidate, FrontierChoice
from esc.planner.config import PlannerConfig
from esc.planner.driving import field_window, value_at, waypoint
from esc.planner.groundings import RoomLayer, SemanticObject
from esc.planner.methods import METHODS, Choosing
from esc.planner.outcome import StopReason
from esc.planner.psl import Rule, rules_for

LOOK_AROUND_STEPS = 12
FIRST_EXPLORE_STEP = LOOK_AROUND_STEPS + 1  # the first step after the look-around
TURN_STEP = math.radians(30.0)
FORWARD_STEP_M = 0.25


@dataclass
class MapView:
    """What the planner knows at one step (the mapping node's messages).

    ``frontiers`` may be given as a function, called at most once when the policy needs them
    (in-process runs skip the extraction on steps that pick no frontier; the values are the
    same either way).
    """

    grid: npt.NDArray[np.int8]
    resolution_m: float
    origin: tuple[float, float]
    frontiers: Sequence[Frontier] | Callable[[], Sequence[Frontier]]
    objects: Sequence[SemanticObject] = ()
    rooms: RoomLayer | None = None
    sight: npt.NDArray[np.bool_] | None = None  # cells a line of sight may not cross

    @property
    def geometry(self) -> GridGeometry:
        """Where the grid lies (:mod:`esc.gridcells`)."""
        return GridGeometry(self.origin, self.resolution_m, self.grid.shape[:2])

    def get_frontiers(self) -> Sequence[Frontier]:
        """The frontiers (computed now if given as a function)."""
        if callable(self.frontiers):
            self.frontiers = list(self.frontiers())
        return self.frontiers


@dataclass
class Action:
    """One control step: turn, then move forward (both within the limits); or STOP.

    In the discrete action space ``discrete`` is the action, and ``forward_m`` /
    ``turn_rad`` are its nominal motion (0.25 m, ±30 degrees, or none).
    """

    forward_m: float = 0.0
    turn_rad: float = 0.0
    stop: bool = False
    phase: str = ""
    reason: str = ""
    choice: FrontierChoice | None = None
    discrete: NavAction | None = None

    def __post_init__(self) -> None:
        if self.stop and self.discrete is None:
            self.discrete = NavAction.STOP


@dataclass
class _Target:
    kind: str  # "frontier", "goal", "far_goal"
    xy: tuple[float, float]
    since_step: int
    budget: int


@dataclass
class AgentState:
    """What the agent remembers across steps."""

    steps: int = 0
    blacklist: list[tuple[float, float]] = field(default_factory=list)
    target: _Target | None = None
    blocked_forwards: int = 0
    last_pose: tuple[float, float, float] | None = None
    last_forward: float = 0.0
    progress_anchor: tuple[float, float] | None = None
    progress_step: int = 0
    goal_detected: bool = False
    goal_xy: tuple[float, float] | None = None
    goal_first_step: int | None = None  # the step at which the map first held the goal


def agent_seed(goal: str, start_pose: tuple[float, float, float], seed: int = 0) -> int:
    """random-frontier's seed: the configured ``seed`` mixed with the goal name and the start
    pose to the centimetre, so every episode draws its own sequence and the nodes and the
    in-process evaluator draw the same one."""
    key = f"{goal}|{start_pose[0]:.2f}|{start_pose[1]:.2f}|{start_pose[2]:.2f}"
    return zlib.crc32(key.encode()) ^ seed


def make_agent(config: PlannerConfig, goal: str, object_prior: Mapping[str, float],
               room_prior: Mapping[str, float], start_pose: tuple[float, float, float],
               counterfactual: bool = False) -> Agent:
    """The agent of one search, built the same way by planner_node and the evaluators."""
    return Agent(config, goal, object_prior, room_prior,
                 seed=agent_seed(goal, start_pose, config.seed), counterfactual=counterfactual)


__all__ = ["Action", "Agent", "AgentState", "Candidate", "FrontierChoice", "MapView",
           "agent_seed", "make_agent"]

ChoiceHook = Callable[["Agent", tuple[float, float, float], MapView], None]


class Agent:
    """ESC's policy for one episode.

    :param config: method, solver, thresholds.
    :param goal: the goal label (as the detector reports it).
    :param object_prior: IsCooccur(goal, object) by object label.
    :param room_prior: IsCooccur(goal, room) by room label.
    :param seed: random-frontier's seed (the episode's, for reproducibility).
    :param counterfactual: the ESC methods also solve each choice with a uniform prior
        (:attr:`FrontierChoice.uniform_index`; evaluation only, outside ``solve_ms``).
    """

    def __init__(self, config: PlannerConfig, goal: str, object_prior: Mapping[str, float],
                 room_prior: Mapping[str, float], seed: int = 0,
                 counterfactual: bool = False) -> None:
        self.counterfactual = counterfactual
        self.config = config
        self.goal = goal
        self.object_prior = {k: float(v) for k, v in object_prior.items() if k != goal}
        self.room_prior = {k: float(v) for k, v in room_prior.items()}
        self.rng = np.random.default_rng(seed)
        self.state = AgentState()
        self._blocked: list[tuple[float, float]] = []
        self.choices: list[FrontierChoice] = []
        self._discrete = config.action_space == "discrete"
        # The last driving field and what it was solved from: a step whose obstacles, window
        # and target are those of the previous one (a turn in place, a step through mapped
        # space) reuses it. The field is a function of exactly these, so reuse is exact.
        self.reuse_field = True
        self._field_memo: tuple[tuple[object, ...], npt.NDArray[np.bool_],
                                npt.NDArray[np.float64]] | None = None
        self.field_solves = self.field_reuses = 0
        # Called with (agent, pose, view) before each frontier choice, with the inputs the
        # choice reads (``esc bench decision`` records them); None: no one listens.
        self.on_choice: ChoiceHook | None = None
        self.approach = None if config.approach == "paper-v1" else Approach(goal, ApproachRule(
            config.view_distance_m - config.stop_margin_m, config.robot_radius_m,
            config.hypothesis_switch_margin, config.goal_budget_steps, config.stuck_steps,
            math.radians(config.heading_tolerance_deg), config.view_distance_m))

    # -- the step --------------------------------------------------------------------------
    def step(self, pose: tuple[float, float, float], view: MapView,
             far_goal_bearing: float | None = None) -> Action:
        """The action for this observation (``far_goal_bearing``: radians, counter-clockwise
        from the heading, of a goal detection with no depth within range)."""
        s, c = self.state, self.config
        self._note_motion(pose)
        s.steps += 1
        if s.steps > c.max_steps:
            return Action(stop=True, phase="done", reason=StopReason.STEP_BUDGET)
        if s.steps <= LOOK_AROUND_STEPS:
            if self.approach is None:
                self.update_goal(view)
            else:
                self.approach_target(pose, view, may_stop=False)
            return Action(turn_rad=TURN_STEP, phase="look_around",
                          discrete=NavAction.TURN_LEFT if self._discrete else None)
        while True:  # once, or again after the approach found no path to a hypothesis
            choice, stop = self.decide(pose, view, far_goal_bearing)
            if stop is not None:
                return stop
            assert s.target is not None
            action = self._drive(pose, view, stop_at_goal=s.target.kind == "goal")
            if action is not None:
                action.choice = choice
                return action

    def decide(self, pose: tuple[float, float, float], view: MapView,
               far_goal_bearing: float | None = None
               ) -> tuple[FrontierChoice | None, Action | None]:
        """Where to go (algorithm 1 without the driving): sets :attr:`AgentState.target` to
        the goal once the semantic map holds it, else a far-goal bearing, else a frontier
        (chosen anew when none is active or the active one is reached, gone or timed out).

        :return: the new frontier choice of this step (None when the target stays), and the
            action to take instead of driving (else None): a STOP at the goal or when there
            is nowhere left to go, or the approach's turn on the spot to face the object.
        """
        s = self.state
        if self.approach is not None:
            stop = self.approach_target(pose, view, may_stop=True)
            if stop is not None:
                return None, stop
            if s.target is not None and s.target.kind == "goal":
                return None, None
        else:
            self.update_goal(view)
            if s.goal_xy is not None:
                if s.target is None or s.target.kind != "goal" or math.dist(
                        s.target.xy, s.goal_xy) > 0.3:
                    s.target = _Target("goal", s.goal_xy, s.steps,
                                       self.config.goal_budget_steps)
                return None, None
        # The far-goal rule is for a goal the map does not hold (a dropped hypothesis is held).
        held = self.approach is not None and bool(self.approach.tracker.hypotheses)
        if far_goal_bearing is not None and not held and (
                s.target is None or s.target.kind != "far_goal"):
            a, d = pose[2] + far_goal_bearing, self.config.far_goal_distance_m
            xy = (pose[0] + d * math.cos(a), pose[1] + d * math.sin(a))
            s.target = _Target("far_goal", xy, s.steps, self.config.far_goal_budget_steps)
        choice = None
        if s.target is None or self._target_done(pose, view):
            s.target = None
            if self.on_choice is not None:
                self.on_choice(self, pose, view)
            choice = self.choose_frontier(pose, view)
            if choice is None and self.approach is not None and self.approach.tracker.reopen():
                return self.decide(pose, view, far_goal_bearing)  # a dropped hypothesis again
            if choice is None:
                return None, Action(stop=True, phase="done", reason=StopReason.NO_FRONTIER)
            c = self.config
            s.target = _Target("frontier", (choice.x, choice.y), s.steps,
                               max(c.frontier_budget_min_steps,
                                   int(c.frontier_budget_factor
                                       * choice.candidates[choice.index].path_m
                                       / FORWARD_STEP_M)))
            s.progress_anchor, s.progress_step = pose[:2], s.steps
        return choice, None

    # -- bookkeeping -------------------------------------------------------------------------
    def _note_motion(self, pose: tuple[float, float, float]) -> None:
        s = self.state
        if s.last_pose is not None and s.last_forward > 0.05:
            moved = math.dist(pose[:2], s.last_pose[:2])
            if moved < 0.5 * s.last_forward:
                s.blocked_forwards += 1
                if s.blocked_forwards >= self.config.blocked_bumps:  # the map misses an
                    # obstacle ahead: add it
                    ahead = (s.last_pose[0] + 0.25 * math.cos(pose[2]),
                             s.last_pose[1] + 0.25 * math.sin(pose[2]))
                    self._blocked.append(ahead)
                    s.blocked_forwards = 0
            else:
                s.blocked_forwards = 0
        if s.progress_anchor is None or math.dist(pose[:2], s.progress_anchor) > \
                self.config.progress_radius_m:
            s.progress_anchor, s.progress_step = pose[:2], s.steps
        s.last_pose = pose

    def update_goal(self, view: MapView) -> None:
        """Note the best goal instance of the semantic map, if any, as the goal position."""
        s = self.state
        best = max((o for o in view.objects if o.label == self.goal), key=lambda o: o.score,
                   default=None)
        if best is not None:
            s.goal_detected = True
            s.goal_xy = (best.x, best.y)
            s.goal_first_step = s.goal_first_step or s.steps

    def approach_target(self, pose: tuple[float, float, float], view: MapView,
                         may_stop: bool) -> Action | None:
        """``approach: view-point``: the hypothesis to pursue as the goal target (or none:
        a goal target is dropped), or the STOP where the stop rule holds (or the turn on the
        spot to face the object first)."""
        s, a = self.state, self.approach
        assert a is not None
        d = a.step(pose, view.grid, view.sight, view.geometry, view.objects, s.steps,
                   s.progress_step, may_stop)
        if a.tracker.hypotheses and not s.goal_detected:
            s.goal_detected, s.goal_first_step = True, s.steps
        h = d.hypothesis
        if h is None:
            if s.target is not None and s.target.kind == "goal":
                s.target = None
            return None
        s.goal_xy = h.xy
        if d.stop:
            return Action(stop=True, phase="goal", reason=StopReason.AT_GOAL)
        if d.turn_rad:
            s.last_forward = 0.0
            if self._discrete:
                left = d.turn_rad > 0
                return Action(turn_rad=TURN_STEP if left else -TURN_STEP, phase="goal",
                              discrete=NavAction.TURN_LEFT if left else NavAction.TURN_RIGHT)
            return Action(turn_rad=float(np.clip(d.turn_rad, -TURN_STEP, TURN_STEP)),
                          phase="goal")
        start = h.pursuits[-1].start_step
        if s.target is None or s.target.kind != "goal" or s.target.since_step != start:
            s.target = _Target("goal", h.xy, start, self.config.goal_budget_steps)
        s.target.xy = h.xy  # the instance's centre as the map now has it
        return None

    def _target_done(self, pose: tuple[float, float, float], view: MapView) -> bool:
        """Reached, gone, or taking too long (then blacklisted)."""
        s, t = self.state, self.state.target
        assert t is not None
        reach = self.config.frontier_reached_m
        if math.dist(pose[:2], t.xy) < reach:
            return True
        if s.steps - t.since_step > t.budget or s.steps - s.progress_step > \
                self.config.stuck_steps:
            s.blacklist.append(t.xy)
            return True
        if t.kind == "frontier":
            mask = frontier_mask(view.grid)
            i, j = self._cell(view, t.xy)
            r = math.ceil(reach / view.resolution_m)
            patch = mask[max(i - r, 0):i + r + 1, max(j - r, 0):j + r + 1]
            return not bool(patch.any())
        return False

    # -- frontier selection ------------------------------------------------------------------
    def choose_frontier(self, pose: tuple[float, float, float], view: MapView
                        ) -> FrontierChoice | None:
        """Choose a frontier of ``view`` with the configured method (None: no candidate), and
        append the choice to :attr:`choices`."""
        c, s = self.config, self.state
        fronts = [f for f in view.get_frontiers() if math.isfinite(f.path_distance_m)
                  and all(math.dist(f.position, b) > c.blacklist_radius_m
                          for b in s.blacklist)]
        far = [f for f in fronts if f.path_distance_m >= c.d_frontier_m]
        cands = far or fronts
        if not cands:
            return None
        xy = np.array([f.position for f in cands], np.float64)
        dist = [f.path_distance_m for f in cands]
        method = METHODS.get(c.method)
        choosing = Choosing(xy, dist, view.objects, view.rooms, self.object_prior,
                            self.room_prior, self._rules, c.solver, c.d_object_m, c.d_room_m,
                            self.rng)
        t0 = time.perf_counter()
        sel = method.select(choosing)
        k, loss, rules = sel.index, sel.loss, sel.rules
        solve_ms = (time.perf_counter() - t0) * 1e3
        uniform_index = None
        uniform = getattr(method, "uniform_choice", None)
        if self.counterfactual and method.reads_prior and uniform is not None:
            uniform_index = int(uniform(choosing, sel.groundings))
        table = [Candidate(float(xy[i, 0]), float(xy[i, 1]), float(dist[i]), float(loss[i]),
                           {name: float(v[i]) for name, v in rules.items()})
                 for i in range(len(cands))]
        choice = FrontierChoice(s.steps, float(xy[k, 0]), float(xy[k, 1]), c.method, table, k,
                                float(loss[k]), dict(table[k].rules), solve_ms, uniform_index)
        self.choices.append(choice)
        return choice

    def _rules(self, use_obj: bool, use_room: bool) -> list[Rule]:
        """The method's rules with the configured weights (defaults: the paper's)."""
        c = self.config
        weights = {"object": c.object_weight, "room": c.room_weight,
                   "distance": c.distance_weight or None}
        out = []
        for r in rules_for(use_obj, use_room, c.hinge):
            w = weights.get(r.level)
            out.append(r if r.hard or w is None else dataclasses.replace(r, weight=w))
        return out

    # -- driving -----------------------------------------------------------------------------
    def _cell(self, view: MapView, xy: tuple[float, float]) -> tuple[int, int]:
        return view.geometry.cell(xy[0], xy[1])

    def _drive(self, pose: tuple[float, float, float], view: MapView,
               stop_at_goal: bool) -> Action | None:
        """The step towards the target; None when the approach finds no path to the pursued
        hypothesis's view points (it is dropped: decide again)."""
        s, c = self.state, self.config
        t = s.target
        assert t is not None
        phase = {"goal": "goal", "far_goal": "far_goal"}.get(t.kind, "explore")
        points = self.approach.points if self.approach is not None and stop_at_goal else None
        field_, window = self._distance_field(pose, view, t, stop_at_goal, points)
        here = value_at(field_, window, view.geometry, pose[:2])
        if points is not None:  # no path: inf even at the edge of the robot's inflation band
            edge = c.robot_radius_m + c.inflation_margin_m + view.resolution_m
            if not math.isfinite(value_at(field_, window, view.geometry, pose[:2], edge)):
                assert self.approach is not None
                self.approach.unreachable(s.steps)
                s.target = None
                return None
            stop_at_goal = False  # the approach has stopped already if the rule holds
        if stop_at_goal and value_at(field_, window, view.geometry, pose[:2], 0.0) <= 1e-9:
            return Action(stop=True, phase="goal", reason=StopReason.AT_GOAL)
        if stop_at_goal and s.steps - t.since_step > t.budget:
            return Action(stop=True, phase="goal", reason=StopReason.GOAL_UNREACHABLE)
        way = waypoint(field_, window, view.geometry, pose, c.lookahead_m)
        if way is None:  # no path: turn towards the target and try the straight line
            way = t.xy
        heading = math.atan2(way[1] - pose[1], way[0] - pose[0])
        err = math.remainder(heading - pose[2], math.tau)
        if abs(err) > math.radians(c.heading_tolerance_deg):
            s.last_forward = 0.0
            if self._discrete:  # a whole 30 degree turn towards the waypoint
                left = err > 0
                return Action(turn_rad=TURN_STEP if left else -TURN_STEP, phase=phase,
                              discrete=NavAction.TURN_LEFT if left else NavAction.TURN_RIGHT)
            return Action(turn_rad=float(np.clip(err, -TURN_STEP, TURN_STEP)), phase=phase)
        if self._discrete:  # within heading_tolerance_deg of the waypoint: a whole step
            s.last_forward = FORWARD_STEP_M
            return Action(forward_m=FORWARD_STEP_M, phase=phase,
                          discrete=NavAction.MOVE_FORWARD)
        remaining = here if math.isfinite(here) else math.dist(pose[:2], t.xy)
        fwd = float(min(FORWARD_STEP_M, max(remaining, 0.05)))
        if stop_at_goal:
            fwd = float(min(fwd, max(remaining, 0.05)))
        s.last_forward = fwd
        return Action(forward_m=fwd, turn_rad=float(err), phase=phase)

    def _distance_field(self, pose: tuple[float, float, float], view: MapView, t: _Target,
                        to_goal: bool, points: ViewPoints | None = None
                        ) -> tuple[npt.NDArray[np.float64], tuple[int, int]]:
        """Geodesic distance to the target over a window of the grid around the robot, the
        target and the known cells (cropping keeps fast marching cheap); to the sources of
        ``points`` when given (the view-point approach)."""
        grid, res = view.grid, view.resolution_m
        i0, j0, i1, j1 = field_window(grid, [self._cell(view, pose[:2]), self._cell(view, t.xy)],
                                      res)
        sub = grid[i0:i1, j0:j1]
        occupied = sub == OCCUPIED
        for bx, by in self._blocked:
            bi, bj = self._cell(view, (bx, by))
            bi, bj = bi - i0, bj - j0
            r = math.ceil(0.1 / res)
            occupied[max(bi - r, 0):bi + r + 1, max(bj - r, 0):bj + r + 1] = True
        ti, tj = self._cell(view, t.xy)
        radius = self.config.goal_stop_radius_m if to_goal else 0.2
        key: tuple[object, ...] = (i0, j0, i1, j1, ti, tj, radius, res)
        src = None
        if points is not None:
            src = np.zeros(sub.shape, bool)
            h, w = sub.shape
            pi, pj = np.nonzero(points.sources)
            pi, pj = pi + points.window[0] - i0, pj + points.window[1] - j0
            ok = (pi >= 0) & (pi < h) & (pj >= 0) & (pj < w)
            src[pi[ok], pj[ok]] = True
            key = (i0, j0, i1, j1, "view points", zlib.crc32(np.packbits(src).tobytes()), res)
        memo = self._field_memo
        if self.reuse_field and memo is not None and memo[0] == key and \
                np.array_equal(memo[1], occupied):
            self.field_reuses += 1
            return memo[2], (i0, j0)
        self.field_solves += 1
        free = ~inflate(occupied, self.config.robot_radius_m + self.config.inflation_margin_m,
                        res)
        if src is not None:
            field_ = geodesic_distance(free | src, src, res)
            if self.reuse_field:
                self._field_memo = (key, occupied, field_)
            return field_, (i0, j0)
        ii, jj = np.mgrid[i0:i1, j0:j1]
        near = np.hypot((ii - ti) * res, (jj - tj) * res) <= radius
        sources = near & free
        if not sources.any():  # the target lies in the inflation band: aim at the band's edge
            sources = near | (np.hypot((ii - ti) * res, (jj - tj) * res) <= radius + 0.3) & free
        field_ = geodesic_distance(free | sources, sources, res)
        if self.reuse_field:
            self._field_memo = (key, occupied, field_)
        return field_, (i0, j0)
