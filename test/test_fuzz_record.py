"""esc bench fuzz's record (esc.commands.fuzz): a crash is an abnormal exit or a node gone
while the graph was up, never a node that stopped with the graph; tracebacks are found;
the summary counts crashes by node and by cause. No ROS needed."""

from __future__ import annotations

from typing import Any

import pytest

from esc.commands.fuzz import classify, last_traceback, parse_seeds, summarize, summary_line


@pytest.mark.parametrize(("code", "gone_at", "t_stop", "had_pid", "crash", "cause"), [
    (0, None, None, True, False, ""),  # alive to the end, status 0
    (0, 12.0, 11.0, True, False, ""),  # stopped with the graph: an ending, not a crash
    (0, 10.0, 11.0, True, True, "gone at status 0 while the graph was up"),
    (0, 10.0, None, True, True, "gone at status 0 while the graph was up"),
    (-11, 12.0, 11.0, True, True, "killed by SIGSEGV"),  # abnormal, even while stopping
    (-6, None, None, True, True, "killed by SIGABRT"),
    (1, 12.0, 11.0, True, True, "exit status 1"),
    (3, 12.0, 11.0, True, True, "exit status 3"),  # the clean-up bound fired
    (None, 10.0, None, True, True, "gone while the graph was up (exit status not reported)"),
    (None, None, None, False, True, "not running when the fuzz began"),
])
def test_a_crash_is_an_abnormal_exit_or_a_node_gone_while_the_graph_was_up(
        code: int | None, gone_at: float | None, t_stop: float | None, had_pid: bool,
        crash: bool, cause: str) -> None:
    assert classify(code, gone_at, t_stop, had_pid) == (crash, cause)


def test_the_last_traceback_of_a_node_is_found_with_its_exception_line() -> None:
    lines = ["[INFO] up", "Traceback (most recent call last):", '  File "x.py", line 1',
             "KeyError: 'a'", "[INFO] still up",
             "Exception ignored in: <function Future.__del__ at 0x1>",
             "Traceback (most recent call last):", '  File "task.py", line 56, in __del__',
             "AttributeError: 'Task' object has no attribute '_exception'", "[INFO] bye"]
    assert last_traceback(lines) == lines[5:9]
    assert last_traceback(["[INFO] all good"]) == []


def test_seeds_are_ranges_or_lists() -> None:
    assert parse_seeds("0-3,7") == [0, 1, 2, 3, 7]
    assert parse_seeds("5") == [5]
    for bad in ("", "3-1", "a", "1-b"):
        with pytest.raises(ValueError):
            parse_seeds(bad)


def _run(seed: int, crashed: dict[str, str], ended: bool = False) -> dict[str, Any]:
    nodes = {n: {"crash": n in crashed, "cause": crashed.get(n, ""), "traceback":
                 ["Traceback (most recent call last):", "X: y"] if n in crashed else []}
             for n in ("planner_node", "mapping_node")}
    return {"seed": seed, "nodes": nodes, "crashes": len(crashed), "completed": not crashed,
            "success": not crashed and seed % 2 == 0,
            "ended_during_fuzz": ended, "sent_total": 100, "log": f"/tmp/{seed}.log"}


def test_the_summary_counts_crashes_by_node_and_by_cause() -> None:
    runs = [_run(0, {}), _run(1, {"planner_node": "killed by SIGSEGV"}),
            _run(2, {"planner_node": "exit status 1", "mapping_node": "exit status 1"}),
            _run(3, {}, ended=True)]
    s = summarize(runs)
    assert s["runs"] == 4 and s["crashes"] == 3 and s["runs_with_a_crash"] == 2
    assert s["crashes_by_node"] == {"planner_node": 2, "mapping_node": 1}
    assert s["crashes_by_cause"] == {"killed by SIGSEGV": 1, "exit status 1": 2}
    assert s["ended_during_fuzz"] == 1 and s["completed_afterwards"] == 2
    assert s["succeeded_afterwards"] == 1
    assert s["logs"] == ["/tmp/1.log", "/tmp/2.log"] and s["tracebacks"] == 3
    line = summary_line(s)
    assert "crashes 3 (by node: planner_node 2, mapping_node 1;" in line
    assert "graph stopped during the fuzz 1" in line
    assert "crashes 0 (by node: none; by cause: none)" in summary_line(summarize([_run(0, {})]))


def test_a_launcher_that_ends_before_the_graph_is_up_is_a_recorded_failure(
        tmp_path: Any) -> None:
    # A real `esc launch` that exits at once (its parameter file does not exist): the bench
    # fuzzes nothing, counts every node as not running, keeps the launcher's log and says so,
    # instead of failing on the gone launcher's process (seen once under load, issue 31).
    from esc.commands.fuzz import fuzz_graph

    rec = fuzz_graph("smoke/901-1", "picture", tmp_path / "missing.yaml", 201, 10, 0, 60.0,
                     None, keep_dir=tmp_path / "kept")
    assert rec["fuzzed"] is False and rec["launcher_status"] == 2
    assert rec["crashes"] == len(rec["nodes"]) == 5
    assert {n["cause"] for n in rec["nodes"].values()} == {"not running when the fuzz began"}
    kept = (tmp_path / "kept").glob("seed-0-*.log")
    log = next(kept).read_text()
    assert rec["log"] and "cannot read parameter file" in log, log
