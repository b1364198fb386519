"""The rows of esc eval (method@prior), the oracle prior, and esc paper end to end."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from helpers import esc_cli

from esc.eval.rows import Row, parse_row
from esc.reasoning.oracle import oracle_scores


def test_rows_name_a_method_and_optionally_a_prior() -> None:
    assert parse_row("gow") == Row("gow")
    assert parse_row("esc@uniform") == Row("esc", "uniform")
    assert parse_row(" esc-room@oracle ").name == "esc-room@oracle"
    truth = parse_row("esc+truth-rooms@oracle")
    assert truth.truth_rooms and truth.method == "esc" and truth.name == "esc+truth-rooms@oracle"
    with pytest.raises(ValueError, match="reads rooms"):
        parse_row("gow+truth-rooms")
    with pytest.raises(ValueError, match="unknown method 'magic'"):
        parse_row("magic")
    with pytest.raises(ValueError, match="random-frontier reads no prior"):
        parse_row("random-frontier@oracle")
    with pytest.raises(ValueError, match="unknown prior backend 'nope'"):
        parse_row("esc@nope")


def test_rows_with_a_prior_are_read_back_from_their_records(tmp_path: Path) -> None:
    """esc eval files esc@oracle under a safe folder name; esc paper reads it from there."""
    import argparse
    import json

    from esc.commands.paper import _records
    from esc.eval.store import RecordStore
    from esc.sim.episodes import load_split

    ep = load_split("smoke")[0]
    store = RecordStore(tmp_path, {"split": "smoke"})
    store.put({"episode_id": ep.episode_id, "method": "esc@oracle", "success": True})
    args = argparse.Namespace(split="smoke", every=1, episodes=None)
    got = _records(tmp_path, ("esc@oracle", "esc"), args)
    assert [r["episode_id"] for r in got["esc@oracle"]] == [ep.episode_id] and got["esc"] == []
    assert json.loads(next((tmp_path / "episodes").glob("*/*.json")).read_text())["success"]


def test_oracle_prior_is_the_catalogs_placement() -> None:
    rooms = oracle_scores("toilet", ["bathroom", "kitchen", "attic"], "room")
    assert rooms[0] == 1.0 and rooms[1] == 0.0 and rooms[2] == 0.0  # attic: not in the houses
    objects = oracle_scores("toilet", ["sink", "bed", "toilet", "spaceship"], "object")
    assert objects[0] > objects[1] and objects[2] == 1.0 and objects[3] == 0.0
    with pytest.raises(ValueError, match="'unicorn' is not an object of the simulator"):
        oracle_scores("unicorn", ["bathroom"], "room")


def test_soft_oracle_keeps_the_ranking_without_certainty() -> None:
    from esc.reasoning.backend import PRIORS
    from esc.reasoning.config import ReasoningConfig

    soft = PRIORS.get("oracle-soft").from_config(ReasoningConfig())
    rooms = soft.score("toilet", ["bathroom", "kitchen", "attic"], "room")
    np.testing.assert_allclose(rooms, [0.9, 0.1, 0.1])  # 1 -> 0.9, 0 -> 0.1
    sharp = oracle_scores("toilet", ["sink", "bed", "toilet"], "object")
    objects = soft.score("toilet", ["sink", "bed", "toilet"], "object")
    np.testing.assert_allclose(objects, 0.1 + 0.8 * sharp)
    assert list(np.argsort(objects)) == list(np.argsort(sharp))
    assert parse_row("esc@oracle-soft").name == "esc@oracle-soft"


def test_report_only_reads_the_committed_ledger_too(tmp_path: Path) -> None:
    """A fresh clone has the ledger and no results folder: the table comes from the ledger;
    where both hold an episode, the results folder's record is the one read."""
    import argparse

    from esc.commands.paper import _eval, _records
    from esc.eval.store import Ledger, RecordStore
    from esc.sim.episodes import load_split

    a, b = (e.episode_id for e in load_split("smoke")[:2])
    ledger = Ledger(tmp_path / "records" / "smoke-paper-onehot", {"split": "smoke"})
    for ep, spl in ((a, 0.25), (b, 0.5)):
        ledger.put({"episode_id": ep, "method": "esc@oracle", "success": True, "spl": spl})
    args = argparse.Namespace(split="smoke", every=1, episodes=None, out=str(tmp_path / "out"),
                              noise="paper", report_only=True, ledger=str(tmp_path / "records"),
                              approach="paper-v1")  # the committed ledgers' approach
    folder = _eval(args, ("esc@oracle",), "onehot")
    assert not folder.exists()
    got = _records(folder, ("esc@oracle", "gow"), args)
    assert [(r["episode_id"], r["spl"]) for r in got["esc@oracle"]] == [(a, 0.25), (b, 0.5)]
    assert got["gow"] == []
    RecordStore(folder, {"split": "smoke"}).put(
        {"episode_id": b, "method": "esc@oracle", "success": False, "spl": 0.0})
    got = _records(folder, ("esc@oracle",), args)
    assert [(r["episode_id"], r["spl"]) for r in got["esc@oracle"]] == [(a, 0.25), (b, 0.0)]
    from esc.commands import UserError

    nowhere = argparse.Namespace(**{**vars(args), "out": str(tmp_path / "no-out"),
                                    "ledger": str(tmp_path / "no-records")})
    with pytest.raises(UserError, match=r"nothing recorded in .* or in the ledger .*no-records"):
        _eval(nowhere, ("esc@oracle",), "onehot")


