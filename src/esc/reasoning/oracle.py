"""Oracle priors: what a perfect commonsense model of *the simulated houses* would say.

Bounds and diagnostics, never defaults; on a robot they have nothing to say.

``oracle`` (the upper-bound row, ``esc@oracle``) reads a table measured on generated houses
that no split uses (:mod:`esc.sim.cooccurrence`, written by ``esc oracle estimate``): for each
goal and label the calibrated score ``c = p / (p + p0)``, where ``p`` is how often the goal
really stands within d_o of the object (or in the room) and ``p0`` the same for a random
navigable point (or room). 0.5 is the rules' neutral value, "this label says nothing", so the
table pushes and pulls exactly as far as the houses justify. A label the table does not know
scores 0.5. The table is ``src/esc/reasoning/data/oracle-home-v1.json`` by default (``model``
names another).

``oracle-weights`` (a diagnostic row; it was ``oracle`` up to the home profile) turns the
catalogue's placement weights 0, 1, 2 (``esc/sim/data/placement.yaml``) into scores:

* room score of (goal, room) = the goal's weight in that room type / 2;
* object score of (goal, other) = over room types, the best ``min(weight_goal, weight_other)``
  / 2: the two are found together where both are likely.

It ignores how close two objects stand and puts 0.5 where the rules read "no information", so
it is not a bound for these rules (issue 20: only 177 of its 441 object entries fall on the
calibrated table's side of 0.5).

``oracle-soft`` is ``oracle-weights`` with its certainty taken away: every score ``s`` becomes
``0.1 + 0.8 s`` (0, 0.5 and 1 become 0.1, 0.5 and 0.9), the same ranking without the scores of
exactly 0 and 1 that put a rule at full strength. A diagnostic row, fixed before it was run.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from esc.reasoning.backend import PRIORS, PriorError, check_kind

if TYPE_CHECKING:
    from esc.reasoning.config import ReasoningConfig
    from esc.sim.catalog import Catalog


@lru_cache(maxsize=1)
def _catalog() -> Catalog:
    from esc.sim.catalog import load_catalog

    return load_catalog()


def oracle_scores(goal: str, candidates: Sequence[str], kind: str,
                  catalog: Catalog | None = None) -> npt.NDArray[np.float64]:
    """The catalog's placement weights as IsCooccur(goal, candidate) in [0, 1].

    A candidate the catalog does not know scores 0 (the houses never hold it).

    :raises ValueError: when ``goal`` is not an object category of the catalog.
    """
    check_kind(kind)
    cat = catalog if catalog is not None else _catalog()
    spec = cat.objects.get(goal)
    if spec is None:
        raise ValueError(f"oracle prior: {goal!r} is not an object of the simulator's catalog "
                         f"(it knows {len(cat.objects)}: {', '.join(sorted(cat.objects)[:6])}, "
                         "…)")
    out = np.zeros(len(candidates), np.float64)
    for i, c in enumerate(candidates):
        if kind == "room":
            out[i] = spec.weights.get(c, 0) / 2
        elif c == goal:
            out[i] = 1.0
        elif c in cat.objects:
            other = cat.objects[c].weights
            out[i] = max((min(w, other.get(r, 0)) for r, w in spec.weights.items()),
                         default=0) / 2
    return out


@PRIORS.register("oracle-weights", help="the catalogue's placement weights as scores: a "
                                        "diagnostic (not calibrated to the rules)")
class WeightsOracleBackend:
    """The ``oracle-weights`` prior backend: :func:`oracle_scores`."""

    name, model, prompt_version = "oracle-weights", "catalog", "oracle-1"
    cacheable = False  # computed in microseconds from the catalog

    @classmethod
    def from_config(cls, config: ReasoningConfig) -> WeightsOracleBackend:
        """The backend (it has no settings)."""
        return cls()

    def score(self, goal: str, candidates: Sequence[str], kind: str
              ) -> npt.NDArray[np.float64]:
        """The catalog's scores (see :func:`oracle_scores`)."""
        return oracle_scores(goal, candidates, kind)


