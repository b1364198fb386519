"""The no-knowledge prior: every candidate equally likely."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from esc.reasoning.backend import PRIORS, check_kind

if TYPE_CHECKING:
    from esc.reasoning.config import ReasoningConfig


def uniform_scores(candidates: Sequence[str]) -> npt.NDArray[np.float32]:
    """0.5 for every candidate: the rules' positive and negative halves then cancel out, and
    PSL frontier choice falls back to distance alone.

    >>> uniform_scores(["kitchen", "bedroom"]).tolist()
    [0.5, 0.5]
    """
    return np.full(len(candidates), 0.5, dtype=np.float32)


@PRIORS.register("uniform", help="0.5 everywhere: no commonsense")
class UniformBackend:
    """The ``uniform`` prior backend: :func:`uniform_scores` for every goal and kind."""

    name, model, prompt_version = "uniform", "", "uniform-1"
    cacheable = False  # nothing to save

    @classmethod
    def from_config(cls, config: ReasoningConfig) -> UniformBackend:
        """The backend (it has no settings)."""
        return cls()

    def score(self, goal: str, candidates: Sequence[str], kind: str
              ) -> npt.NDArray[np.float64]:
        """0.5 per candidate."""
        check_kind(kind)
        return uniform_scores(candidates).astype(np.float64)
