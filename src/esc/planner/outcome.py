"""Why a search ended: the one vocabulary of the planner's STOP, the episode records and the
``find_object`` action's result (its ``reason`` string carries the value)."""

from __future__ import annotations

from enum import StrEnum


class StopReason(StrEnum):
    """The reason of a STOP (or of an episode that ended without one). A ``StrEnum``: each
    member is its string, so it goes into messages, JSON records and f-strings as is."""

    AT_GOAL = "at the goal"
    """Within ``goal_stop_radius_m`` of the goal instance in the semantic map."""
    GOAL_UNREACHABLE = "goal not reachable; stopping near it"
    """The goal is mapped but no approach cell is reachable; stopped as near as it got."""
    NO_FRONTIER = "no reachable frontier left"
    """Nothing left to explore and no goal found."""
    STEP_BUDGET = "step budget"
    """``max_steps`` spent (the planner's own budget, or the simulator ended the episode)."""
    CANCELLED = "cancelled"
    """The ``find_object`` goal was cancelled by its client."""
    NAVIGATION_CANCELED = "navigation canceled by another client"
    """``drive: navigate_to_pose``: another client took over the navigation server."""
