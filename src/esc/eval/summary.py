"""Summaries of episode records: SR, SPL and SoftSPL per row with bootstrap 95% CIs, the mean
FrontierDist, the error split as fractions of all episodes (the paper's table 4), SR per goal
category, and ESC's relative improvement over GoW with a paired bootstrap CI.

An episode record is :class:`esc.eval.record.EpisodeRecord`'s JSON form. Undefined numbers (a
mean over nothing, a ratio over a zero mean) are ``None``, so that ``summary.json`` is strict
JSON.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from esc.eval.bootstrap import bootstrap_ci, finite_or_none, paired_bootstrap_ratio
from esc.planner.methods import METHODS

Record = Mapping[str, Any]

METRICS = ("sr", "spl", "softspl")
METRIC_LABELS = {"sr": "SR", "spl": "SPL", "softspl": "SoftSPL"}
FAILURES = ("exploration", "detection", "planning")


def failure_shares(recs: Sequence[Record]) -> list[float]:
    """Per class of :data:`FAILURES` (the paper's error split, :mod:`esc.eval.failures`), in
    its order, the fraction of all episodes of ``recs`` that failed by it (0 over nothing)."""
    n = max(len(recs), 1)
    return [sum(r.get("failure") == f for r in recs) / n for f in FAILURES]


def _mean(values: Sequence[float]) -> float | None:
    """The mean; ``None`` over nothing or when it is not finite."""
    return finite_or_none(float(np.mean(values))) if len(values) else None


def method_order(methods: Iterable[str]) -> list[str]:
    """The paper's order (gow, random-frontier, esc-object, esc-room, esc) of the methods
    present; unknown methods follow, sorted.

    >>> method_order(["esc", "other", "gow"])
    ['gow', 'esc', 'other']
    """
    present = set(methods)
    order = METHODS.names()  # registration order: the baselines first, then ESC's ablations
    return [m for m in order if m in present] + sorted(present - set(order))


def _metric(r: Record, key: str) -> float:
    if key == "sr":
        return 1.0 if r["success"] else 0.0
    return float(r[key])


def _summarise_method(recs: Sequence[Record], n_resamples: int, seed: int) -> dict[str, Any]:
    n = len(recs)
    out: dict[str, Any] = {"episodes": n}
    for key in METRICS:
        vals = [_metric(r, key) for r in recs]
        lo, hi = bootstrap_ci(vals, n_resamples=n_resamples, seed=seed)
        out[key] = _mean(vals)
        out[f"{key}_ci"] = [finite_or_none(lo), finite_or_none(hi)]
    # A frontier with no path to any goal view point (inf) has no distance to average.
    dists = [float(d) for r in recs for d in r.get("frontier_distances_m") or ()
             if math.isfinite(float(d))]
    out["frontier_dist_m"] = finite_or_none(_mean(dists))
    out["frontiers"] = len(dists)
    to_object = [float(d) for r in recs for d in r.get("frontier_object_distances_m") or ()
                 if math.isfinite(float(d))]
    out["frontier_object_dist_m"] = finite_or_none(_mean(to_object))
    counts: dict[str, int] = {}
    for r in recs:
        label = str(r.get("failure", "none"))
        counts[label] = counts.get(label, 0) + 1
    out["failure_counts"] = dict(sorted(counts.items()))
    for f, share in zip(FAILURES, failure_shares(recs), strict=True):
        out[f"error_{f}"] = share if n else None
    by_goal: dict[str, list[float]] = {}
    for r in recs:
        by_goal.setdefault(str(r["goal"]), []).append(_metric(r, "sr"))
    out["sr_by_goal"] = {g: {"episodes": len(v), "sr": _mean(v)}
                         for g, v in sorted(by_goal.items())}
    out["path_length_m"] = _mean([float(r["path_length_m"]) for r in recs])
    out["steps"] = _mean([float(r["steps"]) for r in recs])
    wall = [float(r["wall_s"]) for r in recs if r.get("wall_s") is not None]
    out["wall_s"] = _mean(wall)
    return out


def relative_improvement(records: Sequence[Record], a: str = "esc", b: str = "gow",
                         n_resamples: int = 2000, seed: int = 0) -> dict[str, Any]:
    """Relative SR and SPL change of method ``a`` over ``b`` on the episodes both ran (matched
    by ``episode_id``; where a method has one id twice, its last record counts)."""
    ra = {str(r["episode_id"]): r for r in records if r["method"] == a}
    rb = {str(r["episode_id"]): r for r in records if r["method"] == b}
    common = sorted(set(ra) & set(rb))
    out: dict[str, Any] = {"a": a, "b": b, "episodes": len(common)}
    for key in ("sr", "spl"):
        change = paired_bootstrap_ratio([_metric(ra[e], key) for e in common],
                                        [_metric(rb[e], key) for e in common],
                                        n_resamples=n_resamples, seed=seed)
        out[key] = change.as_dict()
    return out


def summarise(records: Sequence[Record], n_resamples: int = 2000, seed: int = 0
              ) -> dict[str, Any]:
    """Per-method metrics of the paper's tables, JSON-able.

    :returns: ``{"order": [methods], "splits": [...], "episodes": n, "methods": {method:
        {episodes, sr, spl, softspl, sr_ci, spl_ci, softspl_ci, frontier_dist_m, frontiers,
        failure_counts, error_exploration, error_detection, error_planning, sr_by_goal,
        path_length_m, steps, wall_s}}}``, plus ``"relative": {"esc_vs_gow": {a, b, episodes,
        sr: {estimate, ci, episodes, note}, spl: {...}}}`` when both ``esc`` and ``gow`` ran.
        Rates are fractions in [0, 1]; the error fractions are of all the method's episodes.
    """
    by_method: dict[str, list[Record]] = {}
    for r in records:
        by_method.setdefault(str(r["method"]), []).append(r)
    order = method_order(by_method)
    summary: dict[str, Any] = {
        "order": order,
        "splits": sorted({str(r.get("split", "")) for r in records}),
        "episodes": len(records),
        "methods": {m: _summarise_method(by_method[m], n_resamples, seed) for m in order},
    }
    if "esc" in by_method and "gow" in by_method:
        summary["relative"] = {"esc_vs_gow": relative_improvement(
            records, "esc", "gow", n_resamples=n_resamples, seed=seed)}
    return summary


