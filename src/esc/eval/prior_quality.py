"""How well a prior ranks real co-occurrence: ProcTHOR placement annotations as the truth.

``esc/reasoning/data/procthor-room-placement.json`` (allenai/procthor's placement annotations
at commit 53d5bd4, Apache-2.0; a copy of the project's ``shared/data`` file, source inside it)
gives, per AI2-THOR object type, a placement weight in kitchen, living room, bedroom and
bathroom (0 never, 1 sometimes, 2 often). Types with weight 0 everywhere are dropped (ProcTHOR
places them by other means: a sink inside a counter, a painting on a wall).

Rooms: for a goal, the backend scores the 9 rooms of the room prompt (normalised over all 9, as
the node publishes them); the pairs (goal, room) for the 4 annotated rooms are positives where
the weight is non-zero. We report the ROC-AUC over all pairs pooled (the issue's figure) and the
mean per-goal AUC (how well each goal's rooms are ranked; goals whose 4 rooms are all positive
or all negative are left out of it).

Two goal sets:
- **prompt**: the object prompt's categories that have an AI2-THOR counterpart
  (:data:`PROMPT_TO_PROCTHOR`; a category with several counterparts is positive in a room where
  any of them is), scored under the prompt's own names. This is the set we report.
- **selection**: every other annotated type, under its name split into words ("HousePlant" ->
  "house plant"). Phrasings are compared and chosen on this set only, so the reported figure
  is not the one the choice was made on.

Objects (no direct truth exists): a proxy — two types co-occur when some room has both with
weight 2 ("often"); AUC of the object-level score of (goal, candidate) against it.
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from esc.perception.prompts import ROOMS

# Prompt category -> AI2-THOR object types it stands for. Left out: cabinet (AI2-THOR's Cabinet
# is not in the file), clothes (AI2-THOR's Cloth is a cleaning rag), picture, tv_monitor and
# sink (weight 0 in every room), bathtub and fireplace (not annotated).
PROMPT_TO_PROCTHOR: dict[str, tuple[str, ...]] = {
    "chair": ("Chair",),
    "table": ("DiningTable", "CoffeeTable", "SideTable", "Desk"),
    "cushion": ("Pillow",),
    "sofa": ("Sofa",),
    "bed": ("Bed",),
    "chest_of_drawers": ("Dresser",),
    "plant": ("HousePlant",),
    "toilet": ("Toilet",),
    "stool": ("Stool",),
    "towel": ("Towel", "HandTowel"),
    "shower": ("ShowerHead", "ShowerCurtain"),
    "counter": ("CounterTop",),
    "gym_equipment": ("Dumbbell",),
    "seating": ("ArmChair", "Ottoman"),
}
# HM3D's six goal categories (the paper's HM3D table), and the rooms a person would call right.
HM3D_GOALS: dict[str, tuple[str, ...]] = {
    "chair": ("dining room", "living room", "office room", "kitchen"),
    "bed": ("bedroom",),
    "plant": ("living room", "lounge"),
    "toilet": ("bathroom",),
    "tv_monitor": ("living room", "lounge", "bedroom"),
    "sofa": ("living room", "lounge"),
}

Scorer = Callable[[str, Sequence[str], str], npt.NDArray[np.float64]]


def default_data_path() -> Path:
    """The ProcTHOR placement file shipped with the package."""
    return (Path(__file__).resolve().parents[1] / "reasoning" / "data"
            / "procthor-room-placement.json")


def words(type_name: str) -> str:
    """``HousePlant`` -> ``house plant``; ``TVStand`` -> ``tv stand``."""
    spaced = re.sub(r"(?<=[a-z])(?=[A-Z])|(?<=[A-Z])(?=[A-Z][a-z])", " ", type_name)
    return spaced.lower()


def roc_auc(scores: Sequence[float], labels: Sequence[bool]) -> float:
    """Mann–Whitney ROC-AUC (ties count a half); NaN without both classes.

    >>> roc_auc([0.9, 0.1, 0.5], [True, False, False])
    1.0
    >>> roc_auc([0.5, 0.5], [True, False])
    0.5
    """
    s = np.asarray(scores, np.float64)
    y = np.asarray(labels, bool)
    pos, neg = s[y], s[~y]
    if not pos.size or not neg.size:
        return float("nan")
    greater = (pos[:, None] > neg[None, :]).sum()
    ties = (pos[:, None] == neg[None, :]).sum()
    return float((greater + 0.5 * ties) / (pos.size * neg.size))


@dataclass
class PriorQuality:
    """Rank quality of one backend on one goal set."""

    room_auc: float
    room_auc_per_goal: float
    object_auc: float
    goals: int


def load_weights(path: Path | None = None) -> tuple[list[str], dict[str, dict[str, int]]]:
    """Room types and the non-empty weights per object type."""
    data = json.loads((path or default_data_path()).read_text())
    weights = {k: v for k, v in data["weights"].items() if any(v.values())}
    return list(data["room_types"]), weights


def goal_sets(weights: dict[str, dict[str, int]]
              ) -> dict[str, list[tuple[str, tuple[str, ...]]]]:
    """``prompt`` and ``selection`` goal sets: (goal text, AI2-THOR types)."""
    used = {t for ts in PROMPT_TO_PROCTHOR.values() for t in ts}
    prompt = [(g, tuple(t for t in ts if t in weights)) for g, ts in PROMPT_TO_PROCTHOR.items()]
    prompt = [(g, ts) for g, ts in prompt if ts]
    selection: list[tuple[str, tuple[str, ...]]] = [
        (words(t), (t,)) for t in sorted(weights) if t not in used]
    return {"prompt": prompt, "selection": selection}


def evaluate(score: Scorer, goals: list[tuple[str, tuple[str, ...]]], room_types: list[str],
             weights: dict[str, dict[str, int]]) -> PriorQuality:
    """Room and object rank quality of ``score`` on ``goals``."""
    pooled_s: list[float] = []
    pooled_y: list[bool] = []
    per_goal: list[float] = []
    for goal, types in goals:
        s = score(goal, list(ROOMS), "room")
        s4 = [float(s[ROOMS.index(r)]) for r in room_types]
        y4 = [max(weights[t][r] for t in types) > 0 for r in room_types]
        pooled_s += s4
        pooled_y += y4
        if 0 < sum(y4) < len(y4):
            per_goal.append(roc_auc(s4, y4))
    obj_s: list[float] = []
    obj_y: list[bool] = []
    for goal, types in goals:
        others = [(g, ts) for g, ts in goals if g != goal]
        s = score(goal, [g for g, _ in others], "object")
        for (_, ts), v in zip(others, s, strict=True):
            often = any(max(weights[t][r] for t in types) == 2
                        and max(weights[u][r] for u in ts) == 2 for r in room_types)
            obj_s.append(float(v))
            obj_y.append(often)
    return PriorQuality(roc_auc(pooled_s, pooled_y), float(np.mean(per_goal)),
                        roc_auc(obj_s, obj_y), len(goals))


def hm3d_top1(score: Scorer) -> dict[str, tuple[str, bool]]:
    """Top-scored room for each HM3D goal, and whether it is one a person would call right
    (``"tie"``, never right, when several rooms share the top score)."""
    out = {}
    for goal, right in HM3D_GOALS.items():
        s = np.asarray(score(goal, list(ROOMS), "room"))
        if int((s == s.max()).sum()) > 1:
            out[goal] = ("tie", False)
            continue
        best = ROOMS[int(np.argmax(s))]
        out[goal] = (best, best in right)
    return out
