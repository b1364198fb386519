"""``esc bench decision|graph|latency|eval``: the printed summaries and the ``--json`` dicts of
hand-made results, the commands' argument checks, and the decision benchmark end to end on
two small hand-made decisions. (The figures themselves are measured, never asserted.)"""

from __future__ import annotations

import argparse
import json
import pickle
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from esc.commands import UserError
from esc.commands.bench import (
    cmd_bench_decision,
    cmd_bench_eval,
    cmd_bench_graph,
    cmd_bench_latency,
    format_decision,
    format_eval,
    format_graph,
    format_latency,
    format_latency_comparison,
)
from esc.eval.bench_runs import (
    DecisionBench,
    EpisodeTimes,
    EvalBench,
    GraphBench,
    decision_speed,
)
from esc.eval.decisions import DecisionCase, DecisionFileError, load_or_record, save_cases
from esc.planner.config import PlannerConfig

DECISION = DecisionBench(cases=458, grid_shape=(800, 800), resolution_m=0.05, repeat=3,
                         distance_stride=1, coarse_distance_stride=2,
                         ms_median={"reference": 47.49, "current": 4.13, "coarse": 2.68},
                         changed_choices={"reference": 0, "current": 0, "coarse": 35})


def test_decision_summary_is_the_documented_table() -> None:
    lines = format_decision(DECISION)
    assert lines[0] == ("whole decision (frontiers, path distances, groundings, solve) on 458 "
                        "recorded decisions, 800 x 800 cells at 5 cm, median of 3 runs each:")
    # docs/performance.md, `esc bench decision`
    assert lines[1:] == [
        "  reference (first implementation)                  47.49 ms  x   1.0  changed "
        "choices 0/458",
        "  current (distance_stride 1, the default)           4.13 ms  x  11.5  changed "
        "choices 0/458",
        "  with distance_stride 2                             2.68 ms  x  17.7  changed "
        "choices 35/458"]


def test_decision_json_keys_and_rounding() -> None:
    assert DECISION.as_json() == {
        "cases": 458, "distance_stride": 1, "reference_ms_median": 47.49,
        "coarse_distance_stride": 2, "coarse_ms_median": 2.68, "coarse_changed_choices": 35,
        "decision_ms_median": 4.13, "decision_ratio_to_reference": 0.087,
        "changed_choices": 0}


GRAPH = GraphBench(split="smoke", method="esc", width=320, height=240,
                   inproc=EpisodeTimes((10.0, 20.0), (100, 200)),
                   graph=EpisodeTimes((20.0, 40.0), (100, 200)),
                   long_episode="smoke/900-1", long_steps=500, long_wall_s=52.8,
                   rss_mib={"sim_bridge_node": 164.0, "perception_node": None})


def test_graph_summary_and_json() -> None:
    assert format_graph(GRAPH) == (
        "episodes per hour: graph 120.0 (5.0 steps/s), in-process 240.0 (10.0 steps/s): "
        "the graph at 50% of the in-process rate")
    assert GRAPH.as_json() == {
        "split": "smoke", "episodes": 2, "method": "esc", "size": "320x240",
        "inproc_episodes_per_hour": 240.0, "inproc_steps_per_s": 10.0,
        "inproc_wall_s_median": 15.0, "graph_episodes_per_hour": 120.0,
        "graph_steps_per_s": 5.0, "graph_wall_s_median": 30.0,
        "long_episode": {"episode": "smoke/900-1", "steps": 500, "wall_s": 52.8},
        "rss_mib_after_long_episode": {"sim_bridge_node": 164.0, "perception_node": None},
        "graph_ratio_to_inproc": 0.5}


EVAL = EvalBench(rows=("gow", "esc"), wall_s={"reference": (60.0, 40.0), "fast": (30.0, 40.0)},
                 steps={"reference": 1000, "fast": 1000}, identical=3, different=1)


