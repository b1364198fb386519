"""Percentile and paired bootstrap confidence intervals for episode metrics (the CIs of
every table: 2,000 resamples by default)."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt


def _resample_indices(rng: np.random.Generator, n: int, n_resamples: int,
                      chunk_elems: int = 4_000_000) -> Iterable[npt.NDArray[np.intp]]:
    """Bootstrap index rows ``(k, n)``, in chunks that keep memory bounded."""
    rows = max(1, chunk_elems // max(n, 1))
    done = 0
    while done < n_resamples:
        k = min(rows, n_resamples - done)
        yield rng.integers(0, n, size=(k, n))
        done += k


def bootstrap_ci(values: Sequence[float] | npt.ArrayLike, n_resamples: int = 2000,
                 alpha: float = 0.05, seed: int = 0) -> tuple[float, float]:
    """Percentile-bootstrap confidence interval of the mean.

    :param values: the sample (e.g. one 0/1 success per episode).
    :param n_resamples: bootstrap resamples.
    :param alpha: 1 - confidence level (0.05: a 95% interval).
    :param seed: seed of the resampling, so that reports are reproducible.
    :returns: ``(low, high)``; ``(nan, nan)`` for an empty sample.

    >>> bootstrap_ci([1.0, 1.0, 1.0])
    (1.0, 1.0)
    """
    x = np.asarray(values, dtype=float).ravel()
    if x.size == 0:
        return math.nan, math.nan
    rng = np.random.default_rng(seed)
    means = np.concatenate([x[idx].mean(axis=1) for idx in
                            _resample_indices(rng, x.size, n_resamples)])
    lo, hi = np.percentile(means, [100 * alpha / 2, 100 * (1 - alpha / 2)])
    return float(lo), float(hi)


@dataclass(frozen=True)
class RelativeChange:
    """Relative change ``mean(a) / mean(b) - 1`` with a paired-bootstrap CI.

    :param estimate: the point estimate on the full sample (nan when ``mean(b) == 0``).
    :param low: lower CI bound (nan when undefined).
    :param high: upper CI bound (nan when undefined).
    :param n: number of paired observations.
    :param note: why a value is nan, or how many resamples were dropped; empty otherwise.
    """

    estimate: float
    low: float
    high: float
    n: int
    note: str = ""

    def as_dict(self) -> dict[str, Any]:
        """JSON-able form, nan as ``None``."""
        return {"estimate": finite_or_none(self.estimate),
                "ci": [finite_or_none(self.low), finite_or_none(self.high)],
                "episodes": self.n, "note": self.note}


def paired_bootstrap_ratio(a: Sequence[float] | npt.ArrayLike,
                           b: Sequence[float] | npt.ArrayLike, n_resamples: int = 2000,
                           alpha: float = 0.05, seed: int = 0) -> RelativeChange:
    """Relative improvement of method A over method B on the same episodes.

    Episode indices are resampled jointly (``a[i]`` and ``b[i]`` come from one episode); the
    statistic is ``mean(a) / mean(b) - 1``, e.g. ``0.18`` for the paper's "+18% SR relative".
    Resamples with ``mean(b) == 0`` are dropped (and counted in the note).

    :raises ValueError: when ``a`` and ``b`` differ in length.

    >>> paired_bootstrap_ratio([1.0, 0.0, 1.0], [1.0, 0.0, 1.0]).estimate
    0.0
    """
    xa = np.asarray(a, dtype=float).ravel()
    xb = np.asarray(b, dtype=float).ravel()
    if xa.shape != xb.shape:
        raise ValueError(f"paired samples differ in length: {xa.size} vs {xb.size}")
    n = int(xa.size)
    if n == 0:
        return RelativeChange(math.nan, math.nan, math.nan, 0, "no paired episodes")
    mb = float(xb.mean())
    if mb == 0.0:
        return RelativeChange(math.nan, math.nan, math.nan, n,
                              "mean of B is 0: the relative change is undefined")
    estimate = float(xa.mean()) / mb - 1.0
    rng = np.random.default_rng(seed)
    stats: list[npt.NDArray[np.float64]] = []
    for idx in _resample_indices(rng, n, n_resamples):
        sa, sb = xa[idx].mean(axis=1), xb[idx].mean(axis=1)
        ok = sb != 0
        stats.append(sa[ok] / sb[ok] - 1.0)
    ratios = np.concatenate(stats)
    dropped = n_resamples - ratios.size
    note = f"{dropped} of {n_resamples} resamples had mean(B) = 0 and were dropped" \
        if dropped else ""
    if ratios.size == 0:
        return RelativeChange(estimate, math.nan, math.nan, n, note)
    lo, hi = np.percentile(ratios, [100 * alpha / 2, 100 * (1 - alpha / 2)])
    return RelativeChange(estimate, float(lo), float(hi), n, note)


def paired_bootstrap_difference(a: Sequence[float] | npt.ArrayLike,
                                b: Sequence[float] | npt.ArrayLike, n_resamples: int = 2000,
                                alpha: float = 0.05, seed: int = 0
                                ) -> tuple[float, float, float]:
    """``mean(a) - mean(b)`` on the same episodes, with its paired-bootstrap CI (episode
    indices resampled jointly): ``(estimate, low, high)``, nan for no episodes.

    :raises ValueError: when ``a`` and ``b`` differ in length.

    >>> paired_bootstrap_difference([1.0, 1.0, 0.0], [0.0, 1.0, 0.0])[0]
    0.3333333333333333
    """
    xa = np.asarray(a, dtype=float).ravel()
    xb = np.asarray(b, dtype=float).ravel()
    if xa.shape != xb.shape:
        raise ValueError(f"paired samples differ in length: {xa.size} vs {xb.size}")
    if xa.size == 0:
        return math.nan, math.nan, math.nan
    d = xa - xb
    rng = np.random.default_rng(seed)
    means = np.concatenate([d[idx].mean(axis=1)
                            for idx in _resample_indices(rng, d.size, n_resamples)])
    lo, hi = np.percentile(means, [100 * alpha / 2, 100 * (1 - alpha / 2)])
    return float(d.mean()), float(lo), float(hi)


def finite_or_none(x: float | None) -> float | None:
    """``None`` for nan/inf/None, else the float."""
    if x is None:
        return None
    f = float(x)
    return f if math.isfinite(f) else None
