"""One search at a time, as planner_node runs it (ROS-free).

A :class:`Search` holds what lives from one policy step to the next for the running goal: the
:class:`~esc.planner.policy.Agent` (made once the goal's prior tables are here), in
``drive: goal_pose`` or ``navigate_to_pose`` the :class:`~esc.planner.goalpose.GoalPoseDriver`
around it, the last action and the path driven so far. Each step gives an :class:`Outcome`:
what the node must publish, say and do, in that order (:meth:`Outcome` fields), so that the
node only carries it out and every decision here is testable on literal maps.

Live maps lag the robot: "no reachable frontier left" ends a live search only once it holds
on ``NO_FRONTIER_MAPS`` different maps (:meth:`esc.planner.inputs.PlannerInputs.
unconfirmed_no_frontier`); lockstep decides on the first, as the benchmark's agent does.

Frames: poses and targets in ``map``, metres and radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from esc.planner.config import STACK_DRIVES, PlannerConfig
from esc.planner.goalpose import GoalPoseDriver, NavStep
from esc.planner.inputs import NO_FRONTIER_MAPS, PlannerInputs
from esc.planner.outcome import StopReason
from esc.planner.policy import (
    FIRST_EXPLORE_STEP,
    Action,
    Agent,
    FrontierChoice,
    MapView,
    make_agent,
)
from esc.planner.priors import PriorTables

Pose = tuple[float, float, float]
NAV2_RESULTS = ("succeeded", "aborted", "canceled")  # NavigateToPose's outcomes of a target
MAX_ERROR_CHARS = 200  # of a policy exception's text in the stop reason


@dataclass(frozen=True)
class Line:
    """A status line for the node to say: ``level`` ``ok``, ``warn`` or ``error``."""

    level: str
    text: str
    phase: str | None = None


@dataclass
class Outcome:
    """What one step asks of the node, carried out in this order.

    :param choice: a newly chosen frontier: publish it (``/esc/frontier`` and the scored
        frontiers; in the goal-pose modes without the pose, which then carries targets).
    :param lines: status lines, in order.
    :param drop: a drop counter to raise (``policy_failed``), or None.
    :param hold: stand still this step (a stop not yet confirmed, in ``cmd_vel`` mode).
    :param finish: the search is over; this action's reason says why.
    :param command: the motion to send (``cmd_vel`` or one discrete action).
    :param target: a new pose ``(x m, y m, yaw rad)`` in ``map`` for the other stack.
    :param phase: the target's phase (``look_around``, ``explore``, ``goal``, ...).
    """

    choice: FrontierChoice | None = None
    lines: list[Line] = field(default_factory=list)
    drop: str | None = None
    hold: bool = False
    finish: Action | None = None
    command: Action | None = None
    target: Pose | None = None
    phase: str = ""


@dataclass(frozen=True)
class Progress:
    """Where the search stands, for the find_object action's feedback and result.

    :param phase: the last action's phase (``starting`` before the first).
    :param path_length_m: path driven so far (m).
    :param steps: policy steps so far.
    :param target_xy: the current target in the map frame (m), None without one.
    :param distance_remaining_m: Nav2's distance remaining (m), NaN when Nav2 does not drive.
    :param goal_xy: where the goal was detected in the map frame (m), None before.
    """

    phase: str
    path_length_m: float
    steps: int
    target_xy: tuple[float, float] | None
    distance_remaining_m: float
    goal_xy: tuple[float, float] | None


class Search:
    """The running search of planner_node.

    :param config: the planner's settings (``method``, ``drive``, the policy's thresholds).
    :param inputs: the node's input bookkeeping (for the live stop confirmation and the
        restart of its per-search state).
    """

    def __init__(self, config: PlannerConfig, inputs: PlannerInputs) -> None:
        self.config = config
        self.inputs = inputs
        self.agent: Agent | None = None
        self.driver: GoalPoseDriver | None = None
        self.last_action: Action | None = None
        self.path_length_m = 0.0
        self._last_xy: tuple[float, float] | None = None  # goal-pose modes: the last pose
        self._said: tuple[int | None, set[int]] = (None, set())  # pursued, closed: said

    # -- lifetime ----------------------------------------------------------------------------
    def new_goal(self) -> None:
        """A new search (a new goal, or the same one sent again after it ended)."""
        self.path_length_m, self.last_action, self._last_xy = 0.0, None, None
        self.restart()

    def restart(self) -> None:
        """A fresh agent at the next step, for the same goal (a pose jump, stamps that went
        back); the path so far stays."""
        self.agent, self.driver = None, None
        self._said = (None, set())
        self.inputs.restart_search()

    def forget(self) -> None:
        """The node is cleaned up: nothing of the search stays."""
        self.agent = self.driver = self.last_action = None

    def start(self, goal: str, priors: PriorTables, pose: Pose) -> str | None:
        """Make the agent for ``goal`` at ``pose`` once the tables its method reads are here;
        returns the line to say while they are not (None: the agent is ready)."""
        if self.agent is not None:
            return None
        if priors.missing(goal, self.config.method):
            return f"waiting for the prior tables of {goal!r}"
        self.agent = make_agent(self.config, goal, *priors.scores(goal), pose)
        if self.config.drive in STACK_DRIVES:
            self.driver = GoalPoseDriver(
                self.agent, stack_reports_arrival=self.config.drive == "navigate_to_pose")
        return None

    # -- one step ------------------------------------------------------------------------------
    def step(self, pose: Pose, view: MapView, bearing: float | None, stamp: int,
             nav_result: tuple[str, str] | None = None) -> Outcome:
        """One policy step on ``view`` with the robot at ``pose`` (after :meth:`start`).

        :param bearing: a far goal's bearing (rad, in ``map``) from this step's detections.
        :param stamp: the maps' stamp (ns), for the live stop confirmation.
        :param nav_result: NavigateToPose's result for the current target, if one came:
            ``(kind, detail)`` with ``kind`` in :data:`NAV2_RESULTS`.
        :returns: what to do. A policy that raises ends the search with the reason (the
            evaluation then ends the episode), not a robot that holds still forever.
        """
        try:
            if self.driver is not None:
                return self._nav_step(pose, view, bearing, stamp, nav_result)
            return self._cmd_step(pose, view, bearing, stamp)
        except Exception as exc:  # a bug in the policy: end the search, saying why
            reason = f"policy failed: {type(exc).__name__}: {str(exc)[:MAX_ERROR_CHARS]}"
            return Outcome(lines=[Line("error", f"{reason}; the search ends")],
                           drop="policy_failed", finish=Action(stop=True, reason=reason))

    def _cmd_step(self, pose: Pose, view: MapView, bearing: float | None,
                  stamp: int) -> Outcome:
        assert self.agent is not None, "start() first"
        action = self.agent.step(pose, view, bearing)
        self.last_action = action
        out = self._chosen(Outcome(), action.choice)
        self._hypotheses(out)
        if action.stop and self._unconfirmed(action.reason, stamp, out):
            out.hold = True
            return out
        if action.stop:
            out.finish = action
            return out
        self.path_length_m += abs(action.forward_m)
        out.command = action
        if self.agent.state.steps == FIRST_EXPLORE_STEP:
            out.lines.append(Line("ok", "look-around done: exploring", "explore"))
        return out

    def _nav_step(self, pose: Pose, view: MapView, bearing: float | None, stamp: int,
                  nav_result: tuple[str, str] | None) -> Outcome:
        assert self.driver is not None
        out = Outcome()
        if nav_result is not None and self._nav2_result(*nav_result, out):
            return out
        nav: NavStep = self.driver.step(pose, view, bearing)
        action = self.driver.as_action(nav)
        self.last_action = action
        self._chosen(out, nav.choice)
        self._hypotheses(out)
        if nav.stop and self._unconfirmed(action.reason, stamp, out):
            return out
        if nav.stop:
            out.finish = action
            return out
        if nav.new_target and nav.target is not None:
            x, y, yaw = nav.target
            out.target, out.phase = nav.target, nav.phase
            where = ("NavigateToPose" if self.config.drive == "navigate_to_pose"
                     else "the navigation stack")
            out.lines.append(Line("ok", f"goal pose ({x:.2f}, {y:.2f}, "
                                        f"{math.degrees(yaw):.0f} deg) for {where} "
                                        f"[{nav.phase}]", nav.phase))
        if self._last_xy is not None:
            self.path_length_m += math.dist(pose[:2], self._last_xy)
        self._last_xy = pose[:2]
        return out

    def _nav2_result(self, kind: str, detail: str, out: Outcome) -> bool:
        """Act on NavigateToPose's result for the current target; True when it ended the
        search (another client canceled the goal)."""
        assert self.driver is not None
        if kind == "succeeded":
            self.driver.reached()
            out.lines.append(Line("ok", f"NavigateToPose succeeded{detail}: the next decision"))
        elif kind == "aborted":
            what = self.driver.unreachable()
            out.lines.append(Line("warn", f"NavigateToPose aborted{detail}: {what}"))
        elif kind == "canceled":
            out.lines.append(Line("warn", f"NavigateToPose canceled by another client{detail}:"
                                          " the search ends"))
            out.finish = Action(stop=True, phase="done",
                                reason=StopReason.NAVIGATION_CANCELED)
            return True
        return False

    def _chosen(self, out: Outcome, choice: FrontierChoice | None) -> Outcome:
        """``out`` with this step's frontier choice (if any) and its status line."""
        out.choice = choice
        if choice is not None:
            out.lines.append(Line("ok", f"frontier ({choice.x:.2f}, {choice.y:.2f}) of "
                                        f"{len(choice.candidates)} (loss {choice.loss:.3f})",
                                  "explore"))
        return out

    def _hypotheses(self, out: Outcome) -> None:
        """Status lines for the view-point approach: a hypothesis newly pursued, or closed."""
        approach = self.agent.approach if self.agent is not None else None
        if approach is None:
            return
        said_active, said_closed = self._said
        t = approach.tracker
        for h in t.hypotheses.values():
            if h.closed and h.key not in said_closed:
                said_closed.add(h.key)
                if h.closed != "reached":
                    out.lines.append(Line("warn", f"{h.label} #{h.key} at ({h.xy[0]:.2f}, "
                                                  f"{h.xy[1]:.2f}) dropped: {h.closed}; the "
                                                  "search goes on", "goal"))
        a = t.active
        if a is not None and a.key != said_active:
            out.lines.append(Line("ok", f"pursuing {a.label} #{a.key} (score {a.score:.2f}) "
                                        f"at ({a.xy[0]:.2f}, {a.xy[1]:.2f})", "goal"))
        self._said = (a.key if a is not None else None, said_closed)

    def _unconfirmed(self, reason: str, stamp: int, out: Outcome) -> bool:
        """A live "no frontier" stop not yet seen on enough maps: said, and not carried out."""
        if not self.inputs.unconfirmed_no_frontier(reason, stamp):
            return False
        out.lines.append(Line("warn", f"{StopReason.NO_FRONTIER} on this map; holding still "
                                      f"until {NO_FRONTIER_MAPS} maps agree", "explore"))
        return True

    # -- reporting -----------------------------------------------------------------------------
    def progress(self, distance_remaining_m: float = math.nan) -> Progress:
        """Where the search stands (``distance_remaining_m``: Nav2's, NaN without Nav2)."""
        state = self.agent.state if self.agent is not None else None
        target = state.target if state is not None else None
        return Progress(self.last_action.phase if self.last_action else "starting",
                        self.path_length_m, state.steps if state is not None else 0,
                        target.xy if target is not None else None, distance_remaining_m,
                        state.goal_xy if state is not None else None)
