"""A node executable's first and last moments (esc.ros.entry): a stop while it imports, a
launcher that dies, a clean-up that overruns. Real processes, real signals; no ROS needed."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

from esc.commands.stopbench import StopRun, _parse_status, summarize

ROOT = Path(__file__).resolve().parents[1]


def _node_module(tmp_path: Path, body: str) -> Path:
    """A fake node package whose module runs ``body`` while it is imported."""
    (tmp_path / "fake_node.py").write_text(textwrap.dedent(body))
    return tmp_path


def _start(tmp_path: Path, **kw: object) -> subprocess.Popen[str]:
    env = dict(os.environ, PYTHONPATH=f"{tmp_path}:{ROOT / 'src'}", PYTHONUNBUFFERED="1")
    code = ("import sys; from esc.ros.entry import start; "
            "sys.exit(start('fake_node', 'fake_node'))")
    return subprocess.Popen([sys.executable, "-c", code], env=env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, **kw)  # type: ignore[call-overload]


def _wait_for_file(path: Path, timeout_s: float = 20.0) -> str:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if path.exists() and path.read_text():
            return path.read_text()
        time.sleep(0.02)
    raise AssertionError(f"{path} was not written")


def test_a_stop_while_the_node_imports_exits_zero_in_one_line(tmp_path: Path) -> None:
    flag = tmp_path / "importing"
    _node_module(tmp_path, f"""
        import pathlib, time
        pathlib.Path({str(flag)!r}).write_text("yes")
        time.sleep(30)  # a long import (torch, PyBullet)
        def main():
            raise AssertionError("main must not run")
    """)
    for sig in (signal.SIGINT, signal.SIGTERM):
        flag.unlink(missing_ok=True)
        proc = _start(tmp_path)
        _wait_for_file(flag)
        proc.send_signal(sig)
        time.sleep(0.2)
        proc.send_signal(signal.SIGINT)  # the second Ctrl-C of ros2 launch changes nothing
        out, _ = proc.communicate(timeout=10)
        assert proc.returncode == 0, out
        assert out.strip() == f"[fake_node] stopped by {signal.Signals(sig).name} while starting"


def test_a_node_stops_when_its_launcher_dies(tmp_path: Path) -> None:
    pidfile = tmp_path / "pid"
    done = tmp_path / "done"
    _node_module(tmp_path, f"""
        import os, pathlib, time
        pathlib.Path({str(pidfile)!r}).write_text(str(os.getpid()))
        from esc.ros import entry
        def main():
            entry.started()  # as esc.ros.node.run does before rclpy.init
            try:
                time.sleep(30)
            except KeyboardInterrupt:  # the SIGINT its launcher's death sends
                pathlib.Path({str(done)!r}).write_text("stopped")
            return 0
    """)
    env = dict(os.environ, PYTHONPATH=f"{tmp_path}:{ROOT / 'src'}")
    # A "launcher" that starts the node and is then killed without a chance to stop it.
    launcher = subprocess.Popen([sys.executable, "-c", textwrap.dedent("""
        import subprocess, sys, time
        subprocess.Popen([sys.executable, "-c", "import sys; from esc.ros.entry import start; "
                          "sys.exit(start('fake_node', 'fake_node'))"])
        time.sleep(60)
    """)], env=env)
    try:
        pid = int(_wait_for_file(pidfile))
        time.sleep(0.5)  # the node is in main() now
        launcher.kill()
        launcher.wait()
        assert _wait_for_file(done, 10.0) == "stopped"
        end = time.monotonic() + 10.0
        while time.monotonic() < end:
            try:
                os.kill(pid, 0)
            except ProcessLookupError:
                break
            time.sleep(0.05)
        else:
            raise AssertionError("the orphaned node did not exit")
    finally:
        launcher.kill()


def test_a_clean_up_that_overruns_says_so_and_exits_non_zero(tmp_path: Path) -> None:
    _node_module(tmp_path, """
        import time
        from esc.ros import entry
        def main():
            entry.STOP_BOUND_S = 0.5
            entry.bound_cleanup("fake_node")
            entry.set_phase("destroying the node")
            time.sleep(30)  # a destroy that never returns
    """)
    t0 = time.monotonic()
    proc = _start(tmp_path)
    out, _ = proc.communicate(timeout=20)
    assert proc.returncode == 3, out
    first = out.splitlines()[0]
    assert first.startswith("[fake_node] clean-up did not finish in 0.5 s (destroying "
                            "the node); exiting with status 3; so far: stopping 0.0"), out
    assert re.search(r"destroying the node 0\.[45]\d s$", first), first  # to the overrun
    assert "Thread" in out  # every thread's stack follows, to say where
    assert time.monotonic() - t0 < 15


def test_a_slow_clean_up_says_how_long_each_phase_took(tmp_path: Path) -> None:
    _node_module(tmp_path, """
        import time
        from esc.ros import entry
        def main():
            entry.SLOW_STOP_S = 0.2
            entry.bound_cleanup("fake_node")
            entry.set_phase("destroying the node")
            time.sleep(0.4)
            entry.set_phase("shutting rclpy down")
            return 0
    """)
    proc = _start(tmp_path)
    out, _ = proc.communicate(timeout=20)
    assert proc.returncode == 0, out
    line = out.strip().splitlines()[-1]
    m = re.fullmatch(r"\[fake_node\] clean-up took (\d\.\d) s: stopping 0\.0\d s, "
                     r"destroying the node (0\.\d\d) s, shutting rclpy down 0\.\d\d s, "
                     r"exiting 0\.00 s", line)
    assert m, out
    assert 0.4 <= float(m.group(2)) < 0.9 and 0.4 <= float(m.group(1)) < 1.0, line


def test_a_quick_clean_up_prints_nothing(tmp_path: Path) -> None:
    _node_module(tmp_path, """
        from esc.ros import entry
        def main():
            entry.bound_cleanup("fake_node")
            entry.set_phase("destroying the node")
            return 0
    """)
    proc = _start(tmp_path)
    out, _ = proc.communicate(timeout=20)
    assert (proc.returncode, out) == (0, "")


def test_a_clean_up_stuck_with_the_gil_held_is_ended_by_faulthandler(tmp_path: Path) -> None:
    _node_module(tmp_path, """
        import ctypes
        from esc.ros import entry
        def main():
            entry.STOP_BOUND_S = 0.5
            entry.bound_cleanup("fake_node")
            ctypes.PyDLL(None).sleep(30)  # C code that keeps the GIL: no Python thread runs
    """)
    proc = _start(tmp_path)
    out, _ = proc.communicate(timeout=20)
    assert proc.returncode == 1, out
    assert "Timeout (0:00:01.500000)!" in out


def test_a_node_that_returns_exits_with_its_status(tmp_path: Path) -> None:
    _node_module(tmp_path, """
        def main():
            print("[fake_node] fatal: bad parameter", flush=True)
            return 1
    """)
    proc = _start(tmp_path)
    out, _ = proc.communicate(timeout=20)
    assert (proc.returncode, out.strip()) == (1, "[fake_node] fatal: bad parameter")


def test_stop_bench_reads_both_launchers_reports() -> None:
    esc = "esc launch: stopped: sim_bridge_node=0, mapping_node=-15, planner_node=0\n"
    assert _parse_status("esc", esc) == {"sim_bridge_node": 0, "mapping_node": -15,
                                         "planner_node": 0}
    ros2 = ("[INFO] [planner_node-5]: process has finished cleanly [pid 12488]\n"
            "[ERROR] [mapping_node-3]: process has died [pid 9888, exit code -2, cmd 'x'].\n")
    assert _parse_status("ros2", ros2) == {"planner_node": 0, "mapping_node": -2}


def test_stop_bench_summary() -> None:
    def run(stop_s: float, **kw: object) -> StopRun:
        return StopRun(launcher="esc", signal="SIGINT", delay_s=1.0, stop_s=stop_s,
                       launcher_status=0, **kw)  # type: ignore[arg-type]

    runs = [run(0.5), run(1.0), run(2.0, hang=True), run(0.2, nonzero=True),
            run(float("nan"), ended_early=True)]
    s = summarize(runs)
    assert s["runs"] == 4 and s["clean"] == 2 and s["hangs"] == 1 and s["nonzero_exits"] == 1
    assert s["stop_s_p50"] == 0.75 and s["stop_s_max"] == 2.0


def test_a_sigint_between_the_nodes_own_handlers_is_a_stop_with_status_0(
        tmp_path: Path) -> None:
    """The one KeyboardInterrupt of the node's SIGINT handler, raised where main() has no
    handler for it (after rclpy.init, before the spin's try), ends the node with 0 and one
    line, not with an uncaught KeyboardInterrupt and -2 (issue 31)."""
    _node_module(tmp_path, """
        import os, signal, time
        from esc.ros import entry
        def main():
            entry.started()  # what esc.ros.node.run calls before rclpy.init
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(5)  # no handler for KeyboardInterrupt here
            raise AssertionError("not reached")
    """)
    proc = _start(tmp_path)
    out, _ = proc.communicate(timeout=20)
    assert proc.returncode == 0, out
    assert out.strip() == "[fake_node] stopped by SIGINT", out


def test_a_stop_wrapped_by_a_c_extensions_import_is_still_a_quiet_stop(tmp_path: Path) -> None:
    """pybind11 turns an exception raised while its module initialises into "ImportError:
    initialization failed" caused by it: a stop during rclpy's import looked like a crash
    (esc bench stop; issue 31)."""
    flag = tmp_path / "importing"
    _node_module(tmp_path, f"""
        import pathlib, time
        pathlib.Path({str(flag)!r}).write_text("yes")
        try:
            time.sleep(30)  # a C extension initialising
        except BaseException as exc:
            raise ImportError("initialization failed") from exc
        def main():
            raise AssertionError("main must not run")
    """)
    proc = _start(tmp_path)
    _wait_for_file(flag)
    proc.send_signal(signal.SIGINT)
    out, _ = proc.communicate(timeout=10)
    assert proc.returncode == 0, out
    assert out.strip() == "[fake_node] stopped by SIGINT while starting", out
