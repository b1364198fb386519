"""Reports on ObjectNav episode records, in the form of the ESC paper's experiments section.

An *episode record* is one JSON-able dict per (method, episode), as ``esc eval`` writes it:
``episode_id``, ``split``, ``method``, ``house_seed``, ``goal``, ``success``, ``spl``,
``softspl``, ``d0_m``, ``distance_to_goal_m``, ``path_length_m``, ``steps``, ``stopped``,
``goal_ever_in_view``, ``stuck``, ``frontier_distances_m`` (per chosen frontier, the distance
to the closest goal object: the paper's FrontierDist), ``failure`` (``none``, ``detection``,
``planning`` or ``exploration``: the paper's error split), ``trajectory`` (``[x, y, yaw]`` per
step), ``chosen_frontiers`` (``{step, x, y, loss, rules}``), ``goal_target_xy`` and ``wall_s``.

What this module makes of them:

- :func:`summarise`: SR, SPL and SoftSPL per method with percentile-bootstrap 95% CIs, the mean
  FrontierDist, the error split as fractions of all episodes (the paper's table 4), SR per goal
  category, and ESC's relative improvement over GoW with a paired bootstrap CI;
- :func:`markdown_table`, :func:`bar_chart`, :func:`episode_picture`: the report, a chart and a
  top-down picture per episode;
- :func:`write_results`: all of it into one folder.

Undefined numbers (a mean over nothing, a ratio over a zero mean) are ``None`` in summaries, so
that ``summary.json`` is strict JSON.
"""

from __future__ import annotations

import csv
import json
import math
import re
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import numpy.typing as npt

from esc.planner.methods import METHODS
from esc.sim.house import House
from esc.sim.topdown import PX_PER_M, draw_house, save

Record = Mapping[str, Any]

METRICS = ("sr", "spl", "softspl")
METRIC_LABELS = {"sr": "SR", "spl": "SPL", "softspl": "SoftSPL"}
FAILURES = ("exploration", "detection", "planning")

# draw_house's layout (src/esc/sim/topdown.py): a 0.5 m margin round the house and a 30 px
# caption band under it; x to the right, y up.
_TOPDOWN_MARGIN_M = 0.5
_TOPDOWN_CAPTION_PX = 30

# Scalar fields of a record, in the order the CSV gives them.
_CSV_FIELDS = ("episode_id", "split", "method", "house_seed", "goal", "success", "spl",
               "softspl", "d0_m", "distance_to_goal_m", "path_length_m", "steps", "stopped",
               "goal_ever_in_view", "stuck", "failure", "wall_s")


