"""The no-knowledge prior: every candidate equally likely."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt


def uniform_scores(candidates: Sequence[str]) -> npt.NDArray[np.float32]:
    """0.5 for every candidate: the rules' positive and negative halves then cancel out, and
    PSL frontier choice falls back to distance alone.

    >>> uniform_scores(["kitchen", "bedroom"]).tolist()
    [0.5, 0.5]
    """
    return np.full(len(candidates), 0.5, dtype=np.float32)
