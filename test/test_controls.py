"""The knowledge-free controls of a prior: constant (its median) and shuffled (its scores on
the wrong labels)."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from helpers import esc_cli

from esc.eval.rows import parse_row
from esc.perception.prompts import MP3D_OBJECTS, ROOMS
from esc.reasoning.backend import PRIORS, PriorError
from esc.reasoning.config import ReasoningConfig
from esc.reasoning.controls import constant_scores, goal_seed, shuffled_scores
from esc.reasoning.service import PriorService

OBJECTS = [o for o in MP3D_OBJECTS if o != "toilet"]


def _cfg(tmp_path: Path, **kw: object) -> ReasoningConfig:
    return dataclasses.replace(ReasoningConfig(), cache_dir=str(tmp_path), **kw)


def _scores(cfg: ReasoningConfig, goal: str, cands: list[str], kind: str) -> np.ndarray:
    r = PriorService(cfg).table(goal, cands, kind)
    assert r.candidates == cands
    return np.array(r.scores)


@pytest.mark.parametrize(("goal", "kind", "cands"), [("toilet", "object", OBJECTS),
                                                     ("bed", "room", list(ROOMS))])
def test_controls_keep_the_run_priors_median_or_multiset(tmp_path: Path, goal: str, kind: str,
                                                         cands: list[str]) -> None:
    for inner in ("oracle", "embedding"):
        run = _scores(_cfg(tmp_path, backend=inner), goal, cands, kind)
        const = _scores(_cfg(tmp_path, backend="constant", control_of=inner), goal, cands,
                        kind)
        shuf = _scores(_cfg(tmp_path, backend="shuffled", control_of=inner), goal, cands, kind)
        assert np.allclose(const, np.median(run))  # the level stays, the ranking goes
        assert sorted(shuf.tolist()) == pytest.approx(sorted(run.tolist()))  # the multiset
        assert not np.allclose(shuf, run)  # ... on other labels
        again = _scores(_cfg(tmp_path, backend="shuffled", control_of=inner), goal, cands,
                        kind)
        assert np.array_equal(shuf, again)  # a fixed permutation per goal and kind


def test_the_permutation_depends_on_goal_and_kind_only() -> None:
    a = np.arange(20, dtype=float) / 20
    assert np.array_equal(shuffled_scores(a, "toilet", "object"),
                          shuffled_scores(a, "toilet", "object"))
    assert not np.array_equal(shuffled_scores(a, "toilet", "object"),
                              shuffled_scores(a, "bed", "object"))
    assert goal_seed("toilet", "room") != goal_seed("toilet", "object")
    assert constant_scores([]).size == 0


def test_a_control_of_a_control_is_refused(tmp_path: Path) -> None:
    with pytest.raises(PriorError, match="itself a control"):
        PRIORS.get("shuffled").from_config(_cfg(tmp_path, backend="shuffled",
                                                control_of="constant"))


def test_rows_and_command_line(tmp_path: Path) -> None:
    assert parse_row("esc@shuffled").prior == "shuffled"
    assert parse_row("esc-room@constant").name == "esc-room@constant"
    proc = esc_cli("prior", "--goal", "toilet", "--kind", "room", "--backend", "shuffled",
                   "--control-of", "oracle", "--cache-dir", str(tmp_path), "--json")
    assert proc.returncode == 0, proc.stderr
    obj = json.loads(proc.stdout.strip().splitlines()[-1])
    assert obj["backend"] == "shuffled" and obj["model"] == "oracle"
    oracle = PriorService(_cfg(tmp_path, backend="oracle")).table("toilet", list(ROOMS), "room")
    assert sorted(obj["scores"].values()) == pytest.approx(sorted(oracle.scores))


def test_oracle_estimate_command(tmp_path: Path) -> None:
    out = tmp_path / "t.json"
    proc = esc_cli("oracle", "estimate", "--houses", "3", "--out", str(out), "--json")
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(out.read_text())
    assert doc["format"] == "esc-oracle-table" and doc["houses"] == 3
    assert doc["seeds"] == [50_000, 50_002] and "toilet" in doc["scores"]
    bad = esc_cli("oracle", "estimate", "--houses", "3", "--first-seed", "1000", "--out",
                  str(out))
    assert bad.returncode == 2 and "overlap a split" in bad.stderr
