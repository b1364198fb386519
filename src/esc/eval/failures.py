"""The paper's error split of failed episodes (section 4.3, table 4).

- **detection**: the goal appeared in view but the agent did not correctly detect it, or the
  goal never appeared but the agent thought it detected one;
- **planning**: the agent correctly detected the goal but failed, or it never detected the
  goal and was stuck (within 1 m for 400 steps);
- **exploration**: any other failure: the agent never saw the goal, was not stuck and made no
  false detection.

"Correctly detected": the position the agent took for the goal lies within
:data:`CORRECT_DETECTION_M` of the footprint of a true goal instance. The same test says
whether a goal hypothesis was a true goal instance (:func:`hypothesis_records`).

Planning failures are split by what ended them (:func:`planning_cause`), from the record's
``end_reason`` and, with the view-point approach, its ``hypotheses``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from esc.planner.approach import HypothesisTracker, PursuitEnd
from esc.planner.outcome import StopReason
from esc.sim.house import House

CORRECT_DETECTION_M = 1.0


def distance_to_goal_objects(house: House, goal: str, xy: tuple[float, float]) -> float:
    """Horizontal distance (m) from ``xy`` to the nearest footprint of a ``goal`` object."""
    best = math.inf
    for o in house.objects:
        if o.category != goal:
            continue
        (x0, y0, _), (x1, y1, _) = o.bounds
        dx = max(x0 - xy[0], 0.0, xy[0] - x1)
        dy = max(y0 - xy[1], 0.0, xy[1] - y1)
        best = min(best, math.hypot(dx, dy))
    return best


def classify(record: Mapping[str, Any], house: House) -> str:
    """``none`` (success), ``detection``, ``planning`` or ``exploration``."""
    if record["success"]:
        return "none"
    target = record.get("goal_target_xy")
    detected = bool(record.get("goal_detected")) and target is not None
    correct = target is not None and detected and distance_to_goal_objects(
        house, record["goal"], (float(target[0]), float(target[1]))) <= CORRECT_DETECTION_M
    seen = bool(record["goal_ever_in_view"])
    if (seen and not correct) or (not seen and detected):
        return "detection"
    if correct or (not detected and record["stuck"]):
        return "planning"
    return "exploration"


def hypothesis_records(tracker: HypothesisTracker, house: House, goal: str
                       ) -> list[dict[str, Any]]:
    """The tracker's hypotheses for an episode record, each marked ``true_goal`` when its
    position lies within :data:`CORRECT_DETECTION_M` of a true goal instance's footprint
    (evaluation only: the simulator's ground truth)."""
    for h in tracker.hypotheses.values():
        h.true_goal = distance_to_goal_objects(house, goal, h.xy) <= CORRECT_DETECTION_M
    return tracker.records()


def planning_cause(record: Mapping[str, Any]) -> str:
    """What ended a planning failure (the split of table 4's planning column):

    - ``stopped outside success``: STOP by the agent's own rule, at the goal as it mapped it;
    - ``goal not reachable; stopped near it``: paper-v1's STOP once its approach budget ran
      out;
    - ``true goal dropped: <how>``: the view-point approach gave up on every true goal
      hypothesis it had (no reachable view point, budget, no progress);
    - ``steps ran out during the approach``; ``steps ran out``; ``stuck``; else the end reason.
    """
    reason = record["end_reason"]
    if reason == StopReason.AT_GOAL:
        return "stopped outside success"
    if reason == StopReason.GOAL_UNREACHABLE:
        return "goal not reachable; stopped near it"
    true = [h for h in record.get("hypotheses") or [] if h.get("true_goal")]
    if true and all(h["closed"] and h["closed"] != PursuitEnd.REACHED for h in true):
        return f"true goal dropped: {true[-1]['closed']}"
    if any(p["end"] == PursuitEnd.UNFINISHED for h in true for p in h["pursuits"]):
        return "steps ran out during the approach"
    if record.get("stuck"):
        return "stuck"
    if reason == StopReason.STEP_BUDGET:
        return "steps ran out"
    return str(reason)