SOFT_FLOOR = 0.1  # oracle-soft: a score of 0 becomes 0.1, a score of 1 becomes 1 - 0.1


def soften(scores: npt.NDArray[np.float64], floor: float = SOFT_FLOOR
           ) -> npt.NDArray[np.float64]:
    """``scores`` in [0, 1] mapped affinely onto [floor, 1 - floor] (0.5 stays 0.5)."""
    return floor + (1.0 - 2.0 * floor) * np.asarray(scores, np.float64)


@PRIORS.register("oracle-soft", help="oracle-weights mapped onto [0.1, 0.9]: a "
                                     "diagnostic of its sharpness")
class SoftOracleBackend(WeightsOracleBackend):
    """The ``oracle-soft`` prior backend: :func:`soften` of :func:`oracle_scores`."""

    name, prompt_version = "oracle-soft", "oracle-soft-1"

    def score(self, goal: str, candidates: Sequence[str], kind: str
              ) -> npt.NDArray[np.float64]:
        """The catalog's scores, softened (see :func:`soften`)."""
        return soften(oracle_scores(goal, candidates, kind))


DEFAULT_TABLE = "oracle-home-v1.json"


@lru_cache(maxsize=4)
def load_oracle_table(path: str = "") -> dict[str, Any]:
    """The calibrated oracle table (:mod:`esc.sim.cooccurrence`): the packaged one, or the
    file ``path``; raises PriorError for a missing or malformed file."""
    import json
    from importlib import resources

    try:
        text = (Path(path).read_text() if path else
                resources.files("esc.reasoning").joinpath(f"data/{DEFAULT_TABLE}").read_text())
        doc = json.loads(text)
    except (OSError, ValueError) as exc:
        raise PriorError(f"oracle table {path or DEFAULT_TABLE} cannot be read: {exc}") from exc
    if not isinstance(doc, dict) or doc.get("format") != "esc-oracle-table" or \
            not isinstance(doc.get("scores"), dict):
        raise PriorError(f"oracle table {path or DEFAULT_TABLE}: not an esc oracle table "
                         "(esc oracle estimate writes one)")
    return doc


def calibrated_scores(goal: str, candidates: Sequence[str], kind: str, path: str = ""
                      ) -> npt.NDArray[np.float64]:
    """The calibrated table's scores; 0.5 for a label it does not know.

    :raises PriorError: when the goal is not in the table (not an object of the houses).
    """
    check_kind(kind)
    doc = load_oracle_table(path)
    key = goal.replace(" ", "_") if goal.replace(" ", "_") in doc["scores"] else goal
    table = doc["scores"].get(key)
    if table is None:
        known = sorted(doc["scores"])
        raise PriorError(f"oracle prior: {goal!r} is not an object of the simulated houses "
                         f"(it knows {len(known)}: {', '.join(known[:6])}, …)")
    mine = table[kind]
    return np.array([float(mine.get(c, mine.get(c.replace(" ", "_"), 0.5)))
                     for c in candidates], np.float64)


@PRIORS.register("oracle", help="the houses' measured co-occurrence, calibrated to the rules' "
                                "neutral 0.5: an upper bound")
class OracleBackend:
    """The ``oracle`` prior backend: :func:`calibrated_scores` (``model``: a table file)."""

    name, prompt_version = "oracle", f"oracle-calibrated-{DEFAULT_TABLE}"
    cacheable = False  # a dictionary look-up

    def __init__(self, path: str = "") -> None:
        self.path = path
        self.model = path or DEFAULT_TABLE
        load_oracle_table(path)  # fail at configuration, not at the first goal

    @classmethod
    def from_config(cls, config: ReasoningConfig) -> OracleBackend:
        """The backend reading ``config.model`` (empty: the packaged table)."""
        return cls(config.model)

    def score(self, goal: str, candidates: Sequence[str], kind: str
              ) -> npt.NDArray[np.float64]:
        """The table's calibrated scores (see :func:`calibrated_scores`)."""
        return calibrated_scores(goal, candidates, kind, self.path)
