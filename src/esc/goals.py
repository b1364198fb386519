"""The one goal rule of the graph: what a valid goal is, and when a goal starts a new search.

Every node that takes ``/esc/goal`` (perception, mapping, reasoning, planner), the
``find_object`` action and the evaluators call :func:`parse_goal` and :class:`GoalState`, so
they cannot disagree about a goal.

* A goal is a phrase with at least one letter, at most :data:`MAX_GOAL_CHARS` characters after
  normalising (lower case, white space collapsed; underscores stay: ``tv_monitor``), and no
  control characters. ``"123"``, ``""`` and ``"  "`` are refused.
* A goal is **new** when it differs from the running one, or when the running search has
  ended (the robot stopped, or the action was cancelled). Re-sending the running goal while
  its search goes on changes nothing, in any node.

>>> s = GoalState()
>>> s.offer("Toilet").new, s.offer(" toilet ").new
(True, False)
>>> s.end(); s.offer("toilet").new
True
"""

from __future__ import annotations

import re
from dataclasses import dataclass

MAX_GOAL_CHARS = 100


class GoalError(ValueError):
    """A goal that no node accepts; the message says why."""


def normalise_goal(raw: str) -> str:
    """Lower case, stripped, white space collapsed (underscores stay)."""
    return " ".join(raw.strip().lower().split())


def parse_goal(raw: str) -> str:
    """The normalised goal.

    :raises GoalError: for an empty goal, one without letters, one longer than
        :data:`MAX_GOAL_CHARS` or one with control characters.
    """
    if any(not ch.isprintable() and not ch.isspace() for ch in raw):
        raise GoalError(f"goal {raw[:40]!r} has control characters")
    goal = normalise_goal(raw)
    if not goal:
        raise GoalError("empty goal")
    if len(goal) > MAX_GOAL_CHARS:
        raise GoalError(f"goal of {len(goal)} characters (at most {MAX_GOAL_CHARS})")
    if not re.search(r"[^\W\d_]", goal):
        raise GoalError(f"goal {raw[:40]!r} has no letters")
    return goal


@dataclass(frozen=True)
class GoalUpdate:
    """The outcome of offering a goal: the normalised goal and whether a new search starts."""

    goal: str
    new: bool


class GoalState:
    """The running goal of one node and whether its search has ended."""

    def __init__(self) -> None:
        self.goal = ""
        self.ended = False

    def offer(self, raw: str) -> GoalUpdate:
        """Take a goal message.

        :return: the normalised goal and ``new``: true when it starts a new search (it
            differs from the running goal, or the running search has ended).
        :raises GoalError: for a goal :func:`parse_goal` refuses; the state is unchanged.
        """
        goal = parse_goal(raw)
        new = goal != self.goal or self.ended
        if new:
            self.goal, self.ended = goal, False
        return GoalUpdate(goal, new)

    def end(self) -> None:
        """The running search is over (STOP, give-up or cancel): the same goal may restart."""
        self.ended = True

    @property
    def running(self) -> bool:
        """True while a goal is set and its search has not ended."""
        return bool(self.goal) and not self.ended
