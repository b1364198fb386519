"""Paired comparisons of table 2's rows on the two halves of an ``--every 2`` sample.

    python scripts/sample_halves.py results/paper/runs/val-paper-onehot val

(the `small` benchmark's runs: its split is `small-val` now, and its oracle row `esc@oracle`
was the placement-weight oracle.)

The halves are every 4th episode of the split from the 1st and from the 3rd; printed with the
whole ``--every 2`` sample, to show how much a 50-episode figure moves between samples. A
pair whose rows are not recorded for every episode of a sample is named and skipped.
"""

from __future__ import annotations

import sys

from esc.eval.report import paired_bootstrap_ratio
from esc.eval.store import read_records
from esc.sim.episodes import load_split

PAIRS = (("esc", "gow"), ("esc", "random-frontier"), ("esc", "esc@shuffled"),
         ("esc", "esc@constant"), ("esc@oracle", "esc@uniform"),
         ("esc@oracle-weights", "esc@uniform"))


def main(folder: str, split: str) -> int:
    eps = load_split(split)
    samples = {"every 4th from the 1st": eps[0::4], "every 4th from the 3rd": eps[2::4],
               "every 2nd": eps[0::2]}
    methods = {m for pair in PAIRS for m in pair}  # each row's records read once
    by_method = {m: {r["episode_id"]: r for r in read_records(folder, m)} for m in methods}
    for name, sample in samples.items():
        ids = [e.episode_id for e in sample]
        print(f"{name}: {len(ids)} episodes")
        for a, b in PAIRS:
            missing = [m for m in (a, b) if any(i not in by_method[m] for i in ids)]
            if missing:
                print(f"  {a} over {b}: not every episode is recorded for "
                      f"{', '.join(missing)}")
                continue
            for key in ("success", "spl"):
                xa = [float(by_method[a][i][key]) for i in ids]
                xb = [float(by_method[b][i][key]) for i in ids]
                c = paired_bootstrap_ratio(xa, xb)
                higher = sum(x > y + 1e-9 for x, y in zip(xa, xb, strict=True))
                lower = sum(x < y - 1e-9 for x, y in zip(xa, xb, strict=True))
                print(f"  {a} over {b}, {key}: {100 * c.estimate:+.1f}% "
                      f"[{100 * c.low:+.1f}, {100 * c.high:+.1f}]; means "
                      f"{100 * sum(xa) / len(xa):.1f} vs {100 * sum(xb) / len(xb):.1f}; "
                      f"higher in {higher}, lower in {lower}, equal in "
                      f"{len(ids) - higher - lower}")
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    sys.exit(main(sys.argv[1], sys.argv[2]))
