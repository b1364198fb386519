"""Does a prior point the search towards the goal? Paired distances of the chosen frontiers to
the goal, from a ledger (docs/records/README.md), read at the decision level (issue 20).

SR and SPL mix the frontier choices with what follows them (detection, the last metres). This
reads the choices alone: for each episode and row, the distance (m) from the **first** chosen
frontier to the closest goal object, and the **mean** over all its choices
(``frontier_object_distances_m`` of the records; unreachable ones, recorded as inf, are left
out). A row pair is compared on the episodes both have, with a paired bootstrap of the mean
difference (5000 resamples, seed 0, 95% interval); negative: the first row's frontiers lie
closer to the goal.

    python scripts/choice_distances.py docs/records/val-paper-onehot
    python scripts/choice_distances.py LEDGER --pairs esc@oracle:esc@uniform,esc:esc@shuffled
"""

from __future__ import annotations

import argparse
import gzip
import json
import math
from pathlib import Path

import numpy as np

DEFAULT_PAIRS = ("esc@oracle:esc@uniform,esc:esc@shuffled,esc:esc@uniform,"
                 "esc@constant:esc@uniform,esc@shuffled:esc@uniform")
KEY = "frontier_object_distances_m"
RESAMPLES = 5000


def load(ledger: Path) -> dict[str, dict[str, dict]]:
    """Row name (``esc@oracle``) -> episode id -> record; a torn last line is skipped."""
    rows: dict[str, dict[str, dict]] = {}
    for path in sorted(ledger.glob("*.jsonl.gz")):
        recs: dict[str, dict] = {}
        with gzip.open(path, "rt") as fh:
            for line in fh:
                try:
                    r = json.loads(line)
                except json.JSONDecodeError:
                    continue
                recs[r["episode_id"]] = r
        if recs:
            rows[next(iter(recs.values()))["method"]] = recs
    return rows


def distances(record: dict) -> list[float]:
    """The finite chosen-frontier-to-goal distances of one record (m), in choice order."""
    return [float(x) for x in record.get(KEY) or [] if x is not None and math.isfinite(x)]


def paired(a: list[float], b: list[float], rng: np.random.Generator
           ) -> tuple[int, float, float, float]:
    """(n, mean of a - b, 2.5th and 97.5th percentile of its bootstrap) over finite pairs."""
    x, y = np.asarray(a), np.asarray(b)
    keep = ~(np.isnan(x) | np.isnan(y))
    d = x[keep] - y[keep]
    if len(d) == 0:
        return 0, math.nan, math.nan, math.nan
    means = d[rng.integers(0, len(d), (RESAMPLES, len(d)))].mean(axis=1)
    return len(d), float(d.mean()), float(np.percentile(means, 2.5)), float(
        np.percentile(means, 97.5))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("ledger", type=Path, help="a ledger folder of .jsonl.gz rows")
    ap.add_argument("--pairs", default=DEFAULT_PAIRS,
                    help="comma-separated A:B row pairs (default: %(default)s)")
    args = ap.parse_args()
    rows = load(args.ledger)
    if not rows:
        ap.error(f"{args.ledger}: no records")
    episodes = sorted(set.intersection(*(set(r) for r in rows.values())))
    print(f"{len(episodes)} episodes in every one of {len(rows)} rows of {args.ledger}")
    print(f"{'row':<22} {'first (m)':>10} {'mean (m)':>10}  episodes with a choice")

    def first(rec: dict) -> float:
        d = distances(rec)
        return d[0] if d else math.nan

    def mean(rec: dict) -> float:
        d = distances(rec)
        return float(np.mean(d)) if d else math.nan

    for name in sorted(rows):
        f = [first(rows[name][e]) for e in episodes]
        m = [mean(rows[name][e]) for e in episodes]
        print(f"{name:<22} {np.nanmean(f):10.2f} {np.nanmean(m):10.2f}  "
              f"{int(np.sum(~np.isnan(f)))}")
    rng = np.random.default_rng(0)
    for pair in args.pairs.split(","):
        a, _, b = pair.partition(":")
        if a not in rows or b not in rows:
            print(f"{pair}: no such row")
            continue
        for label, fn in (("first", first), ("mean", mean)):
            n, d, lo, hi = paired([fn(rows[a][e]) for e in episodes],
                                  [fn(rows[b][e]) for e in episodes], rng)
            print(f"{label:<5} {a} - {b}: {d:+.2f} m [{lo:+.2f}, {hi:+.2f}], {n} episodes")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
