"""Episodes end to end: in-process and through the ROS graph take the same decisions; reruns
repeat; the FindObject action's feedback and cancel; ``esc eval``."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from helpers import esc_cli, next_domain_id, wait_until

from esc.eval.inproc import EvalSettings, InprocRunner
from esc.eval.record import TIMINGS
from esc.planner.outcome import StopReason
from esc.sim.episodes import load_split

SHORT = "901-0"  # d0 1.3 m: about 25 steps
EPISODES = {e.episode_id: e for e in load_split("smoke")}
SAME = ("success", "steps", "stopped", "goal_ever_in_view", "stuck", "end_reason", "failure",
        "goal_detected")
CLOSE = ("spl", "softspl", "path_length_m", "d0_m")  # float32 in EpisodeMetrics


@pytest.fixture(scope="module")
def inproc() -> Any:
    runner = InprocRunner(EvalSettings())
    yield runner
    runner.close()


@pytest.fixture(scope="module")
def graph(tmp_path_factory: pytest.TempPathFactory) -> Any:
    from esc.eval.rosgraph import RosGraphRunner

    log = (tmp_path_factory.mktemp("graph") / "graph.log").open("w")
    runner = RosGraphRunner(EvalSettings(), domain_id=next_domain_id(), log=log)
    yield runner
    runner.close()
    log.close()


def test_inproc_rerun_gives_the_same_episode(inproc: Any) -> None:
    a = inproc.run(EPISODES[SHORT], "esc", "smoke")
    b = inproc.run(EPISODES[SHORT], "esc", "smoke")
    for timing in TIMINGS:
        a.pop(timing), b.pop(timing)
    assert a == b
    assert a["steps"] > 12 and a["goal_detected"]


@pytest.mark.ros
@pytest.mark.graph
def test_ros_graph_takes_the_same_decisions_as_inproc(inproc: Any, graph: Any) -> None:
    ep = EPISODES[SHORT]
    want = inproc.run(ep, "esc", "smoke")
    got = graph.run(ep, "esc", "smoke")
    assert {k: got[k] for k in SAME} == {k: want[k] for k in SAME}
    assert got["trajectory"] == want["trajectory"]
    for k in CLOSE:
        assert got[k] == pytest.approx(want[k], abs=1e-4), k
    assert got["goal_target_xy"] == pytest.approx(want["goal_target_xy"], abs=1e-4)
    again = graph.run(ep, "esc", "smoke")  # a rerun through the graph repeats it
    assert again["trajectory"] == got["trajectory"]


@pytest.mark.ros
@pytest.mark.graph
def test_find_object_feedback_and_cancel(graph: Any) -> None:
    from esc_interfaces.action import FindObject

    ep = EPISODES["900-1"]  # a long search
    graph.use_method("gow")
    graph.reset_episode("smoke", ep.episode_id)
    feedback: list[Any] = []
    goal = FindObject.Goal(object_name=ep.goal)
    handle = graph.send_goal(goal, feedback_callback=lambda m: feedback.append(m.feedback))
    assert handle.accepted
    assert wait_until(lambda: any(f.steps > 15 for f in feedback), 60.0), \
        "no feedback while searching"
    assert any(f.phase == "look_around" for f in feedback)
    graph.wait(handle.cancel_goal_async(), 30.0, "cancel")
    result = graph.wait(handle.get_result_async(), 30.0, "result")
    assert result.result.reason == StopReason.CANCELLED and not result.result.success
    # The robot stopped: ending the episode now, the simulator's own step count is the
    # planner's at the cancelled result and at most its stop (a zero Twist, which the lockstep
    # simulator counts as a step); a planner still driving would have stepped on.
    metrics = graph.stop_episode()
    assert metrics is not None, "no episode metrics after /sim/stop"
    assert result.result.steps <= metrics.steps <= result.result.steps + 1, \
        (metrics.steps, result.result.steps)


def test_esc_eval_cli_writes_the_results(tmp_path: Path) -> None:
    out = tmp_path / "eval"
    # 901-0, the short smoke episode (d0 1.3 m).
    r = esc_cli("eval", "--split", "smoke", "--episodes", "1", "--every", "3", "--offset", "2",
                "--methods", "gow,esc", "--graph", "inproc", "--out", str(out), "--json",
                "--ledger", str(tmp_path / "ledger"), timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    result = json.loads(r.stdout.strip().splitlines()[-1])
    # Another machine: no results folder, only the committed ledger; nothing runs again.
    again = esc_cli("eval", "--split", "smoke", "--episodes", "1", "--every", "3", "--offset",
                    "2", "--methods", "gow,esc", "--graph", "inproc", "--out",
                    str(tmp_path / "elsewhere"), "--json", "--no-pictures", "--ledger",
                    str(tmp_path / "ledger"), timeout=600)
    assert again.returncode == 0, again.stderr[-2000:]
    assert "(2 from the ledger" in again.stdout
    assert json.loads(again.stdout.strip().splitlines()[-1]) == result
    assert set(result) == {"gow", "esc"}
    for m in result.values():
        assert m["episodes"] == 1 and 0.0 <= m["sr"] <= 1.0 and 0.0 <= m["spl"] <= 1.0
    for name in ("results.md", "episodes.csv", "summary.json", "methods.png"):
        assert (out / name).is_file(), name
    assert len(list((out / "pictures").glob("*/*.png"))) == 2
    merged = esc_cli("report", str(out), "--out", str(tmp_path / "merged"), "--no-pictures",
                     "--json")
    assert merged.returncode == 0, merged.stderr[-2000:]
    assert json.loads(merged.stdout.strip().splitlines()[-1]) == result
    bad = esc_cli("eval", "--split", "smoke", "--methods", "magic", "--graph", "inproc")
    assert bad.returncode != 0 and "unknown method 'magic'" in bad.stderr
    bad = esc_cli("eval", "--split", "smoke", "--prior", "nosuch", "--graph", "inproc")
    assert bad.returncode != 0 and "--prior" in bad.stderr
    bad = esc_cli("eval", "--split", "smoke", "--methods", "gow@oracle", "--graph", "inproc")
    assert bad.returncode != 0 and "gow reads no prior" in bad.stderr
    bad = esc_cli("eval", "--split", "smoke", "--solver", "magic", "--graph", "inproc")
    assert bad.returncode != 0 and "--solver 'magic'" in bad.stderr
    bad = esc_cli("eval", "--split", "nosuchsplit", "--graph", "inproc")
    assert bad.returncode != 0 and "nosuchsplit" in bad.stderr


def test_ledger_appends_compact_records_and_survives_a_torn_tail(tmp_path: Path) -> None:
    """The committed ledger: compact records, one gzip member each; a crash mid-append loses
    only that record; another configuration is refused."""
    import gzip

    from esc.eval.store import Ledger, StoreError

    ledger = Ledger(tmp_path / "run", {"split": "smoke"})
    for i in range(3):
        ledger.put({"episode_id": f"e{i}", "method": "esc@shuffled", "spl": 1 / 3,
                    "trajectory": [[0.0, 0.0, 0.0]] * 50, "chosen_frontiers": [{"x": 1}]})
    path = ledger.path("esc@shuffled")
    assert path.name == "esc_shuffled.jsonl.gz"
    lines = gzip.decompress(path.read_bytes()).decode().splitlines()  # plain gzip, whole
    assert len(lines) == 3 and "trajectory" not in lines[0] and "chosen" not in lines[0]
    assert json.loads(lines[0])["spl"] == 1 / 3  # exact
    with open(path, "ab") as f:  # a torn append
        f.write(gzip.compress(b'{"episode_id": "e9"}\n')[:9])
    got = Ledger(tmp_path / "run", {"split": "smoke"}).records("esc@shuffled")
    assert sorted(got) == ["e0", "e1", "e2"]
    with pytest.raises(StoreError, match="another configuration"):
        Ledger(tmp_path / "run", {"split": "val"})


def test_truth_rooms_row_runs_and_labels_only_mapped_cells() -> None:
    """The +truth-rooms diagnostic: the house's own room types, on mapped cells only."""
    from esc.eval.inproc import TruthRooms
    from esc.mapping.grid import FREE, UNKNOWN
    from esc.mapping.semantic import SemanticMap

    ep = load_split("smoke")[0]
    house = ep.house()
    sem = SemanticMap((200, 200), 0.1, (-5.0, -5.0))
    truth = TruthRooms(house, sem, ("bedroom", "bathroom", "kitchen", "living room"))
    grid = np.full((200, 200), UNKNOWN, np.int8)
    assert not truth.seen(grid).ids.any()
    grid[:] = FREE
    layer = truth.seen(grid)
    room = next(r for r in house.rooms if r.type == "kitchen")
    x0, y0, x1, y1 = room.rect
    i, j = int(((y0 + y1) / 2 + 5.0) / 0.1), int(((x0 + x1) / 2 + 5.0) / 0.1)
    assert layer.labels[layer.ids[i, j] - 1] == "kitchen" and layer.confidence[i, j] == 1.0
    rec = InprocRunner(EvalSettings()).run(ep, "esc+truth-rooms", "smoke")
    assert rec["method"] == "esc+truth-rooms" and rec["steps"] > 0


def test_run_json_keeps_the_prior_settings_under_their_old_names() -> None:
    """The prior backends' own settings moved out of ReasoningConfig (issue 22); run.json
    keeps them flat under their old names, so the ledgers in docs/records resume."""
    import dataclasses

    from esc.eval.report import json_default
    from esc.reasoning.chat import ChatSettings
    from esc.reasoning.config import ReasoningConfig

    root = Path(__file__).resolve().parents[1]
    old = json.loads((root / "docs/records/val-paper-onehot/run.json").read_text())
    mine = json.loads(json.dumps(EvalSettings().record(), default=json_default))
    assert mine["reasoning"] == old["settings"]["reasoning"]
    chat = dataclasses.replace(ReasoningConfig(), backends={"chat": ChatSettings(retries=5)})
    assert EvalSettings(reasoning=chat).record()["reasoning"]["chat_retries"] == 5
