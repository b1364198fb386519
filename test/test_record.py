"""The episode record: one builder for every runner, its JSON form and the stop reasons."""

from __future__ import annotations

import json

import pytest

from esc.eval.record import OPTIONAL, SCHEMA_VERSION, EpisodeRecord
from esc.planner.outcome import StopReason
from esc.sim.metrics import EpisodeResult


def _result(**kw: object) -> EpisodeResult:
    base = dict(success=True, spl=0.5, softspl=0.6, d0_m=3.0, distance_to_goal_m=0.05,
                path_length_m=6.0, steps=40, stopped=True, goal_ever_in_view=True,
                stuck=False, frontier_distances_m=[2.0], frontier_object_distances_m=[2.5])
    base.update(kw)
    return EpisodeResult(**base)  # type: ignore[arg-type]


def _record(**kw: object) -> EpisodeRecord:
    base: dict[str, object] = dict(
        episode_id="1000-0", split="val", method="esc@shuffled", house_seed=1000,
        house_profile="home", goal="toilet", result=_result(), goal_detected=True,
        goal_target_xy=[1.0, 2.0], end_reason=StopReason.AT_GOAL)
    base.update(kw)
    return EpisodeRecord(**base)  # type: ignore[arg-type]


def test_inproc_record_keeps_the_keys_and_order_of_schema_1() -> None:
    rec = _record(action_space="discrete", solver="onehot", prior="shuffled", collisions=0,
                  prior_changed_choice=[0, 1], solve_ms=[0.2, 0.3], wall_s=1.5,
                  failure="")
    assert list(rec.as_dict()) == [
        "episode_id", "split", "method", "house_seed", "house_profile", "goal", "success",
        "spl", "softspl", "d0_m", "distance_to_goal_m", "path_length_m", "steps", "stopped",
        "goal_ever_in_view", "stuck", "frontier_distances_m", "frontier_object_distances_m",
        "action_space", "solver", "prior", "collisions", "goal_detected", "goal_target_xy",
        "end_reason", "chosen_frontiers", "prior_changed_choice", "trajectory", "wall_s",
        "solve_ms", "failure"]


def test_unmeasured_fields_are_left_out_not_invented() -> None:
    rec = _record(result=_result(frontier_object_distances_m=None), graph="ros-lockstep")
    d = rec.as_dict()
    assert "frontier_object_distances_m" not in d and "solve_ms" not in d
    assert d["graph"] == "ros-lockstep"
    assert {k for k in OPTIONAL if k in d} == {"graph"}


def test_json_round_trip_and_stop_reason_as_its_string() -> None:
    rec = _record(end_reason=StopReason.NO_FRONTIER, failure="exploration")
    text = json.dumps(rec.as_dict())
    assert '"end_reason": "no reachable frontier left"' in text
    back = EpisodeRecord.from_dict(json.loads(text))
    assert back == rec and back.end_reason is StopReason.NO_FRONTIER
    assert SCHEMA_VERSION == 2


def test_an_unknown_end_reason_is_refused() -> None:
    d = _record().as_dict()
    d["end_reason"] = "tired"
    with pytest.raises(ValueError, match="tired"):
        EpisodeRecord.from_dict(d)


def test_stop_reasons_are_strings_in_messages_and_f_strings() -> None:
    assert f"STOP: {StopReason.STEP_BUDGET}" == "STOP: step budget"
    assert StopReason.AT_GOAL == "at the goal" and isinstance(StopReason.AT_GOAL, str)
