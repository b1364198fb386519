"""The paper's error split of failed episodes (section 4.3, table 4).

- **detection**: the goal appeared in view but the agent did not correctly detect it, or the
  goal never appeared but the agent thought it detected one;
- **planning**: the agent correctly detected the goal but failed, or it never detected the
  goal and was stuck (within 1 m for 400 steps);
- **exploration**: any other failure: the agent never saw the goal, was not stuck and made no
  false detection.

"Correctly detected": the position the agent took for the goal lies within
:data:`CORRECT_DETECTION_M` of the footprint of a true goal instance.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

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
