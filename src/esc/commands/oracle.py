"""``esc oracle estimate``: the calibrated oracle table, by Monte Carlo on unused houses."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from esc.commands import UserError, emit_json


def cmd_oracle_estimate(args: argparse.Namespace) -> int:
    """Estimate the co-occurrence table (esc.sim.cooccurrence) and write it."""
    import numpy as np

    from esc.reasoning.oracle import oracle_scores
    from esc.sim.cooccurrence import ORACLE_SEEDS, write_table
    from esc.sim.episodes import SPLITS

    if args.houses < 1:
        raise UserError("--houses must be at least 1")
    first = args.first_seed if args.first_seed is not None else ORACLE_SEEDS.start
    seeds = list(range(first, first + args.houses))
    used = {s for spec in SPLITS.values() if spec.profile == args.profile for s in spec.seeds}
    if used & set(seeds):
        raise UserError(f"seeds {first}..{seeds[-1]} overlap a split's houses; the oracle is "
                        "estimated on houses no split uses")

    def progress(i: int, n: int) -> None:
        if i % 20 == 0 or i == n:
            print(f"\r  houses {i}/{n}", end="", flush=True, file=sys.stderr)

    out = Path(args.out)
    doc = write_table(out, seeds, args.profile, args.d_object, progress=progress)
    print(file=sys.stderr)
    scores = doc["scores"]
    n_obj = sum(len(t["object"]) for t in scores.values())
    agree = total = 0
    for goal, t in scores.items():  # which side of 0.5 the placement weights fall on
        labels = sorted(t["object"])
        w = oracle_scores(goal, labels, "object")
        for lab, wv in zip(labels, w, strict=True):
            c = t["object"][lab]
            if abs(c - 0.5) > 1e-9 and abs(wv - 0.5) > 1e-9:
                total += 1
                agree += int((c > 0.5) == (wv > 0.5))
    print(f"wrote {out}: {doc['houses']} {args.profile} houses (seeds {seeds[0]}..{seeds[-1]}), "
          f"{len(scores)} goals, {n_obj} object entries, {doc['estimated_s']:.0f} s")
    for goal in [g for g in ("toilet", "bed", "tv_monitor") if g in scores]:
        obj = sorted(scores[goal]["object"].items(), key=lambda kv: -kv[1])
        room = sorted(scores[goal]["room"].items(), key=lambda kv: -kv[1])
        print(f"  {goal}: objects " + ", ".join(f"{k} {v:.2f}" for k, v in obj[:3]) + " … "
              + ", ".join(f"{k} {v:.2f}" for k, v in obj[-2:]) + "; rooms "
              + ", ".join(f"{k} {v:.2f}" for k, v in room[:2]))
    share = agree / total if total else float("nan")
    print(f"  oracle-weights on the same side of 0.5 as this table: {agree} of {total} object "
          f"entries ({100 * share:.0f}%)")
    if args.json:
        emit_json({"path": str(out), "houses": doc["houses"], "goals": len(scores),
                   "object_entries": n_obj, "weights_agree": agree, "weights_compared": total,
                   "seconds": doc["estimated_s"],
                   "median_object_score": float(np.median([v for t in scores.values()
                                                           for v in t["object"].values()]))})
    return 0
