"""``esc eval --backend ray`` on a local Ray: the same records as ``--workers 2``; a worker
killed mid-run has its episode re-run; after Ctrl-C the same command resumes.

The Ctrl-C goes to a local one-worker run the moment its first record is stored, while the
second, longer episode runs (15 s idle; the signal takes milliseconds), and the test requires
the interrupted exit. The same command on Ray then resumes that folder, with its one actor
killed mid-episode."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest
from helpers import ROOT, esc_cli, wait_until

from esc.eval.record import TIMINGS

pytest.importorskip("ray")
psutil = pytest.importorskip("psutil")

# The first two smoke episodes, of one house: 900-0 (465 steps) and then 900-1 (345 steps,
# 15 s on an idle machine of this class): the Ctrl-C after the first record lands while the
# second runs. random-frontier: the quickest row here.
ARGS = ["eval", "--split", "smoke", "--episodes", "2", "--methods", "random-frontier",
        "--graph", "inproc", "--size", "160x120", "--no-pictures"]
N = 2  # episode runs
VARYING = set(TIMINGS)  # timings, not results
# Ray runs each actor with OMP_NUM_THREADS=1: the goal's fused position may differ in the last
# digits (1e-11 m seen) from a pool worker's, whose reductions run on more threads.
CLOSE = {"goal_target_xy"}


def _records(out: Path) -> dict[str, dict[str, Any]]:
    return {p.stem: {k: v for k, v in json.loads(p.read_text()).items() if k not in VARYING}
            for p in sorted((out / "episodes" / "random-frontier").glob("*.json"))}


def _sigint_default() -> None:
    """In the child before exec: SIGINT back to its default. A test run started in the
    background by a non-interactive shell (``make test &``, some CI runners) has SIGINT
    ignored, exec keeps it so, and Python then installs no KeyboardInterrupt handler: the
    Ctrl-C below would be lost (esc.launch.child_preexec does the same for the nodes)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _kill_if_running(proc: subprocess.Popen[str]) -> None:
    """A run the test left mid-way (an assertion failed): kill its process group."""
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()


def _ray_workers(root: int) -> list[Any]:
    procs = psutil.Process(root).children(recursive=True)
    out = []
    for p in procs:
        try:
            if "EpisodeWorker" in " ".join(p.cmdline()):
                out.append(p)
        except psutil.Error:
            continue
    return out


def test_ray_backend_gives_the_pool_records_survives_a_lost_worker_and_resumes(
        tmp_path: Path) -> None:
    pool_out, out_dir = tmp_path / "pool", tmp_path / "run"
    r = esc_cli(*ARGS, "--workers", "2", "--out", str(pool_out), timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    want = _records(pool_out)
    assert len(want) == N

    # Ctrl-C as soon as the first episode is recorded, while the second one runs.
    proc = subprocess.Popen([sys.executable, "-m", "esc.cli", *ARGS, "--workers", "1",
                             "--out", str(out_dir)], cwd=ROOT, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            start_new_session=True, preexec_fn=_sigint_default)
    try:
        assert wait_until(lambda: len(_records(out_dir)) >= 1 or proc.poll() is not None,
                          300.0, 0.02)
        assert proc.poll() is None, "the run ended before the Ctrl-C"
        os.killpg(proc.pid, signal.SIGINT)
        out, _ = proc.communicate(timeout=120)
    finally:
        _kill_if_running(proc)
    assert proc.returncode == 130, out[-3000:]
    assert "interrupted:" in out and "the same command resumes" in out, out[-3000:]
    assert len(_records(out_dir)) == 1, out[-3000:]

    # The same command on Ray resumes it; its worker, lost mid-episode, is restarted by Ray
    # and the episode run again.
    env = dict(os.environ, RAY_ADDRESS="")  # a local Ray, whatever the environment says
    proc = subprocess.Popen([sys.executable, "-m", "esc.cli", *ARGS, "--backend", "ray",
                             "--workers", "1", "--out", str(out_dir)], env=env, cwd=ROOT,
                            text=True, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            start_new_session=True)
    try:
        assert wait_until(lambda: _ray_workers(proc.pid), 180.0, 0.2), "no Ray worker"
        victim = _ray_workers(proc.pid)[0]
        time.sleep(1.0)  # let it start the episode (a kill while idle proves less)
        victim.kill()
        out, _ = proc.communicate(timeout=600)
    finally:
        _kill_if_running(proc)
    assert proc.returncode == 0, out[-3000:]
    assert f"resuming: 1 of {N} already recorded" in out, out[-3000:]
    assert "died" in out or "restart" in out.lower(), out[-3000:]  # the kill did land
    got = _records(out_dir)
    assert set(got) == set(want)
    for name, rec in got.items():  # the same episodes, step for step, as the local pool
        assert {k: v for k, v in rec.items() if k not in CLOSE} == \
            {k: v for k, v in want[name].items() if k not in CLOSE}, name
        for k in CLOSE:
            assert (rec[k] is None) == (want[name][k] is None), (name, k)
            if rec[k] is not None:
                assert rec[k] == pytest.approx(want[name][k], abs=1e-6), (name, k)
