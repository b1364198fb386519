"""A node killed with SIGKILL mid-episode under ``esc launch --respawn``: the episode still
completes; the simulator's death ends it with that reason (esc.commands.faults, the code
``esc bench faults`` runs)."""

from __future__ import annotations

from pathlib import Path

import pytest
from helpers import small_params

from esc.commands.faults import run_with_fault

pytestmark = [pytest.mark.ros, pytest.mark.graph]


def test_killed_perception_is_respawned_and_the_episode_completes(
        tmp_path: Path, domain_id: int) -> None:
    rec = run_with_fault("smoke/901-1", "perception_node", True, small_params(tmp_path),
                         domain_id, timeout_s=240.0, log=tmp_path / "run.log")
    log = (tmp_path / "run.log").read_text()
    assert rec["killed"], log[-3000:]
    assert rec["completed"] and rec["restarts"] == {"perception_node": 1}, log[-3000:]
    assert rec["recovery_s"] is not None and rec["recovery_s"] < 60
    assert "[launch] perception_node exited with status -9; restarting it in 1 s" in log


def test_a_killed_simulator_ends_the_episode_with_the_reason(
        tmp_path: Path, domain_id: int) -> None:
    rec = run_with_fault("smoke/901-1", "sim_bridge_node", True, small_params(tmp_path),
                         domain_id, timeout_s=240.0, log=tmp_path / "run.log")
    log = (tmp_path / "run.log").read_text()
    assert rec["killed"] and not rec["completed"], log[-3000:]
    assert rec["crashed"] == "sim_bridge_node"
    assert rec["end_line"] == ("esc launch: sim_bridge_node exited with status -9; the episode "
                               "ends: the simulator is not restarted")
