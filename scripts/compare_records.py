"""Compare two ``esc eval`` results folders record by record, field by field and in key order,
timings aside: the check that a refactoring left behaviour unchanged (issue 22).

    python scripts/compare_records.py results/before results/after

Exits 1 when any record differs or is missing.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from esc.eval.record import TIMINGS, differing_fields


def main(argv: list[str]) -> int:
    """Print how many records are identical; list the fields of those that are not."""
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    a, b = (Path(p) / "episodes" for p in argv)
    paths = sorted(a.glob("*/*.json"))
    diffs: dict[str, list[str]] = {}
    for pa in paths:
        pb = b / pa.parent.name / pa.name
        if not pb.exists():
            diffs[f"{pa.parent.name}/{pa.stem}"] = ["missing"]
            continue
        ra, rb = json.loads(pa.read_text()), json.loads(pb.read_text())
        bad = differing_fields(ra, rb)
        if not bad and [k for k in ra if k not in TIMINGS] != [k for k in rb if k not in TIMINGS]:
            bad = ["key order"]
        if bad:
            diffs[f"{pa.parent.name}/{pa.stem}"] = bad
    print(f"{len(paths)} records compared: {len(paths) - len(diffs)} identical in every field "
          f"except {sorted(TIMINGS)}; {len(diffs)} differ")
    for name, bad in diffs.items():
        print(f"  {name}: {', '.join(bad)}")
    return 1 if diffs or not paths else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
