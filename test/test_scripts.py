"""The analysis scripts of scripts/ on literal records: compare_records (issue 22's behaviour
check) and choice_distances (issue 20's decision-level read-out)."""

from __future__ import annotations

import gzip
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))

import choice_distances  # noqa: E402


def _run(script: str, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, str(ROOT / "scripts" / script), *args],
                          capture_output=True, text=True, timeout=60, check=False)


def _results(folder: Path, records: dict[str, dict]) -> Path:
    for name, rec in records.items():
        method, _, episode = name.partition("/")
        (folder / "episodes" / method).mkdir(parents=True, exist_ok=True)
        (folder / "episodes" / method / f"{episode}.json").write_text(json.dumps(rec))
    return folder


def test_compare_records_ignores_timings_and_names_the_fields_that_differ(
        tmp_path: Path) -> None:
    rec = {"episode_id": "1-0", "spl": 0.5, "steps": 40, "wall_s": 3.0, "solve_ms": [1.0]}
    a = _results(tmp_path / "a", {"esc/1-0": rec, "gow/1-0": rec})
    b = _results(tmp_path / "b", {"esc/1-0": {**rec, "wall_s": 9.0, "solve_ms": [7.0]},
                                  "gow/1-0": {**rec, "steps": 41}})
    r = _run("compare_records.py", str(a), str(b))
    assert r.returncode == 1
    assert "2 records compared: 1 identical" in r.stdout and "gow/1-0: steps" in r.stdout
    same = _run("compare_records.py", str(a), str(a))
    assert same.returncode == 0 and "0 differ" in same.stdout
    reordered = _results(tmp_path / "c", {"esc/1-0": dict(reversed(list(rec.items()))),
                                          "gow/1-0": rec})
    assert "esc/1-0: key order" in _run("compare_records.py", str(a), str(reordered)).stdout


def _ledger(folder: Path, rows: dict[str, list[list[float]]]) -> Path:
    folder.mkdir()
    for method, per_episode in rows.items():
        with gzip.open(folder / f"{method.replace('@', '_')}.jsonl.gz", "wt") as fh:
            for i, dists in enumerate(per_episode):
                fh.write(json.dumps({"episode_id": f"{i}-0", "method": method,
                                     "frontier_object_distances_m": dists}) + "\n")
    return folder


def test_choice_distances_pairs_first_and_mean_choices_leaving_out_unreachable(
        tmp_path: Path) -> None:
    ledger = _ledger(tmp_path / "ledger", {
        "esc@oracle": [[2.0, 1.0], [4.0, math.inf], [3.0]],
        "esc@uniform": [[5.0, 3.0], [6.0], []]})  # episode 2: no choice, not paired
    rows = choice_distances.load(ledger)
    assert set(rows) == {"esc@oracle", "esc@uniform"}
    assert choice_distances.distances(rows["esc@oracle"]["1-0"]) == [4.0]  # inf left out
    n, d, lo, hi = choice_distances.paired([2.0, 4.0, 3.0], [5.0, 6.0, math.nan],
                                           np.random.default_rng(0))
    assert (n, d) == (2, pytest.approx(-2.5)) and lo <= d <= hi
    r = _run("choice_distances.py", str(ledger), "--pairs", "esc@oracle:esc@uniform")
    assert r.returncode == 0, r.stderr
    assert "first esc@oracle - esc@uniform: -2.50 m" in r.stdout  # (2-5 + 4-6) / 2
    assert "mean  esc@oracle - esc@uniform: -2.25 m" in r.stdout  # (1.5-4 + 4-6) / 2
