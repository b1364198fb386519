"""ESC chooses where to go, another navigation stack drives (``drive: goal_pose``).

A robot that runs Nav2 wants ESC's frontier choices as goal poses, not velocity commands.
:class:`GoalPoseDriver` wraps the same :class:`~esc.planner.policy.Agent` (same frontier
selection, same goal detection, same budgets) and replaces its low-level driving by a target
pose for the other stack:

1. **look around**: three in-place goals, each a third of a turn further (the other stack
   turns on the spot); each is reached when the heading is within ``YAW_REACHED`` of it, or
   dropped after ``LOOK_TIMEOUT_STEPS`` steps;
2. **explore**: the agent's frontier, as a pose at the frontier facing away from the robot;
   the agent re-plans when it is reached, gone, or timed out;
3. **goal**: once the semantic map holds the goal, the approach pose. ``approach:
   view-point`` (:mod:`esc.planner.approach`): the view point of the pursued hypothesis
   nearest the robot, facing the object's extent; STOP where the stop rule holds; a
   hypothesis whose approach pose the stack cannot reach is dropped and the search goes on.
   ``paper-v1``: the free cell within ``goal_stop_radius_m`` of the goal closest to the robot,
   facing the goal; STOP once the robot is within ``goal_stop_radius_m`` of the goal (or the
   approach times out, or the stack cannot reach it).

Frames: ``map``, metres and radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from esc.mapping.grid import FREE
from esc.planner.approach import PursuitEnd
from esc.planner.outcome import StopReason
from esc.planner.policy import Action, Agent, FrontierChoice, MapView

LOOK_AROUND_GOALS = 3
YAW_REACHED = math.radians(20.0)  # rad: an in-place goal is reached within this heading error
LOOK_TIMEOUT_STEPS = 40  # steps before an in-place goal the other stack does not reach is dropped


@dataclass(frozen=True)
class NavStep:
    """One step of the goal-pose mode.

    :param target: the pose ``(x, y, yaw)`` in ``map`` the other stack should drive to now.
    :param new_target: true when ``target`` differs from the previous step's (publish it).
    :param stop: true when the search is over (``reason`` says why).
    :param choice: the frontier chosen at this step, if any.
    """

    target: tuple[float, float, float] | None
    new_target: bool
    stop: bool = False
    reason: str = ""
    phase: str = ""
    choice: FrontierChoice | None = None


class GoalPoseDriver:
    """The agent's decisions as goal poses for another navigation stack.

    :param agent: the search (its config gives ``goal_stop_radius_m`` and ``max_steps``).
    :param stack_reports_arrival: the other stack says when a target is reached
        (NavigateToPose's result: :meth:`reached`, :meth:`unreachable`); an in-place heading
        is then not dropped by its own heading check, only by the result or its timeout.
    """

    def __init__(self, agent: Agent, stack_reports_arrival: bool = False) -> None:
        self.agent = agent
        self.stack_reports_arrival = stack_reports_arrival
        self._look: list[float] | None = None  # remaining in-place headings
        self._look_since = 0
        self._target: tuple[float, float, float] | None = None
        self._give_up = False  # the other stack cannot reach the goal's approach pose
        # view-point approach: (pursuit, pose) of the approach pose sent for it
        self._approach_pose: tuple[tuple[int | None, int], tuple[float, float, float]] | None \
            = None

    def _emit(self, target: tuple[float, float, float], phase: str,
              choice: FrontierChoice | None = None) -> NavStep:
        new = self._target is None or any(abs(a - b) > 1e-6 for a, b in zip(
            target, self._target, strict=True))
        self._target = target
        return NavStep(target, new, phase=phase, choice=choice)

    def step(self, pose: tuple[float, float, float], view: MapView,
             far_goal_bearing: float | None = None) -> NavStep:
        """The target for this step, or STOP."""
        a, s, c = self.agent, self.agent.state, self.agent.config
        s.steps += 1
        if s.progress_anchor is None or math.dist(pose[:2], s.progress_anchor) > 1.0:
            s.progress_anchor, s.progress_step = pose[:2], s.steps
        if s.steps > c.max_steps:
            return NavStep(None, False, True, StopReason.STEP_BUDGET, "done")
        if self._look is None:
            self._look = [math.remainder(pose[2] + k * math.tau / LOOK_AROUND_GOALS, math.tau)
                          for k in range(1, LOOK_AROUND_GOALS + 1)]
            self._look_since = s.steps
        if self._look:
            if a.approach is None:
                a.update_goal(view)
            else:
                a.approach_target(pose, view, may_stop=False)
            if s.goal_xy is None:
                err = abs(math.remainder(self._look[0] - pose[2], math.tau))
                reached = err < YAW_REACHED and not self.stack_reports_arrival
                if reached or s.steps - self._look_since > LOOK_TIMEOUT_STEPS:
                    self._look.pop(0)
                    self._look_since = s.steps
                if self._look:
                    return self._emit((pose[0], pose[1], self._look[0]), "look_around")
            else:
                self._look = []
        choice, stop = a.decide(pose, view, far_goal_bearing)
        if stop is not None and not stop.stop and a.approach is not None:
            # At a view point, the stop rule asks to face the object first: the other stack
            # brought the robot there on an approach pose that faces it, so STOP (an in-place
            # goal per step would replace the stack's goal every step and never be reached).
            a.approach.tracker.end(PursuitEnd.REACHED, s.steps)
            return NavStep(None, False, True, StopReason.AT_GOAL, "goal")
        if stop is not None:
            return NavStep(None, False, True, stop.reason, stop.phase)
        t = s.target
        assert t is not None
        if t.kind == "goal" and a.approach is not None:
            # decide() has stopped already where the stop rule holds. The approach pose stays
            # while it is a view point of the same pursuit: a pose recomputed from each step's
            # robot position would replace the other stack's goal every step.
            key = (a.approach.tracker.active.key if a.approach.tracker.active else None,
                   t.since_step)
            kept = self._approach_pose
            if kept is not None and kept[0] == key and a.approach.points is not None and \
                    a.approach.points.is_source(view.geometry.cell(kept[1][0], kept[1][1])):
                return self._emit(kept[1], "goal")
            target = a.approach.approach_pose(view.geometry, pose[:2])
            if target is None:
                target = (t.xy[0], t.xy[1], math.atan2(t.xy[1] - pose[1], t.xy[0] - pose[0]))
            self._approach_pose = (key, target)
            return self._emit(target, "goal")
        if t.kind == "goal":
            if math.dist(pose[:2], t.xy) <= c.goal_stop_radius_m:
                return NavStep(None, False, True, StopReason.AT_GOAL, "goal")
            if s.steps - t.since_step > t.budget or self._give_up:
                return NavStep(None, False, True, StopReason.GOAL_UNREACHABLE,
                               "goal")
            x, y = approach_point(view, t.xy, pose[:2], c.goal_stop_radius_m)
            return self._emit((x, y, math.atan2(t.xy[1] - y, t.xy[0] - x)), "goal")
        if self._target is not None and math.dist(self._target[:2], t.xy) < 1e-6:
            yaw = self._target[2]  # the same target keeps its heading
        else:
            yaw = math.atan2(t.xy[1] - pose[1], t.xy[0] - pose[0])
        phase = "far_goal" if t.kind == "far_goal" else "explore"
        return self._emit((t.xy[0], t.xy[1], yaw), phase, choice)

    def reached(self) -> None:
        """The other stack reports the current target reached (NavigateToPose succeeded).

        An in-place heading is done; a frontier or far-goal target is done, and the next step
        chooses anew (the pose may still be outside ``frontier_reached_m``, where the agent
        alone would have kept the target). The goal's approach pose needs nothing: the next
        step stops when the robot is within ``goal_stop_radius_m``.
        """
        s = self.agent.state
        if self._look:
            self._look.pop(0)
            self._look_since = s.steps
        elif s.target is not None and s.target.kind != "goal":
            s.target = None
        self._target = None  # the next target is sent, even when it is the same pose

    def unreachable(self) -> str:
        """The other stack could not reach the current target (NavigateToPose aborted).

        An in-place heading is dropped; a frontier or far-goal target is blacklisted (the
        agent's own rule for a target that took too long) and the next step chooses another.
        An approach pose the stack cannot reach ends the search near the goal.

        :return: what was done, for the status line.
        """
        s = self.agent.state
        self._target = None
        if self._look:
            self._look.pop(0)
            self._look_since = s.steps
            return "the in-place turn is skipped"
        t = s.target
        if t is None:
            return "no target was active"
        if t.kind == "goal" and self.agent.approach is not None:
            self.agent.approach.unreachable(s.steps)
            s.target = None
            return "the goal's view point is unreachable: that hypothesis is dropped"
        if t.kind == "goal":
            self._give_up = True
            return "the goal's approach pose is unreachable: the search ends near it"
        s.blacklist.append(t.xy)
        s.target = None
        return f"frontier ({t.xy[0]:.2f}, {t.xy[1]:.2f}) marked unreachable"

    def as_action(self, nav: NavStep) -> Action:
        """The step as the policy's :class:`Action` (for feedback and results)."""
        return Action(stop=nav.stop, phase=nav.phase, reason=nav.reason, choice=nav.choice)


def approach_point(view: MapView, goal_xy: tuple[float, float], robot_xy: tuple[float, float],
                   radius_m: float) -> tuple[float, float]:
    """The centre of the free cell within ``radius_m`` of ``goal_xy`` closest to ``robot_xy``
    (``goal_xy`` itself when no such cell is known)."""
    res = view.resolution_m
    rows, cols = view.grid.shape
    gi, gj = view.geometry.cell(goal_xy[0], goal_xy[1])
    r = math.ceil(radius_m / res)
    i0, i1 = max(gi - r, 0), min(gi + r + 1, rows)
    j0, j1 = max(gj - r, 0), min(gj + r + 1, cols)
    if i0 >= i1 or j0 >= j1:
        return goal_xy
    ii, jj = np.mgrid[i0:i1, j0:j1]
    xs, ys = view.geometry.centres(ii, jj)
    ok = (view.grid[i0:i1, j0:j1] == FREE) & (np.hypot(xs - goal_xy[0], ys - goal_xy[1])
                                              <= radius_m * 0.8)
    if not ok.any():
        return goal_xy
    d = np.where(ok, np.hypot(xs - robot_xy[0], ys - robot_xy[1]), np.inf)
    k = np.unravel_index(int(np.argmin(d)), d.shape)
    return float(xs[k]), float(ys[k])