def test_table2_splits_the_failures_and_names_an_unknown_row(tmp_path: Path) -> None:
    """Each row's failure classes are % of all its episodes; a row that table 2 lacks is an
    error that lists the rows, not a silently shorter table."""
    import argparse

    from esc.commands import UserError
    from esc.commands.paper import _failure_shares, table2
    from esc.eval.store import Ledger
    from esc.sim.episodes import load_split

    recs = [{"failure": "planning"}, {"failure": None}, {"failure": "detection"},
            {"failure": "planning"}]
    assert _failure_shares(recs) == [0.0, 25.0, 50.0]
    assert _failure_shares([]) == [0.0, 0.0, 0.0]
    eps = [e.episode_id for e in load_split("smoke")[:2]]
    ledger = Ledger(tmp_path / "records" / "smoke-paper-onehot", {"split": "smoke"})
    for ep, failure in zip(eps, ("exploration", None), strict=True):
        ledger.put({"episode_id": ep, "method": "gow", "success": failure is None,
                    "spl": 0.5 * (failure is None), "softspl": 0.5, "failure": failure})
    args = argparse.Namespace(split="smoke", every=1, episodes=None, out=str(tmp_path / "out"),
                              noise="paper", report_only=True, ledger=str(tmp_path / "records"),
                              rows=["gow"], diagnostics=False, size="320x240", table="table2",
                              approach="paper-v1")
    lines = table2(args)
    assert "- GoW (no commonsense, closest frontier): 50.0 / 0.0 / 0.0" in lines, lines
    assert f"--rows gow --ledger {tmp_path / 'records'} --approach paper-v1`." in lines[2]
    with pytest.raises(UserError, match=r"no table 2 row esc\+truth-rooms .*need --diagnostics"):
        table2(argparse.Namespace(**{**vars(args), "rows": ["gow", "esc+truth-rooms"]}))


def test_paper_table5_runs_end_to_end_on_smoke(tmp_path: Path) -> None:
    out = tmp_path / "paper"
    # Every other smoke episode: 900-0 and 901-0 (900-1 spends the whole 500-step budget).
    args = ("paper", "table5", "--split", "smoke", "--every", "2", "--episodes", "2",
            "--workers", "1", "--size", "160x120", "--out", str(out))
    r = esc_cli(*args, timeout=900)
    assert r.returncode == 0, r.stderr[-3000:]
    table = (out / "table5-smoke-paper.md").read_text()
    rows = {line.split("|")[1].strip(): line.split("|") for line in table.splitlines()
            if line.startswith("| onehot") or line.startswith("| admm")}
    assert set(rows) == {"onehot", "admm"}
    for cells in rows.values():
        assert cells[2].strip() == "2"  # episodes
        assert "inferences" in cells[6]
    assert "| 27.8 | 13.7 | 24.1 | 0.25 |" in table  # the paper's one-hot row beside ours
    runs = sorted(p.name for p in (out / "runs").iterdir())
    assert runs == ["smoke-paper-admm-view-point", "smoke-paper-onehot-view-point"]
    again = esc_cli(*args, timeout=300)
    assert again.returncode == 0 and "resuming: 2 of 2" in again.stdout  # nothing re-run
    only = esc_cli("paper", "table5", "--split", "smoke", "--every", "2", "--episodes", "2",
                   "--out", str(tmp_path / "nothing"), "--report-only", timeout=120)
    assert only.returncode != 0 and "nothing recorded in" in only.stderr
    only = esc_cli(*args, "--report-only", timeout=120)
    assert only.returncode == 0 and "resuming" not in only.stdout and "| onehot | 2 |" in \
        only.stdout
