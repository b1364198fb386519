"""Two runs of the same rows on the same episodes, read side by side (``esc compare``).

"Before" and "after" are run folders: a ledger (``<row>.jsonl.gz``, docs/records) or an
``esc eval`` results folder (``episodes/<row>/*.json``). Episodes are paired by id; only
those both runs hold count. For each row: SR and SPL before and after with the paired
bootstrap (the difference in points, and the relative change), the share of planning
failures, and the median number of steps from the first goal detection to STOP. Then what
the approach issue asks of the after-run: no prior row above GoW's planning share, planning
failures by goal category, and no STOP of the agent's own rule outside ``d_s``.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from esc.eval.bootstrap import paired_bootstrap_difference, paired_bootstrap_ratio
from esc.eval.failures import planning_cause
from esc.eval.report import safe_name
from esc.eval.store import read_ledger, read_records
from esc.planner.outcome import StopReason

Record = dict[str, Any]


def read_run(folder: Path, row: str) -> dict[str, Record]:
    """A row's records of a run folder, by episode id (a ledger's and a results folder's
    alike; where a folder has both, the results folder's record wins)."""
    out = read_ledger(folder / f"{safe_name(row)}.jsonl.gz", row)
    out.update({str(r.get("episode_id")): r for r in read_records(folder, row)})
    return out


def steps_to_stop(r: Mapping[str, Any]) -> int | None:
    """Steps from the first goal detection to the STOP (None: no STOP after a detection, or
    the first detection not recorded)."""
    first = r.get("goal_first_step")
    if first is None or not r.get("stopped"):
        return None
    return int(r["steps"]) - int(first)


def stops_outside(r: Mapping[str, Any], view_distance_m: float) -> list[float]:
    """The mapped distances (m) of the record's STOPs by the stop rule that lie beyond
    ``view_distance_m`` (none may: the rule forbids them)."""
    return [p["stop_m"] for h in r.get("hypotheses") or [] for p in h["pursuits"]
            if p.get("stop_m") is not None and p["stop_m"] > view_distance_m + 1e-9]


def _pct(x: float) -> str:
    return f"{100 * x:.1f}" if math.isfinite(x) else "–"


def _median(values: Sequence[int]) -> str:
    return f"{float(np.median(values)):.0f} (n {len(values)})" if values else "–"