# -- statistics ----------------------------------------------------------------------------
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
        return {"estimate": _num(self.estimate), "ci": [_num(self.low), _num(self.high)],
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


# -- summary -------------------------------------------------------------------------------
def _num(x: float | None) -> float | None:
    """``None`` for nan/inf/None, else the float."""
    if x is None:
        return None
    f = float(x)
    return f if math.isfinite(f) else None


def _mean(values: Sequence[float]) -> float | None:
    """The mean; ``None`` over nothing or when it is not finite."""
    return _num(float(np.mean(values))) if len(values) else None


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
        out[f"{key}_ci"] = [_num(lo), _num(hi)]
    # A frontier with no path to any goal view point (inf) has no distance to average.
    dists = [float(d) for r in recs for d in r.get("frontier_distances_m") or ()
             if math.isfinite(float(d))]
    out["frontier_dist_m"] = _num(_mean(dists))
    out["frontiers"] = len(dists)
    to_object = [float(d) for r in recs for d in r.get("frontier_object_distances_m") or ()
                 if math.isfinite(float(d))]
    out["frontier_object_dist_m"] = _num(_mean(to_object))
    counts: dict[str, int] = {}
    for r in recs:
        label = str(r.get("failure", "none"))
        counts[label] = counts.get(label, 0) + 1
    out["failure_counts"] = dict(sorted(counts.items()))
    for f in FAILURES:
        out[f"error_{f}"] = counts.get(f, 0) / n if n else None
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


# -- markdown ------------------------------------------------------------------------------
def _pct(x: float | None) -> str:
    return "–" if x is None else f"{100 * x:.1f}"


def _pct_ci(x: float | None, ci: Sequence[float | None]) -> str:
    if x is None:
        return "–"
    lo, hi = ci
    return f"{_pct(x)} [{_pct(lo)}, {_pct(hi)}]"


def _rel(change: Mapping[str, Any]) -> str:
    est = change["estimate"]
    if est is None:
        return f"undefined ({change.get('note') or 'no data'})"
    lo, hi = change["ci"]
    ci = "CI undefined" if lo is None or hi is None else f"[{100 * lo:+.1f}%, {100 * hi:+.1f}%]"
    text = f"{100 * est:+.1f}% {ci}"
    return f"{text} ({change['note']})" if change.get("note") else text


def markdown_table(summary: Mapping[str, Any]) -> str:
    """The report as markdown, in the form of the paper's tables.

    SR, SPL and SoftSPL (%) with 95% bootstrap CIs (the paper's tables 1 and 2); FrontierDist
    and the error split (% of all episodes; its table 4); SR (%) per goal category (rows) and
    method (columns); then ESC's relative improvement over GoW, when both ran.
    """
    order: list[str] = list(summary.get("order", []))
    methods: Mapping[str, Any] = summary.get("methods", {})
    lines = ["# ObjectNav evaluation", ""]
    splits = [s for s in summary.get("splits", []) if s]
    lines.append(f"{summary.get('episodes', 0)} episode records"
                 + (f" (split: {', '.join(splits)})" if splits else "") + "; episodes per "
                 "method: " + ", ".join(f"{m} {methods[m]['episodes']}" for m in order) + ".")
    lines += ["", "## Success and efficiency (%, 95% bootstrap CI; the paper's tables 1, 2)",
              "",
              "| method | SR | SPL | SoftSPL |", "|---|---|---|---|"]
    for m in order:
        s = methods[m]
        cells = [_pct_ci(s[k], s[f"{k}_ci"]) for k in METRICS]
        lines.append(f"| {m} | " + " | ".join(cells) + " |")
    lines += ["", "## Exploration efficiency and error analysis (the paper's table 4)", "",
              "FrontierDist: mean distance from each chosen frontier to the closest goal "
              "object (the paper's), and to the goal's nearest view point (Habitat's success "
              "region); errors as % of all episodes.", "",
              "| method | FrontierDist (m) | to view points (m) | Exploration (%) | "
              "Detection (%) | Planning (%) |", "|---|---|---|---|---|---|"]
    for m in order:
        s = methods[m]
        fo = s.get("frontier_object_dist_m")
        fd = "–" if s["frontier_dist_m"] is None else f"{s['frontier_dist_m']:.2f}"
        errs = [_pct(s[f"error_{f}"]) for f in FAILURES]
        lines.append(f"| {m} | {'–' if fo is None else f'{fo:.2f}'} | {fd} | "
                     + " | ".join(errs) + " |")
    goals = sorted({g for m in order for g in methods[m]["sr_by_goal"]})
    lines += ["", "## SR per goal category (%, episodes in brackets)", "",
              "| goal | " + " | ".join(order) + " |", "|---" * (len(order) + 1) + "|"]
    for g in goals:
        cells = []
        for m in order:
            e = methods[m]["sr_by_goal"].get(g)
            cells.append("–" if e is None else f"{_pct(e['sr'])} ({e['episodes']})")
        lines.append(f"| {g} | " + " | ".join(cells) + " |")
    rel = summary.get("relative", {}).get("esc_vs_gow")
    if rel is not None:
        lines += ["", "## ESC vs GoW (relative, paired bootstrap)", "",
                  f"ESC over GoW on the {rel['episodes']} episodes both ran, "
                  "mean(ESC) / mean(GoW) - 1 with a 95% CI (paper, HM3D: +18% SR, +19% SPL):",
                  "", f"- SR: {_rel(rel['sr'])}", f"- SPL: {_rel(rel['spl'])}"]
    return "\n".join(lines) + "\n"


# -- bar chart -----------------------------------------------------------------------------
_BAR_BGR = {"sr": (180, 119, 31), "spl": (14, 127, 255), "softspl": (44, 160, 44)}
_FONT = cv2.FONT_HERSHEY_SIMPLEX


def _text(img: npt.NDArray[np.uint8], s: str, org: tuple[int, int], scale: float = 0.45,
          colour: tuple[int, int, int] = (0, 0, 0), thickness: int = 1,
          anchor: str = "left") -> None:
    """Put text with its baseline at ``org``; ``anchor`` ``center``/``right`` shift it."""
    (w, _), _ = cv2.getTextSize(s, _FONT, scale, thickness)
    x = org[0] - (w // 2 if anchor == "center" else w if anchor == "right" else 0)
    cv2.putText(img, s, (x, org[1]), _FONT, scale, colour, thickness, cv2.LINE_AA)


def render_bar_chart(summary: Mapping[str, Any], size: tuple[int, int] = (900, 500)
                     ) -> npt.NDArray[np.uint8]:
    """The chart of :func:`bar_chart` as a BGR image of ``size`` (width, height)."""
    width, height = size
    img = np.full((height, width, 3), 255, np.uint8)
    order: list[str] = list(summary.get("order", []))
    methods: Mapping[str, Any] = summary.get("methods", {})
    left, right, top, bottom = 75, 130, 45, 70
    x0, x1, y0, y1 = left, width - right, top, height - bottom  # plot area; y0 is the top

    def ypx(v: float) -> int:
        return round(y1 - max(0.0, min(1.0, v)) * (y1 - y0))

    _text(img, "SR, SPL and SoftSPL per method (bars: mean; whiskers: 95% bootstrap CI)",
          (width // 2, 28), 0.55, anchor="center")
    for t in range(0, 101, 20):
        y = ypx(t / 100)
        cv2.line(img, (x0, y), (x1, y), (225, 225, 225) if t else (0, 0, 0), 1)
        _text(img, str(t), (x0 - 8, y + 5), 0.45, anchor="right")
    cv2.line(img, (x0, y0), (x0, y1), (0, 0, 0), 1)
    label = "percent of episodes / score (%)"
    (lw, lh), _ = cv2.getTextSize(label, _FONT, 0.5, 1)
    strip = np.full((lh + 10, lw + 4, 3), 255, np.uint8)
    cv2.putText(strip, label, (2, lh + 3), _FONT, 0.5, (0, 0, 0), 1, cv2.LINE_AA)
    turned = np.ascontiguousarray(np.rot90(strip))  # reads bottom to top
    sy = max(0, (y0 + y1) // 2 - turned.shape[0] // 2)
    sh = min(turned.shape[0], height - sy)
    img[sy:sy + sh, 8:8 + turned.shape[1]] = turned[:sh]
    _text(img, "method", ((x0 + x1) // 2, height - 12), 0.5, anchor="center")

    if order:
        group = (x1 - x0) / len(order)
        bar = max(4, int(group * 0.8 / len(METRICS)))
        for gi, m in enumerate(order):
            s = methods[m]
            gx = x0 + group * gi + (group - bar * len(METRICS)) / 2
            for k, key in enumerate(METRICS):
                v = s.get(key)
                if v is None:
                    continue
                bx = int(gx + k * bar)
                cv2.rectangle(img, (bx + 1, ypx(v)), (bx + bar - 1, y1), _BAR_BGR[key], -1)
                lo, hi = s.get(f"{key}_ci", [None, None])
                top_y = ypx(v)
                if lo is not None and hi is not None:
                    cx = bx + bar // 2
                    cv2.line(img, (cx, ypx(lo)), (cx, ypx(hi)), (0, 0, 0), 1)
                    for yy in (ypx(lo), ypx(hi)):
                        cv2.line(img, (cx - bar // 4, yy), (cx + bar // 4, yy), (0, 0, 0), 1)
                    top_y = min(top_y, ypx(hi))
                if bar >= 22:
                    _text(img, f"{100 * v:.1f}", (bx + bar // 2, top_y - 4), 0.35,
                          anchor="center")
            cx = int(x0 + group * (gi + 0.5))
            _text(img, m, (cx, y1 + 20), 0.45, anchor="center")
            _text(img, f"n={s['episodes']}", (cx, y1 + 38), 0.4, (90, 90, 90), anchor="center")
    else:
        _text(img, "no episodes", ((x0 + x1) // 2, (y0 + y1) // 2), 0.6, anchor="center")

    lx, ly = x1 + 18, y0 + 10
    cv2.rectangle(img, (lx - 8, ly - 8), (width - 10, ly + 24 * len(METRICS) + 2),
                  (120, 120, 120), 1)
    for k, key in enumerate(METRICS):
        yy = ly + 24 * k
        cv2.rectangle(img, (lx, yy), (lx + 16, yy + 14), _BAR_BGR[key], -1)
        _text(img, METRIC_LABELS[key], (lx + 24, yy + 12), 0.5)
    return img


def bar_chart(summary: Mapping[str, Any], path: str | Path,
              size: tuple[int, int] = (900, 500)) -> Path:
    """Write a PNG bar chart of SR, SPL and SoftSPL per method, with CI whiskers."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(p), render_bar_chart(summary, size)):
        raise OSError(f"could not write {p}")
    return p


# -- episode pictures ----------------------------------------------------------------------
def topdown_transform(house: House) -> Callable[[float, float], tuple[int, int]]:
    """World ``(x, y)`` (m) to pixel ``(column, row)`` of :func:`esc.sim.topdown.draw_house`'s
    picture of ``house`` (the same margin, scale and caption band as its own mapping)."""
    _, h = house.size_m
    m = _TOPDOWN_MARGIN_M
    height = int((h + 2 * m) * PX_PER_M) + _TOPDOWN_CAPTION_PX

    def px(x: float, y: float) -> tuple[int, int]:
        return (int((x + m) * PX_PER_M),
                int(height - _TOPDOWN_CAPTION_PX - (y + m) * PX_PER_M))

    return px


def _outcome(record: Record) -> str:
    if record.get("success"):
        return "success"
    return f"failure: {record.get('failure', 'unknown')}"


def render_episode(record: Record, house: House) -> npt.NDArray[np.uint8]:
    """The picture of :func:`episode_picture` as an RGB image."""
    goal = str(record.get("goal", ""))
    traj = [tuple(float(v) for v in p) for p in record.get("trajectory") or ()]
    starts = [(traj[0][0], traj[0][1], traj[0][2] if len(traj[0]) > 2 else 0.0)] \
        if traj else []
    img = draw_house(house, starts=starts, goals=[goal], title=" ")
    px = topdown_transform(house)

    for o in house.instances_of(goal):  # goal instances: a magenta ring and a label
        (ox0, oy0, _), (ox1, oy1, _) = o.bounds
        c = px((ox0 + ox1) / 2, (oy0 + oy1) / 2)
        r = int(max(ox1 - ox0, oy1 - oy0) / 2 * PX_PER_M) + 8
        cv2.circle(img, c, r, (220, 0, 200), 2, cv2.LINE_AA)
        for colour, thick in (((255, 255, 255), 3), ((200, 0, 180), 1)):
            cv2.putText(img, "GOAL", (c[0] - 16, c[1] - r - 4), _FONT, 0.4, colour, thick,
                        cv2.LINE_AA)
    if len(traj) >= 2:
        pts = np.array([px(p[0], p[1]) for p in traj], np.int32).reshape(-1, 1, 2)
        cv2.polylines(img, [pts], False, (0, 90, 255), 2, cv2.LINE_AA)
    if traj:
        end = px(traj[-1][0], traj[-1][1])
        colour = (0, 170, 0) if record.get("success") else (230, 0, 0)
        cv2.rectangle(img, (end[0] - 6, end[1] - 6), (end[0] + 6, end[1] + 6), colour, -1)
        cv2.rectangle(img, (end[0] - 6, end[1] - 6), (end[0] + 6, end[1] + 6), (0, 0, 0), 1)
    for i, f in enumerate(record.get("chosen_frontiers") or (), start=1):
        c = px(float(f["x"]), float(f["y"]))
        cv2.circle(img, c, 9, (255, 150, 0), -1, cv2.LINE_AA)
        cv2.circle(img, c, 9, (0, 0, 0), 1, cv2.LINE_AA)
        (tw, _), _ = cv2.getTextSize(str(i), _FONT, 0.4, 1)
        cv2.putText(img, str(i), (c[0] - tw // 2, c[1] + 4), _FONT, 0.4, (0, 0, 0), 1,
                    cv2.LINE_AA)
        loss = f.get("loss")
        if loss is not None:
            for colour, thick in (((255, 255, 255), 3), ((120, 60, 0), 1)):  # with a halo
                cv2.putText(img, f"{float(loss):.2f}", (c[0] + 11, c[1] + 4), _FONT, 0.38,
                            colour, thick, cv2.LINE_AA)
    target = record.get("goal_target_xy")
    if target is not None:
        c = px(float(target[0]), float(target[1]))
        cv2.drawMarker(img, c, (200, 0, 200), cv2.MARKER_TILTED_CROSS, 16, 3)

    spl = record.get("spl")
    spl_text = f"SPL {float(spl):.3f}" if spl is not None else "SPL -"
    header = [f"{record.get('method', '?')} | episode {record.get('episode_id', '?')}",
              f"goal: {goal} | {_outcome(record)} | {spl_text}",
              "blue: trajectory, green dot: start, square: end, orange n: frontier n (loss), "
              "magenta x: believed goal"]
    scales = (0.55, 0.55, 0.38)
    widths = [cv2.getTextSize(t, _FONT, s, 1)[0][0] for t, s in zip(header, scales, strict=True)]
    band_h = 72
    width = max(img.shape[1], max(widths) + 16)
    band = np.full((band_h, width, 3), 255, np.uint8)
    for k, (t, s) in enumerate(zip(header, scales, strict=True)):
        cv2.putText(band, t, (8, 20 + 22 * k), _FONT, s, (0, 0, 0), 1, cv2.LINE_AA)
    body = np.full((img.shape[0], width, 3), 255, np.uint8)
    body[:, :img.shape[1]] = img
    return np.vstack([band, body[: img.shape[0] - _TOPDOWN_CAPTION_PX + 4]])


def episode_picture(record: Record, house: House, path: str | Path) -> Path:
    """Write a top-down PNG of one episode: the house (:func:`esc.sim.topdown.draw_house`), the
    trajectory with start and end markers, the chosen frontiers numbered in order with their
    loss, the goal instances, the believed goal position, and a header with the method,
    episode id, goal, outcome (success or the failure type) and SPL."""
    p = Path(path)
    save(render_episode(record, house), p)
    return p


# -- files ---------------------------------------------------------------------------------
def _safe_name(s: object) -> str:
    """A file name for an id: characters other than letters, digits, ``.``, ``_`` and ``-``
    become ``_``."""
    name = re.sub(r"[^A-Za-z0-9._-]", "_", str(s))
    return name if name.strip(".") else "_"


def _json_default(o: object) -> object:
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON-able: {type(o).__name__}")


def _csv_cell(v: object) -> object:
    if v is None:
        return ""
    if isinstance(v, np.generic):
        return v.item()
    return v


def _csv_row(r: Record) -> dict[str, object]:
    row: dict[str, object] = {}
    for k, v in r.items():
        if isinstance(v, (list, tuple, np.ndarray)):
            if k == "goal_target_xy":
                continue
            row[f"n_{k}"] = len(v)
        elif isinstance(v, Mapping):
            row[f"n_{k}"] = len(v)
        else:
            row[k] = _csv_cell(v)
    target = r.get("goal_target_xy")
    row["goal_target_x"] = "" if target is None else float(target[0])
    row["goal_target_y"] = "" if target is None else float(target[1])
    return row


def write_csv(records: Sequence[Record], path: str | Path) -> Path:
    """One row per record: its scalar fields, ``n_<field>`` for list fields (their lengths),
    and ``goal_target_x``/``goal_target_y`` (empty without a target)."""
    rows = [_csv_row(r) for r in records]
    keys = {k for row in rows for k in row}
    head = [k for k in _CSV_FIELDS if k in keys]
    rest = sorted(keys - set(head) - {"goal_target_x", "goal_target_y"})
    fields = head + [k for k in rest if not k.startswith("n_")] + \
        [k for k in rest if k.startswith("n_")] + ["goal_target_x", "goal_target_y"]
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    with p.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=fields, restval="")
        w.writeheader()
        w.writerows(rows)
    return p


def write_results(records: Sequence[Record], folder: str | Path,
                  houses: Callable[..., House] | None = None, pictures: bool = True,
                  n_resamples: int = 2000, seed: int = 0) -> dict[str, Any]:
    """Write an evaluation's results into ``folder``.

    - ``episodes/<method>/<episode_id>.json``: each record;
    - ``episodes.csv``: one row per record (:func:`write_csv`);
    - ``summary.json``: :func:`summarise`; ``results.md``: :func:`markdown_table`;
    - ``methods.png``: :func:`bar_chart`;
    - ``pictures/<method>/<episode_id>.png``: :func:`episode_picture`, when ``pictures`` and
      ``houses`` (``(house_seed, profile=...) -> House``, e.g.
      :func:`esc.sim.house.generate_house`; each house
      is generated once) are given.

    :returns: the summary.
    """
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    for r in records:
        p = out / "episodes" / _safe_name(r["method"]) / f"{_safe_name(r['episode_id'])}.json"
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(json.dumps(dict(r), indent=1, default=_json_default) + "\n")
    write_csv(records, out / "episodes.csv")
    summary = summarise(records, n_resamples=n_resamples, seed=seed)
    (out / "summary.json").write_text(json.dumps(summary, indent=2, allow_nan=False) + "\n")
    (out / "results.md").write_text(markdown_table(summary))
    bar_chart(summary, out / "methods.png")
    if pictures and houses is not None:
        cache: dict[tuple[int, str], House] = {}
        for r in records:
            key = (int(r["house_seed"]), str(r.get("house_profile", "small")))
            if key not in cache:
                cache[key] = houses(key[0], profile=key[1])
            episode_picture(r, cache[key], out / "pictures" / _safe_name(r["method"])
                            / f"{_safe_name(r['episode_id'])}.png")
    return summary
