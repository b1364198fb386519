"""The oracle prior: where the simulator's house generator really puts things.

A bound, never a default. The generated houses place each object category in room types with
weights 0, 1 or 2 (``esc/sim/data/catalog.yaml``); this backend turns those weights into the
prior tables that a perfect commonsense model of *these* houses would give:

* room score of (goal, room) = the goal's weight in that room type / 2;
* object score of (goal, other) = over room types, the best ``min(weight_goal, weight_other)``
  / 2: the two are found together where both are likely.

``esc eval`` rows ``esc@oracle`` (this prior) and ``esc@uniform`` (no commonsense) bound the
effect of the language-model prior: how much of the gap between no and perfect commonsense it
closes. It knows only the simulator's catalog; on a robot it has nothing to say.

``oracle-soft`` is the same knowledge with its certainty taken away: every score ``s`` becomes
``0.1 + 0.8 s`` (0, 0.5 and 1 become 0.1, 0.5 and 0.9), the same ranking without the scores of
exactly 0 and 1 that put a rule at full strength. It is a diagnostic row (does the oracle lose
to uniform because its prior is sharp?), fixed before it was run, not a weight fitted to
anything.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from esc.reasoning.backend import PRIORS, check_kind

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


@PRIORS.register("oracle", help="the simulator's own placement weights: an upper bound")
class OracleBackend:
    """The ``oracle`` prior backend: :func:`oracle_scores`."""

    name, model, prompt_version = "oracle", "catalog", "oracle-1"
    cacheable = False  # computed in microseconds from the catalog

    @classmethod
    def from_config(cls, config: ReasoningConfig) -> OracleBackend:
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


@PRIORS.register("oracle-soft", help="the oracle's weights mapped onto [0.1, 0.9]: a "
                                     "diagnostic of its sharpness")
class SoftOracleBackend(OracleBackend):
    """The ``oracle-soft`` prior backend: :func:`soften` of :func:`oracle_scores`."""

    name, prompt_version = "oracle-soft", "oracle-soft-1"

    def score(self, goal: str, candidates: Sequence[str], kind: str
              ) -> npt.NDArray[np.float64]:
        """The catalog's scores, softened (see :func:`soften`)."""
        return soften(oracle_scores(goal, candidates, kind))
