"""Episode runs per hour of this checkout's in-process evaluation against an older commit's,
in the same run, on the same episodes, and whether every record comes out the same.

    python scripts/bench_against_commit.py 8582b57 --split small-val --old-split val \
        --every 20 --episodes 4 --rows gow,esc@uniform,esc,random-frontier

The old commit is checked out into a temporary git worktree and run from its own ``src``
with this checkout's virtual environment. Each episode's rows run in one child process per
tree (as ``esc eval`` runs them in a worker: one episode's rows together), the two trees
alternating which goes first, so slow drift of the machine falls on both. Records are
compared field by field, except the timings (``wall_s``, ``solve_ms``) and the fields the old
code did not write. A benchmark, not a test: it prints figures.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CHILD = r"""
import json, sys, time
from esc.eval.inproc import EvalSettings, InprocRunner
from esc.sim.episodes import load_split
split, ids, rows, out = sys.argv[1], sys.argv[2].split(","), sys.argv[3].split(","), sys.argv[4]
eps = {e.episode_id: e for e in load_split(split)}
runner = InprocRunner(EvalSettings())
try:
    from esc.eval.inproc import cache_friendly
    rows = cache_friendly(rows)
except ImportError:
    pass
recs = []
t0 = time.perf_counter()
for i in ids:
    for m in rows:
        recs.append(runner.run(eps[i], m, split))
seconds = time.perf_counter() - t0
runner.close()
json.dump({"seconds": seconds, "records": recs}, open(out, "w"))
"""


def _run(src: Path, split: str, ids: list[str], rows: list[str]) -> dict:
    with tempfile.NamedTemporaryFile(suffix=".json", delete=False) as f:
        out = Path(f.name)
    env = {"PYTHONPATH": str(src), "PATH": str(Path(sys.executable).parent),
           "HF_HUB_OFFLINE": "1", "OMP_NUM_THREADS": "1"}
    subprocess.run([sys.executable, "-c", CHILD, split, ",".join(ids), ",".join(rows),
                    str(out)], env=env, check=True, stdout=subprocess.DEVNULL)
    data = json.loads(out.read_text())
    out.unlink()
    return data


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("commit")
    ap.add_argument("--split", default="small-val", help="this checkout's split")
    ap.add_argument("--old-split", default="val", help="the same split's name in the commit")
    ap.add_argument("--every", type=int, default=20)
    ap.add_argument("--episodes", type=int, default=4)
    ap.add_argument("--rows", default="gow,esc@uniform,esc,random-frontier")
    args = ap.parse_args()
    sys.path.insert(0, str(ROOT / "src"))
    from esc.eval.record import TIMINGS, differing_fields
    from esc.sim.episodes import load_split

    ids = [e.episode_id for e in load_split(args.split)[::args.every][:args.episodes]]
    rows = [r for r in args.rows.split(",") if r]
    wt = Path(tempfile.mkdtemp(prefix="esc-ref-"))
    subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(wt),
                    args.commit], check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)
    spent = {"old": [], "new": []}
    same = differ = 0
    try:
        for n, i in enumerate(ids):
            order = ("old", "new") if n % 2 == 0 else ("new", "old")
            got = {}
            for name in order:
                src = wt / "src" if name == "old" else ROOT / "src"
                split = args.old_split if name == "old" else args.split
                got[name] = _run(src, split, [i], rows)
                spent[name].append(got[name]["seconds"])
            old = {r["method"]: r for r in got["old"]["records"]}
            for r in got["new"]["records"]:
                o = old[r["method"]]
                bad = differing_fields(o, r, (*TIMINGS, "split"))
                if bad:
                    differ += 1
                    print(f"  DIFFERENT {i} {r['method']}: {', '.join(bad[:5])}")
                else:
                    same += 1
            print(f"  {i}: old {spent['old'][-1]:.0f} s, new {spent['new'][-1]:.0f} s "
                  f"({spent['old'][-1] / spent['new'][-1]:.2f}x)", flush=True)
    finally:
        subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(wt)],
                       check=False)
    runs = len(ids) * len(rows)
    ratio = sum(spent["old"]) / sum(spent["new"])
    med = statistics.median(a / b for a, b in zip(spent["old"], spent["new"], strict=True))
    print(f"runs per hour: {args.commit} {3600 * runs / sum(spent['old']):.1f}, this checkout "
          f"{3600 * runs / sum(spent['new']):.1f} ({ratio:.2f}x; median over episodes "
          f"{med:.2f}x); {same} of {runs} records identical")
    print(json.dumps({"commit": args.commit, "runs": runs, "identical": same,
                      "different": differ, "speedup_total": round(ratio, 3),
                      "speedup_median_episode": round(med, 3)}))
    return 0 if differ == 0 else 1


if __name__ == "__main__":
    raise SystemExit(main())