def test_eval_summary_and_json() -> None:
    assert EVAL.runs == 4
    assert format_eval(EVAL) == (
        "runs per hour: reference 144.0, fast 205.7 (1.429x; median over episodes 1.5x); "
        "ms per step {'reference': 100.0, 'fast': 70.0}; 3 of 4 records identical")
    assert EVAL.as_json() == {
        "episodes": 2, "rows": ["gow", "esc"], "runs": 4, "identical": 3, "different": 1,
        "runs_per_hour": {"reference": 144.0, "fast": 205.7},
        "ms_per_step": {"reference": 100.0, "fast": 70.0}, "speedup_total": 1.429,
        "speedup_median_episode": 1.5}


def _latency(p50: float | None, p95: float, cpu_step: float, one: bool) -> dict[str, Any]:
    return {"one_process": one, "size": "640x480",
            "episode": {"episode_id": "114-6", "success": True, "spl": 0.3171, "steps": 387,
                        "reason": "stopped at the goal"},
            "frame_to_cmd_ms_p50": p50, "frame_to_cmd_ms_p95": p95, "control_hz": 9.4,
            "cpu_s": 82.0, "cpu_s_per_step": cpu_step,
            "drops": {"mapping_node": {"stale": 14}, "planner_node": {}},
            "nodes": {"mapping_node": {"rate_hz": 4.05, "latency_ms_p50": 35.0,
                                       "latency_ms_p95": 60.0, "processed": 240},
                      "planner_node": {"rate_hz": 9.4, "latency_ms_p50": p50,
                                       "latency_ms_p95": p95, "processed": 580}}}


def test_latency_summary() -> None:
    lines = format_latency(_latency(248.7, 371.1, 0.212, False))
    assert lines == [
        "frame -> first /cmd_vel on a map that includes it: p50 248.7 ms, p95 371.1 ms",
        "planner control rate (median of its 5 s periods): 9.4 Hz (target 1 / "
        "control_period_s, on simulated time)",
        "CPU time of the graph's processes: 82.0 s (0.212 s per simulator step)",
        "node                rate Hz   p50 ms   p95 ms  processed  drops",
        "mapping_node           4.05     35.0     60.0        240  stale 14",
        "planner_node            9.4    248.7    371.1        580  none",
        "episode 114-6: success=True spl=0.317 steps=387 (stopped at the goal)"]
    no_episode = {**_latency(None, 371.1, 0.212, False), "episode": None}
    assert format_latency(no_episode)[0].startswith("frame -> first /cmd_vel on a map that "
                                                    "includes it: p50 None ms")
    assert not format_latency(no_episode)[-1].startswith("episode")


def test_latency_comparison() -> None:
    a, b = _latency(248.7, 371.1, 0.212, False), _latency(303.3, 847.8, 0.197, True)
    assert format_latency_comparison(a, b) == (
        "one process against one per node (same run, same episode): frame->cmd p50 248.7 -> "
        "303.3 ms (1.22x), p95 371.1 -> 847.8 ms (2.28x), CPU per step 0.212 -> 0.197 s "
        "(0.93x)")
    assert "p50 None -> 303.3 ms (n/a)" in format_latency_comparison(
        _latency(None, 371.1, 0.212, False), b)


def _case(wall_col: int) -> DecisionCase:
    """A 10 m x 10 m map at 5 cm: a known 4 m square split by a wall with a door."""
    grid = np.full((200, 200), -1, np.int8)
    grid[60:140, 60:140] = 0
    grid[60:140, wall_col] = 100
    grid[95:105, wall_col] = 0
    return DecisionCase("x", "toilet", PlannerConfig(), grid, 0.05, (-5.0, -5.0),
                        (0.0, 0.0, 0.0), 0.18, 5, (), None, {}, {}, ())


