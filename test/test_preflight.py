"""Benches check what they need before their first run (issue 31): ``esc bench stop`` under a
shell without ``ros2`` on ``PATH`` refuses at once instead of failing after two ``esc
launch`` runs; a workspace that is not built or not sourced is named with the fix."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time

import pytest

from esc.commands import UserError
from esc.commands.preflight import need_graph, need_ros2

pytestmark = pytest.mark.ros


def test_bench_stop_refuses_ros2_runs_before_the_first_run(ros_env: dict[str, str]) -> None:
    python_dir = os.path.dirname(sys.executable)  # the venv's bin holds ros2: leave it out
    path = os.pathsep.join(p for p in ros_env["PATH"].split(os.pathsep)
                           if p and os.path.realpath(p) != os.path.realpath(python_dir))
    if shutil.which("ros2", path=path):
        pytest.skip("a ros2 command outside the virtualenv (a system ROS) is on PATH")
    env = dict(ros_env, PATH=path)
    t0 = time.monotonic()
    r = subprocess.run([sys.executable, "-m", "esc.cli", "bench", "stop", "--runs", "6"],
                       env=env, text=True, capture_output=True, timeout=120, check=False)
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert "ros2 launch runs need the ros2 command" in r.stderr
    assert "--launchers esc" in r.stderr
    assert "stop:" not in r.stdout  # nothing was launched
    assert time.monotonic() - t0 < 60


def test_need_ros2_and_need_graph_name_what_is_missing(ros_env: dict[str, str]) -> None:
    with pytest.raises(UserError, match="ros2 command"):
        need_ros2({"PATH": "/nonexistent"})
    with pytest.raises(UserError, match=r"not built or not sourced.*make setup"):
        need_graph({**ros_env, "AMENT_PREFIX_PATH": ""})
    need_graph(ros_env, manager=True)  # the built workspace has every executable


def test_a_domain_id_past_232_is_refused_before_anything_runs(ros_env: dict[str, str]) -> None:
    # `esc bench fuzz --domain-id 230 --seeds 16-19` gave its fourth run domain 233: its nodes
    # exited at once with Fast DDS's "Calculated port number is too high" (issue 31).
    from esc.commands.preflight import need_domains

    need_domains(213, 20)  # 213 ... 232: the last valid one
    with pytest.raises(UserError, match=r"ROS domain 230-233 \(4 runs.*0-232"):
        need_domains(230, 4)
    for argv, said in ((["bench", "fuzz", "--domain-id", "230", "--seeds", "16-19"],
                        "ROS domain 230-233"),
                       (["launch", "--domain-id", "233"], "a ROS domain id is 0-232"),
                       (["bench", "stop", "--domain-id", "-1"], "a ROS domain id is 0-232")):
        r = subprocess.run([sys.executable, "-m", "esc.cli", *argv], env=ros_env, text=True,
                           capture_output=True, timeout=60, check=False)
        assert r.returncode == 2 and said in r.stderr, (argv, r.stdout, r.stderr)
        assert "fuzzing" not in r.stdout and "started" not in r.stdout
