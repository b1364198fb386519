"""Knowledge-free controls of a prior: the run prior's scores with their knowledge taken out.

A prior row is read against controls that keep everything of the prior but what it knows:

* ``constant``: every candidate scores the wrapped prior's **median** for that goal and kind.
  The level (bias) of the scores stays, the ranking goes. Reading ESC against it says how
  much of a gain is the scores' offset from the rules' neutral 0.5, not which candidate they
  favour.
* ``shuffled``: the wrapped prior's scores **permuted** among the candidates of each goal and
  kind, with a permutation seeded by the goal and kind alone. The multiset of scores, so their
  spread and level, stays; which candidate gets which score is chance. ESC over shuffled is
  the commonsense effect: the part of the gain that needs the right score on the right label.

The wrapped prior is the ``control_of`` setting (default ``embedding``, the run prior of
``esc eval``; ``esc eval`` sets it to its ``--prior`` for ``esc@constant`` and
``esc@shuffled``), with the same ``model``. Its tables come through its own cache.
"""

from __future__ import annotations

import dataclasses
import hashlib
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from esc.reasoning.backend import PRIORS, PriorError, check_kind

if TYPE_CHECKING:
    from esc.reasoning.config import ReasoningConfig
    from esc.reasoning.service import PriorService

CONTROLS = ("constant", "shuffled")


def goal_seed(goal: str, kind: str) -> int:
    """A 64-bit seed from the goal and kind alone (SHA-256), the same on every machine.

    >>> goal_seed("toilet", "room") == goal_seed("toilet", "room") != goal_seed("toilet", "object")
    True
    """
    return int.from_bytes(hashlib.sha256(f"{goal}\x00{kind}".encode()).digest()[:8], "little")


def constant_scores(scores: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """Every entry at the median of ``scores``.

    >>> constant_scores([0.1, 0.9, 0.3]).tolist()
    [0.3, 0.3, 0.3]
    """
    a = np.asarray(scores, np.float64)
    return np.full(a.shape, float(np.median(a)) if a.size else 0.5)


def shuffled_scores(scores: npt.ArrayLike, goal: str, kind: str) -> npt.NDArray[np.float64]:
    """``scores`` permuted by the permutation of :func:`goal_seed` ``(goal, kind)``.

    >>> sorted(shuffled_scores([0.1, 0.9, 0.3], "toilet", "room").tolist())
    [0.1, 0.3, 0.9]
    """
    a = np.asarray(scores, np.float64)
    return a[np.random.default_rng(goal_seed(goal, kind)).permutation(a.size)]


class _Control:
    """A control over the scores of the wrapped backend (``control_of``)."""

    name = ""
    cacheable = False  # the wrapped backend's own tables are cached; this costs nothing more
    wraps = "control_of"  # the parameter naming the wrapped backend: its settings are declared

    def __init__(self, inner: PriorService) -> None:
        self.inner = inner
        inner_name, inner_model, inner_version = inner.identity()
        self.model = f"{inner_name}:{inner_model}" if inner_model else inner_name
        self.prompt_version = f"{self.name}-1/{inner_version}"

    @classmethod
    def from_config(cls, config: ReasoningConfig) -> _Control:
        """The control over ``config.control_of`` (with ``config.model``); raises PriorError
        for a control of a control."""
        from esc.reasoning.service import PriorService

        if config.control_of in CONTROLS:
            raise PriorError(f"{cls.name}: control_of {config.control_of!r} is itself a "
                             "control; name the prior backend to take the scores of")
        inner = dataclasses.replace(config, backend=config.control_of)
        return cls(PriorService(inner))

    @classmethod
    def identity(cls, config: ReasoningConfig) -> tuple[str, str, str]:
        """Cache key without building anything (the control is never cached itself)."""
        model = f"{config.control_of}:{config.model}" if config.model else config.control_of
        return cls.name, model, f"{cls.name}-1"

    def wrapped(self, goal: str, candidates: Sequence[str], kind: str
                ) -> npt.NDArray[np.float64]:
        """The wrapped backend's scores of exactly these candidates."""
        check_kind(kind)
        r = self.inner.table(goal, list(candidates), kind)
        by = dict(zip(r.candidates, r.scores, strict=True))
        missing = [c for c in candidates if c not in by]
        if missing:  # the service drops the goal and duplicates; a caller passing them errs
            raise PriorError(f"{self.name}: the wrapped prior did not score {missing[:3]}")
        return np.array([by[c] for c in candidates], np.float64)


@PRIORS.register("constant", help="the run prior's median for each goal and kind, no ranking: "
                                  "a control")
class ConstantBackend(_Control):
    """The ``constant`` control: :func:`constant_scores` of the wrapped prior."""

    name = "constant"

    def score(self, goal: str, candidates: Sequence[str], kind: str
              ) -> npt.NDArray[np.float64]:
        """The wrapped prior's median, for every candidate."""
        return constant_scores(self.wrapped(goal, candidates, kind))


@PRIORS.register("shuffled", help="the run prior's scores permuted per goal and kind (fixed "
                                  "seed): a control")
class ShuffledBackend(_Control):
    """The ``shuffled`` control: :func:`shuffled_scores` of the wrapped prior."""

    name = "shuffled"

    def score(self, goal: str, candidates: Sequence[str], kind: str
              ) -> npt.NDArray[np.float64]:
        """The wrapped prior's scores, permuted by the goal's and kind's seed."""
        return shuffled_scores(self.wrapped(goal, candidates, kind), goal, kind)