def test_decision_speed_on_two_small_decisions() -> None:
    lines: list[str] = []
    r = decision_speed([_case(100), _case(110)], repeat=2, progress=lines.append)
    assert lines == ["  2/2 decisions"]
    assert r.cases == 2 and r.grid_shape == (200, 200) and r.repeat == 2
    assert set(r.ms_median) == {"reference", "current", "coarse"}
    assert all(v > 0 for v in r.ms_median.values())
    assert r.changed_choices["reference"] == 0 and r.changed_choices["current"] == 0


def _decision_args(path: Path, **kw: object) -> argparse.Namespace:
    args = {"decisions": str(path), "split": "smoke", "episodes": 1, "every": 1, "repeat": 1,
            "json": True, **kw}
    return argparse.Namespace(**args)


def test_bench_decision_command_on_recorded_decisions(tmp_path: Path,
                                                      capsys: pytest.CaptureFixture[str]
                                                      ) -> None:
    path = tmp_path / "decisions.pkl"
    save_cases([_case(100), _case(110)], path)
    assert cmd_bench_decision(_decision_args(path)) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == f"2 recorded decisions from {path}"
    assert out[2].startswith("whole decision (frontiers, path distances, groundings, solve) "
                             "on 2 recorded decisions, 200 x 200 cells at 5 cm, median of 1 ")
    assert [line.split()[0] for line in out[3:6]] == ["reference", "current", "with"]
    assert set(json.loads(out[-1])) == {
        "cases", "distance_stride", "reference_ms_median", "coarse_distance_stride",
        "coarse_ms_median", "coarse_changed_choices", "decision_ms_median",
        "decision_ratio_to_reference", "changed_choices"}


def test_bench_decision_refuses_a_bad_file(tmp_path: Path) -> None:
    path = tmp_path / "decisions.pkl"
    for bad in (b"not a pickle", b"", pickle.dumps({"format": -1})):
        path.write_bytes(bad)
        with pytest.raises(DecisionFileError):
            load_or_record(path, "smoke", 1, 1)
    with pytest.raises(UserError, match=r"--decisions .*decisions.pkl: .*delete it to record"):
        cmd_bench_decision(_decision_args(path))
    with pytest.raises(UserError, match="at least 1"):
        cmd_bench_decision(_decision_args(path, repeat=0))


def test_bench_commands_check_their_arguments() -> None:
    ev = {"split": "smoke", "every": 1, "episodes": 1, "rows": ["gow"], "json": False}
    with pytest.raises(UserError, match="at least 1"):
        cmd_bench_eval(argparse.Namespace(**{**ev, "episodes": 0}))
    with pytest.raises(UserError, match="--rows: unknown method 'nope'"):
        cmd_bench_eval(argparse.Namespace(**{**ev, "rows": ["gow", "nope"]}))
    gr = {"split": "smoke", "episodes": 1, "method": "esc", "size": "320x240",
          "long": "smoke/900-1", "json": False}
    with pytest.raises(UserError, match="--method: unknown method"):
        cmd_bench_graph(argparse.Namespace(**{**gr, "method": "nope"}))
    with pytest.raises(UserError, match="in-process only"):
        cmd_bench_graph(argparse.Namespace(**{**gr, "method": "esc@uniform"}))
    with pytest.raises(UserError, match="no such episode"):
        cmd_bench_graph(argparse.Namespace(**{**gr, "long": "smoke/nope"}))
    with pytest.raises(UserError, match="--size"):
        cmd_bench_graph(argparse.Namespace(**{**gr, "size": "big"}))
    la = {"width": 640, "height": 480, "seconds": 60.0, "episode": "smoke/901-1",
          "domain_id": 1, "log": None, "one_process": False, "json": False}
    with pytest.raises(UserError, match="at least 16"):
        cmd_bench_latency(argparse.Namespace(**{**la, "width": 8}))
    with pytest.raises(UserError, match="--seconds"):
        cmd_bench_latency(argparse.Namespace(**{**la, "seconds": 0.0}))