def compare(before: Mapping[str, Mapping[str, Record]],
            after: Mapping[str, Mapping[str, Record]], view_distance_m: float = 1.0
            ) -> list[str]:
    """The comparison as markdown lines (rows in the order of ``after``)."""
    lines = ["| row | episodes | SR before | SR after | SR change (points) | SPL before | "
             "SPL after | SPL change (relative) | planning % before | planning % after | "
             "steps detection -> STOP, median before | after |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    shares: dict[str, float] = {}
    pooled: dict[str, list[bool]] = {}
    outside: list[tuple[str, str, float]] = []
    for row, a_recs in after.items():
        b_recs = before.get(row, {})
        ids = sorted(set(a_recs) & set(b_recs))
        if not ids:
            lines.append(f"| {row} | 0 | – | – | – | – | – | – | – | – | – | – |")
            continue
        a = [a_recs[i] for i in ids]
        b = [b_recs[i] for i in ids]
        sr_a = [float(r["success"]) for r in a]
        sr_b = [float(r["success"]) for r in b]
        d, lo, hi = paired_bootstrap_difference(sr_a, sr_b)
        spl = paired_bootstrap_ratio([r["spl"] for r in a], [r["spl"] for r in b])
        plan_a = float(np.mean([r.get("failure") == "planning" for r in a]))
        plan_b = float(np.mean([r.get("failure") == "planning" for r in b]))
        shares[row] = plan_a
        for r in a:
            pooled.setdefault(str(r["goal"]), []).append(r.get("failure") == "planning")
            outside += [(row, str(r["episode_id"]), m) for m in stops_outside(r,
                                                                              view_distance_m)]
        steps_a = [s for s in map(steps_to_stop, a) if s is not None]
        steps_b = [s for s in map(steps_to_stop, b) if s is not None]
        lines.append(
            f"| {row} | {len(ids)} | {_pct(float(np.mean(sr_b)))} | {_pct(float(np.mean(sr_a)))}"
            f" | {100 * d:+.1f} [{100 * lo:+.1f}, {100 * hi:+.1f}] | "
            f"{_pct(float(np.mean([r['spl'] for r in b])))} | "
            f"{_pct(float(np.mean([r['spl'] for r in a])))} | "
            + (f"{100 * spl.estimate:+.1f}% [{100 * spl.low:+.1f}, {100 * spl.high:+.1f}]"
               if math.isfinite(spl.estimate) else "–")
            + f" | {_pct(plan_b)} | {_pct(plan_a)} | {_median(steps_b)} | {_median(steps_a)} |")
    lines += ["", "Planning failures of the after-run by what ended them (% of its episodes):",
              ""]
    for row, a_recs in after.items():
        recs = list(a_recs.values())
        causes = Counter(planning_cause(r) for r in recs if r.get("failure") == "planning")
        parts = ", ".join(f"{c} {100 * n / len(recs):.1f}"
                          for c, n in sorted(causes.items(), key=lambda kv: (-kv[1], kv[0])))
        lines.append(f"- {row}: {parts or 'none'}")
    gow = shares.get("gow")
    if gow is not None:
        above = [r for r, s in shares.items() if r != "gow" and s > gow + 1e-12]
        lines += ["", f"Rows above GoW's planning share ({_pct(gow)}%): "
                  + (", ".join(f"{r} ({_pct(shares[r])}%)" for r in above) or "none") + "."]
    lines += ["", "Planning failures by goal category, pooled over the after-run's rows:", "",
              "| goal | runs | planning failure % |", "|---|---|---|"]
    for goal, flags in sorted(pooled.items(), key=lambda kv: -float(np.mean(kv[1]))):
        lines.append(f"| {goal} | {len(flags)} | {_pct(float(np.mean(flags)))} |")
    lines += ["", f"STOPs by the agent's own rule beyond d_s ({view_distance_m:g} m) of its "
              f"mapped hypothesis: {len(outside)}"
              + (": " + ", ".join(f"{r} {e} {m:.2f} m" for r, e, m in outside[:10])
                 if outside else ".")]
    other = Counter((row, str(r["end_reason"])) for row, recs in after.items()
                    for r in recs.values() if r.get("stopped")
                    and r["end_reason"] != StopReason.AT_GOAL)
    lines.append("STOPs with steps left that the stop rule did not make: "
                 + (", ".join(f"{row} {reason!r} {n}" for (row, reason), n in
                              sorted(other.items())) or "none") + ".")
    return lines


def identical(before: Mapping[str, Mapping[str, Record]],
              after: Mapping[str, Mapping[str, Record]]) -> list[str]:
    """Per row, how many paired records are the same field by field: every field both hold
    (a field the older records lack, such as ``goal_first_step``, is new, not changed), the
    timings aside (:func:`esc.eval.record.differing_fields`). Markdown lines."""
    from esc.eval.record import TIMINGS, differing_fields

    lines = []
    for row, a_recs in after.items():
        b_recs = before.get(row, {})
        ids = sorted(set(a_recs) & set(b_recs))
        differ = {}
        for i in ids:
            a, b = a_recs[i], b_recs[i]
            shared = set(a) & set(b)
            diff = differing_fields({k: a[k] for k in shared}, {k: b[k] for k in shared},
                                    TIMINGS)
            if diff:
                differ[i] = diff
        lines.append(f"- {row}: {len(ids) - len(differ)} of {len(ids)} identical"
                     + ("; differing: " + "; ".join(f"{i} ({', '.join(d[:5])})"
                                                  for i, d in list(differ.items())[:10])
                        if differ else ""))
    return lines
