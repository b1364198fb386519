"""The launcher's process supervision: clean stop, escalation, no orphans."""

from __future__ import annotations

import io
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import pytest
from helpers import next_domain_id

from esc.launch import StopRequested, Supervisor, supervise


def _py(code: str) -> list[str]:
    return [sys.executable, "-c", textwrap.dedent(code)]


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # A zombie is dead for our purposes.
    stat = Path(f"/proc/{pid}/stat").read_text()
    return stat.split(")")[-1].split()[0] != "Z"


def test_sigint_stops_a_well_behaved_child() -> None:
    out = io.StringIO()
    sup = Supervisor(out)
    child = sup.start("polite", _py("""
        import signal, sys, time
        try:
            print("ready", flush=True)
            time.sleep(60)
        except KeyboardInterrupt:
            print("bye", flush=True)
            sys.exit(0)
    """), ready_marker="ready")
    assert child.ready.wait(10)
    codes = sup.stop(grace_s=5)
    assert codes == {"polite": 0}
    assert "[polite] bye" in out.getvalue()


def test_escalates_to_sigkill_and_reaps_grandchildren() -> None:
    sup = Supervisor(io.StringIO())
    child = sup.start("stubborn", _py("""
        import os, signal, subprocess, sys, time
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        g = subprocess.Popen([sys.executable, "-c", "import signal,time;"
                              "signal.signal(signal.SIGINT, signal.SIG_IGN);"
                              "signal.signal(signal.SIGTERM, signal.SIG_IGN);time.sleep(60)"])
        print("grandchild", g.pid, flush=True)
        time.sleep(60)
    """), ready_marker="grandchild")
    assert child.ready.wait(10)
    time.sleep(0.2)
    gpid = int(child_output_pid(sup))
    t0 = time.monotonic()
    codes = sup.stop(grace_s=0.5)
    assert codes["stubborn"] == -signal.SIGKILL
    assert time.monotonic() - t0 < 5
    deadline = time.monotonic() + 5
    while _alive(gpid) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not _alive(gpid), "grandchild outlived the launcher's stop"


def child_output_pid(sup: Supervisor) -> str:
    text = sup.out.getvalue()  # type: ignore[attr-defined]
    return text.split("grandchild", 1)[1].split()[0]


def test_children_die_with_a_killed_launcher(tmp_path: Path) -> None:
    pidfile = tmp_path / "pid"
    launcher = subprocess.Popen(_py(f"""
        import sys, time
        sys.path.insert(0, {str(Path(__file__).resolve().parents[1] / 'src')!r})
        from esc.launch import Supervisor
        sup = Supervisor()
        c = sup.start("sleeper", [sys.executable, "-c", "import time; time.sleep(60)"])
        open({str(pidfile)!r}, "w").write(str(c.proc.pid))
        time.sleep(60)
    """))
    deadline = time.monotonic() + 10
    while not pidfile.exists() or not pidfile.read_text():
        assert time.monotonic() < deadline
        time.sleep(0.05)
    pid = int(pidfile.read_text())
    assert _alive(pid)
    launcher.kill()  # no chance to clean up: the kernel's PDEATHSIG must do it
    launcher.wait()
    deadline = time.monotonic() + 5
    while _alive(pid) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not _alive(pid)


def test_supervise_reports_a_crashed_child() -> None:
    sup = Supervisor(io.StringIO())
    sup.start("ok", _py("import time; time.sleep(30)"))
    sup.start("crash", _py("raise SystemExit(3)"))
    with StopRequested() as stop:
        reason, child = supervise(sup, stop, duration_s=20)
    assert reason == "child_exited" and child is not None and child.name == "crash"
    assert sup.stop(grace_s=2)["crash"] == 3


def test_supervise_duration() -> None:
    sup = Supervisor(io.StringIO())
    sup.start("ok", _py("import time; time.sleep(30)"))
    with StopRequested() as stop:
        t0 = time.monotonic()
        reason, _ = supervise(sup, stop, duration_s=0.5)
    assert reason == "duration" and 0.4 < time.monotonic() - t0 < 3
    sup.stop(grace_s=2)


@pytest.mark.ros
@pytest.mark.graph
def test_override_file_wins_over_the_node_section(tmp_path: Path) -> None:
    """What `esc launch --seed/--lockstep` relies on, through a real node executable."""
    import yaml

    from esc.launch import GRAPH, child_preexec, node_argv, write_overrides

    spec = GRAPH[0]  # sim_bridge_node
    main = tmp_path / "main.yaml"
    main.write_text(yaml.safe_dump({spec.name: {"ros__parameters": {
        "house_seed": 1, "mode": "realtime", "image_width": 64, "image_height": 48}}}))
    override = write_overrides(spec, {"house_seed": 5, "mode": "lockstep"}, tmp_path)
    env = dict(os.environ, ROS_DOMAIN_ID=str(next_domain_id()))
    proc = subprocess.Popen(node_argv(spec, [main, override]), env=env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            preexec_fn=child_preexec)  # as esc launch starts it
    assert proc.stdout is not None
    lines: list[str] = []
    ready = threading.Event()

    def read(stream: io.TextIOBase) -> None:
        for text in stream:
            lines.append(text)
            if "[ready]" in text:
                ready.set()

    reader = threading.Thread(target=read, args=(proc.stdout,), daemon=True)
    reader.start()
    started = ready.wait(timeout=60)
    proc.send_signal(signal.SIGINT)
    proc.wait(timeout=30)
    reader.join(timeout=5)
    output = "".join(lines)
    assert started, f"the node never said it was ready:\n{output}"
    line = next(text for text in lines if "[ready]" in text)
    assert "house seed 5" in line and "lockstep" in line, output
    assert proc.returncode == 0, output


def test_respawn_restarts_a_killed_child_with_a_back_off(tmp_path: Path) -> None:
    """A respawning child killed with SIGKILL comes back after 1 s, then 2 s; the graph is
    not stopped, and every start of it runs the same command."""
    out = io.StringIO()
    sup = Supervisor(out)
    starts = tmp_path / "starts"
    child = sup.start("node", _py(f"import time; open({str(starts)!r}, 'a').write('x'); "
                                  "time.sleep(60)"), respawn=True)

    def wait_starts(n: int, timeout: float) -> float:
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            sup.respawn_dead()
            if starts.exists() and len(starts.read_text()) >= n:
                return time.monotonic() - t0
            time.sleep(0.05)
        raise AssertionError(f"{n} starts not reached: {out.getvalue()}")

    wait_starts(1, 10.0)
    for n, delay in ((2, 1.0), (3, 2.0)):
        os.kill(child.proc.pid, signal.SIGKILL)
        took = wait_starts(n, 15.0)
        assert delay - 0.1 < took < delay + 5.0, (n, took)
    assert sup.first_exited() is None  # a respawning child never stops the graph
    assert child.restarts == 2 and child.exits == [-9, -9]
    log = out.getvalue()
    assert "[launch] node exited with status -9; restarting it in 1 s (restart 1)" in log
    assert "restarting it in 2 s (restart 2)" in log
    assert sup.stop(grace_s=2)["node"] != 0
