"""esc compare's reading of two runs (esc.eval.compare) and the planning split
(esc.eval.failures.planning_cause), on literal records."""

from __future__ import annotations

from typing import Any

from esc.eval.compare import compare, steps_to_stop, stops_outside
from esc.eval.failures import planning_cause


def rec(eid: str, success: bool, spl: float, failure: str = "none", **kw: Any) -> dict[str, Any]:
    r = {"episode_id": eid, "goal": kw.pop("goal", "cushion"), "success": success, "spl": spl,
         "failure": failure, "stopped": kw.pop("stopped", True), "steps": kw.pop("steps", 100),
         "end_reason": kw.pop("end_reason", "at the goal")}
    r.update(kw)
    return r


def test_planning_causes_from_end_reasons_and_hypotheses() -> None:
    assert planning_cause(rec("a", False, 0, end_reason="goal not reachable; stopping near it")) \
        == "goal not reachable; stopped near it"
    assert planning_cause(rec("a", False, 0)) == "stopped outside success"
    dropped = [{"true_goal": True, "closed": "no reachable view point",
                "pursuits": [{"end": "no reachable view point"}]},
               {"true_goal": False, "closed": "", "pursuits": []}]
    assert planning_cause(rec("a", False, 0, end_reason="step budget", stopped=False,
                              hypotheses=dropped)) == \
        "true goal dropped: no reachable view point"
    running = [{"true_goal": True, "closed": "",
                "pursuits": [{"end": "episode ended"}]}]
    assert planning_cause(rec("a", False, 0, end_reason="step budget", stopped=False,
                              hypotheses=running)) == "steps ran out during the approach"


def test_compare_pairs_the_same_episodes_and_flags_what_the_issue_forbids() -> None:
    before = {"gow": {"1": rec("1", False, 0.0, "planning"), "2": rec("2", True, 0.5),
                      "3": rec("3", False, 0.0, "exploration")},
              "esc": {"1": rec("1", False, 0.0, "planning")}}
    inside = [{"true_goal": True, "closed": "reached",
               "pursuits": [{"end": "reached", "stop_m": 0.7}]}]
    outside = [{"true_goal": True, "closed": "reached",
                "pursuits": [{"end": "reached", "stop_m": 1.3}]}]
    after = {"gow": {"1": rec("1", True, 0.4, goal_first_step=60, steps=90, hypotheses=inside),
                     "2": rec("2", True, 0.5, goal_first_step=10, steps=40),
                     "4": rec("4", True, 1.0)},  # not in before: left out
             "esc": {"1": rec("1", False, 0.0, "planning", hypotheses=outside,
                              goal="towel")}}
    lines = compare(before, after)
    gow = next(ln for ln in lines if ln.startswith("| gow |"))
    cells = [c.strip() for c in gow.split("|")[1:-1]]
    assert cells[1] == "2" and cells[2] == "50.0" and cells[3] == "100.0"
    assert cells[4].startswith("+50.0")
    assert cells[8] == "50.0" and cells[9] == "0.0"  # planning: before 1 of 2, after none
    assert cells[11] == "30 (n 2)"  # 90 - 60 and 40 - 10
    assert any("Rows above GoW's planning share (0.0%): esc (100.0%)." in ln for ln in lines)
    assert any("beyond d_s (1 m) of its mapped hypothesis: 1: esc 1 1.30 m" in ln
               for ln in lines)
    assert steps_to_stop(rec("x", True, 1.0, goal_first_step=None)) is None
    assert stops_outside(rec("x", True, 1.0, hypotheses=inside), 1.0) == []


def test_identical_counts_records_equal_on_the_fields_both_hold() -> None:
    from esc.eval.compare import identical

    old = {"gow": {"1": rec("1", True, 0.5, wall_s=3.0), "2": rec("2", True, 0.5)}}
    new = {"gow": {"1": rec("1", True, 0.5, wall_s=9.0, goal_first_step=4),  # new field, timing
                   "2": rec("2", True, 0.25)}}
    assert identical(old, new) == ["- gow: 1 of 2 identical; differing: 2 (spl)"]
