"""The markdown report of a summary (:func:`markdown_table`): the rows with their CIs, the
relative changes, the error split."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from esc.eval.summary import FAILURES, METRICS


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


