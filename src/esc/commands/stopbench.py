"""``esc bench stop``: launch the graph, stop it at a random moment, time the stop.

Each run starts the whole graph on a smoke episode (lockstep, small images) in its own ROS
domain, through ``esc launch`` or ``ros2 launch esc_bringup esc.launch.py``, and stops it
after a random delay drawn from ``U(--min-s, --max-s)`` seconds after the start (so some
stops land while nodes are still starting, most while the episode runs). The runs cycle
through four ways to stop, in this order:

* ``esc launch``, SIGINT to its process group (Ctrl-C in a terminal);
* ``esc launch``, SIGTERM to the launcher alone (``kill PID``, a service manager);
* ``ros2 launch``, SIGINT to its process group (Ctrl-C reaches every node directly and again
  through the launcher);
* ``ros2 launch``, SIGTERM to the launcher alone.

Per run it measures the stop time: from the signal until the launcher and every process it
started are gone. A run is

* a **hang** when some node needed the launcher's escalation (a node reported killed by
  SIGTERM or SIGKILL, or the stop took longer than ``--hang-s``);
* a **non-zero exit** when the launcher or any node exited with a status other than 0;
* a run with a **traceback at exit** when any process printed a Python traceback or an
  "Exception ignored in" line (a process can print one and still exit 0: issue 31's
  ``'Task' object has no attribute '_exception'``).

Every check it needs (the workspace built, the ``ros2`` command for ``ros2 launch`` runs) is
made before the first run.

When a stop takes longer than ``--dump-s``, every process still alive gets ``gdb`` attached
(when it is installed) and its native threads' stacks are written to ``--out``, beside the
launcher's log: what a hang was doing, below Python.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import random
import re
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

from esc.commands import UserError

MODES = (("esc", signal.SIGINT), ("esc", signal.SIGTERM), ("ros2", signal.SIGINT),
         ("ros2", signal.SIGTERM))
ESC_STOPPED = re.compile(r"esc launch: stopped: (.*)$")
ROS2_DIED = re.compile(r"\[(\w+?)-\d+\]: process has died \[pid \d+, exit code (-?\d+)")
ROS2_CLEAN = re.compile(r"\[(\w+?)-\d+\]: process has finished cleanly")
NODE_FATAL = re.compile(r"clean-up did not finish|Timeout \(0:00:0\d\)!")
# A Python traceback or an exception ignored in a destructor, in any process's output.
TRACEBACK = re.compile(r"Traceback \(most recent call last\)|Exception ignored in")


@dataclass
class StopRun:
    """One launch and its stop."""

    launcher: str  # "esc" | "ros2"
    signal: str  # "SIGINT" | "SIGTERM"
    delay_s: float  # from the start to the signal
    stop_s: float  # from the signal until every process is gone
    launcher_status: int
    node_status: dict[str, int] = field(default_factory=dict)  # from the launcher's report
    hang: bool = False
    nonzero: bool = False
    slow_nodes: list[str] = field(default_factory=list)  # still alive at --dump-s
    log: str = ""  # the log's file when the run was kept (a hang or a non-zero exit)
    launcher_killed: bool = False  # ros2 launch died of the SIGTERM (upstream's behaviour)
    ended_early: bool = False  # the episode was over before the signal: not a stop, not counted
    tracebacks: list[str] = field(default_factory=list)  # "[node] ExcType: text", one per
    # traceback any process printed (counted apart from hangs and non-zero exits)


def _descendants(pid: int) -> dict[int, str]:
    import psutil  # type: ignore[import-untyped]

    out: dict[int, str] = {}
    try:
        for p in psutil.Process(pid).children(recursive=True):
            try:
                out[int(p.pid)] = " ".join(p.cmdline())[:200]
            except psutil.Error:
                continue
    except psutil.Error:
        pass
    return out


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    # A zombie (exited, not yet reaped by its parent) is gone for our purpose.
    try:
        return Path(f"/proc/{pid}/stat").read_text().split(") ")[-1][:1] != "Z"
    except OSError:
        return False


def _become_subreaper() -> bool:
    """``PR_SET_CHILD_SUBREAPER``: a node orphaned by its launcher's death becomes our child,
    so its exit status can be read (Linux)."""
    import ctypes

    try:
        return bool(ctypes.CDLL(None).prctl(36, 1, 0, 0, 0) == 0)  # PR_SET_CHILD_SUBREAPER
    except (OSError, AttributeError):
        return False


def _reap(pid: int) -> int | None:
    """The exit status of ``pid`` when it is our (adopted) child and has exited."""
    try:
        got, status = os.waitpid(pid, os.WNOHANG)
    except ChildProcessError:
        return None
    if got == 0:
        return None
    return os.waitstatus_to_exitcode(status)


def _node_name(cmd: str) -> str:
    for part in cmd.split():
        base = part.rsplit("/", 1)[-1]
        if base.endswith("_node") or base == "esc_node":
            return base
    return cmd.split()[0].rsplit("/", 1)[-1] if cmd else "?"


def native_stacks(pid: int, timeout_s: float = 30.0) -> str:
    """Every thread's native stack of a running process, from ``gdb -batch`` (empty without
    gdb, or when ptrace is not allowed)."""
    gdb = shutil.which("gdb")
    if gdb is None:
        return ""
    try:
        r = subprocess.run([gdb, "-p", str(pid), "-batch", "-nx", "-ex", "set pagination off",
                            "-ex", "thread apply all bt 40"], capture_output=True, text=True,
                           timeout=timeout_s, check=False)
    except (subprocess.TimeoutExpired, OSError) as exc:
        return f"gdb failed: {exc}"
    return r.stdout + r.stderr


def _parse_status(launcher: str, text: str) -> dict[str, int]:
    status: dict[str, int] = {}
    if launcher == "esc":
        for line in text.splitlines():
            m = ESC_STOPPED.search(line)
            if m:
                for item in m.group(1).split(", "):
                    name, _, code = item.rpartition("=")
                    if name and code.lstrip("-").isdigit():
                        status[name] = int(code)
    else:
        for line in text.splitlines():
            m = ROS2_DIED.search(line)
            if m:
                status[m.group(1)] = int(m.group(2))
                continue
            m = ROS2_CLEAN.search(line)
            if m:
                status.setdefault(m.group(1), 0)
    return status


def tracebacks_in(text: str) -> list[str]:
    """One ``[process] ExceptionType: message`` per Python traceback (or "Exception ignored
    in" report) in a launcher's output, where each line is prefixed ``[name] `` (esc launch)
    or ``[name-N] `` (ros2 launch); the exception's line is the first unindented line after
    the opening one.

    >>> tracebacks_in("[a] ok\\n[b-1] Traceback (most recent call last):\\n"
    ...               "[b-1]   File 'x.py'\\n[b-1] KeyError: 'k'\\n[a] bye")
    ["[b-1] KeyError: 'k'"]
    """
    lines = text.splitlines()
    out: list[str] = []
    i = 0
    while i < len(lines):
        m = TRACEBACK.search(lines[i])
        if m is None:
            i += 1
            continue
        prefix = lines[i][:m.start()]
        if lines[i][m.start():].startswith("Exception ignored") and i + 1 < len(lines) \
                and "Traceback (most recent" in lines[i + 1]:
            i += 1  # one report: "Exception ignored in" and its Traceback
        j, what = i + 1, lines[i][m.start():]
        while j < len(lines) and j < i + 200:
            body = lines[j][len(prefix):] if lines[j].startswith(prefix) else lines[j]
            if lines[j].startswith(prefix) and body and not body.startswith(
                    (" ", "Traceback", "During handling", "The above exception")):
                what = body
                break
            j += 1
        out.append(f"{prefix.strip()} {what[:160]}".strip())
        i = j + 1
    return out


def _command(launcher: str, episode: str, params: Path) -> list[str]:
    if launcher == "esc":
        return [sys.executable, "-m", "esc.cli", "launch", "--episode", episode, "--params",
                str(params), "--lockstep"]
    from esc.commands.preflight import need_ros2

    return [need_ros2(), "launch", "esc_bringup", "esc.launch.py", f"episode:={episode}",
            f"params_file:={params}", "lockstep:=true"]


def stop_once(launcher: str, sig: int, delay_s: float, *, episode: str, params: Path,
              domain_id: int, hang_s: float, dump_s: float, out: Path, index: int) -> StopRun:
    """Launch, wait ``delay_s``, send ``sig``, time the stop; keep the log of a bad run."""
    env = dict(os.environ, PYTHONUNBUFFERED="1", ROS_DOMAIN_ID=str(domain_id),
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    proc = subprocess.Popen(_command(launcher, episode, params), env=env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            start_new_session=True)
    lines: list[str] = []

    def pump() -> None:
        assert proc.stdout is not None
        for line in proc.stdout:
            lines.append(line.rstrip("\n"))

    reader = threading.Thread(target=pump, daemon=True)
    reader.start()
    time.sleep(delay_s)
    procs = _descendants(proc.pid)
    if proc.poll() is not None:  # the episode ended (or the launch failed) first
        reader.join(timeout=5.0)
        return StopRun(launcher=launcher, signal=signal.Signals(sig).name,
                       delay_s=round(delay_s, 2), stop_s=float("nan"),
                       launcher_status=int(proc.returncode), ended_early=True,
                       log="\n".join(lines[-20:]))
    t0 = time.monotonic()
    if sig == signal.SIGINT:
        os.killpg(proc.pid, sig)  # the terminal's Ctrl-C: the launcher's whole group
    else:
        os.kill(proc.pid, sig)
    slow: list[str] = []
    stacks: list[str] = []
    dumped = False
    stop_s = float("nan")
    kill_at = t0 + max(hang_s, 25.0)  # the launchers escalate to SIGKILL by then
    orphans: dict[str, int] = {}  # exit status of nodes the launcher left behind
    while True:
        now = time.monotonic()
        procs.update({p: c for p, c in _descendants(proc.pid).items() if p not in procs})
        if proc.poll() is not None:
            for p in procs:
                code = _reap(p)
                if code is not None:
                    orphans[_node_name(procs[p])] = code
        living = [p for p in procs if _alive(p)]
        if proc.poll() is not None and not living:
            stop_s = now - t0
            break
        if not dumped and now - t0 > dump_s:
            dumped = True
            for p in living:
                name = _node_name(procs[p])
                slow.append(name)
                stacks.append(f"===== {name} (pid {p}) at {now - t0:.1f} s\n{procs[p]}\n"
                              f"{native_stacks(p)}")
        if now > kill_at:
            with_group = [proc.pid, *living]
            for p in with_group:
                with contextlib.suppress(ProcessLookupError, PermissionError):
                    os.killpg(p, signal.SIGKILL)
            proc.wait()
            stop_s = time.monotonic() - t0
            break
        time.sleep(0.02)
    for p in procs:  # the last ones, reaped after the loop saw them gone
        code = _reap(p)
        if code is not None:
            orphans[_node_name(procs[p])] = code
    reader.join(timeout=5.0)
    text = "\n".join(lines)
    status = {**_parse_status(launcher, text), **orphans}
    escalated = any(code in (-signal.SIGTERM, -signal.SIGKILL) for code in status.values())
    run = StopRun(launcher=launcher, signal=signal.Signals(sig).name, delay_s=round(delay_s, 2),
                  stop_s=round(stop_s, 3), launcher_status=int(proc.returncode),
                  node_status=status, slow_nodes=slow)
    run.hang = escalated or stop_s > hang_s or bool(NODE_FATAL.search(text))
    # ros2 launch installs no SIGTERM handler: it dies of the signal (status -15) and leaves
    # its processes (ros2/launch#666); those are counted through `orphans`.
    run.launcher_killed = launcher == "ros2" and proc.returncode == -signal.SIGTERM
    run.nonzero = (proc.returncode != 0 and not run.launcher_killed) or any(
        code != 0 for code in status.values())
    run.tracebacks = tracebacks_in(text)
    if run.hang or run.nonzero or stacks or run.tracebacks:
        out.mkdir(parents=True, exist_ok=True)
        log = out / f"run-{index:03d}-{launcher}-{run.signal}.log"
        log.write_text(text + "\n" + "\n".join(stacks))
        run.log = str(log)
    return run


def summarize(runs: list[StopRun]) -> dict[str, object]:
    """``{runs, clean, hangs, nonzero_exits, tracebacks_at_exit, ros2_launch_killed_by_sigterm,
    stop_s_p50, stop_s_p95, stop_s_max}``; a clean run has no hang, no non-zero exit and no
    traceback."""
    runs = [r for r in runs if not r.ended_early]
    times = sorted(r.stop_s for r in runs)

    def pct(q: float) -> float:
        if not times:
            return float("nan")
        return round(times[min(len(times) - 1, round(q * (len(times) - 1)))], 3)

    return {"runs": len(runs),
            "clean": sum(1 for r in runs if not (r.hang or r.nonzero or r.tracebacks)),
            "hangs": sum(1 for r in runs if r.hang),
            "nonzero_exits": sum(1 for r in runs if r.nonzero),
            "tracebacks_at_exit": sum(1 for r in runs if r.tracebacks),
            "ros2_launch_killed_by_sigterm": sum(1 for r in runs if r.launcher_killed),
            "stop_s_p50": round(statistics.median(times), 3) if times else float("nan"),
            "stop_s_p95": pct(0.95), "stop_s_max": pct(1.0)}


def cmd_bench_stop(args: argparse.Namespace) -> int:
    """Launch and stop the graph ``--runs`` times; print the stop times and every bad run."""
    import yaml

    from esc.launch import default_params_file

    if args.runs < 1:
        raise UserError("--runs must be at least 1")
    if not 0 <= args.min_s <= args.max_s:
        raise UserError("need 0 <= --min-s <= --max-s")
    launchers = [x.strip() for x in args.launchers.split(",") if x.strip()]
    if not launchers or any(x not in ("esc", "ros2") for x in launchers):
        raise UserError(f"--launchers: esc and/or ros2, not {args.launchers!r}")
    wanted = [x.strip().upper() for x in args.signals.split(",") if x.strip()]
    if not wanted or any(x not in ("SIGINT", "SIGTERM") for x in wanted):
        raise UserError(f"--signals: SIGINT and/or SIGTERM, not {args.signals!r}")
    modes = [m for m in MODES if m[0] in launchers and signal.Signals(m[1]).name in wanted]
    from esc.commands.preflight import need_domains, need_graph, need_psutil, need_ros2

    need_domains(args.domain_id, min(args.runs, 40))  # each run takes the next of 40
    need_graph(manager="ros2" in launchers)  # every check before the first run
    need_psutil("esc bench stop")
    if "ros2" in launchers:
        need_ros2()
    rng = random.Random(args.seed)
    out = Path(args.out)
    params = yaml.safe_load(default_params_file().read_text())
    params["sim_bridge_node"]["ros__parameters"].update(image_width=args.width,
                                                        image_height=args.height)
    if not _become_subreaper():
        print("stop: cannot adopt orphaned nodes (no PR_SET_CHILD_SUBREAPER): the exit status "
              "of nodes a dead launcher leaves is not seen", file=sys.stderr)
    runs: list[StopRun] = []
    with tempfile.TemporaryDirectory(prefix="esc-bench-stop-") as tmp:
        pfile = Path(tmp) / "params.yaml"
        pfile.write_text(yaml.safe_dump(params))
        ways = ", ".join(f"{a} {signal.Signals(s).name}" for a, s in modes)
        print(f"stop: {args.runs} runs of {args.episode} ({ways} in turn), stopped "
              f"{args.min_s:g}-{args.max_s:g} s after the start", flush=True)
        for i in range(args.runs):
            launcher, sig = modes[i % len(modes)]
            run = stop_once(launcher, sig, rng.uniform(args.min_s, args.max_s),
                            episode=args.episode, params=pfile,
                            domain_id=args.domain_id + i % 40, hang_s=args.hang_s,
                            dump_s=args.dump_s, out=out, index=i)
            runs.append(run)
            if run.ended_early:
                print(f"  {i + 1:>3}/{args.runs} {launcher:<4} {run.signal:<7}: the launcher "
                      f"exited (status {run.launcher_status}) before the signal at "
                      f"{run.delay_s:.2f} s; not counted. Its last lines:\n{run.log}",
                      flush=True)
                continue
            flag = "HANG" if run.hang else ("NONZERO" if run.nonzero else "ok")
            bad = {n: c for n, c in run.node_status.items() if c != 0}
            print(f"  {i + 1:>3}/{args.runs} {launcher:<4} {run.signal:<7} at "
                  f"{run.delay_s:5.2f} s: stopped in {run.stop_s:6.3f} s  {flag}"
                  + (f"  {bad}" if bad else "")
                  + (f"  slow: {run.slow_nodes}" if run.slow_nodes else "")
                  + (f"  TRACEBACK: {'; '.join(run.tracebacks)}" if run.tracebacks else "")
                  + (f"  log {run.log}" if run.log else ""), flush=True)
    summary = summarize(runs)
    print("  ".join(f"{k} {v}" for k, v in summary.items()))
    if args.json:
        print(json.dumps({**summary, "per_run": [asdict(r) for r in runs]}))
    return 0
