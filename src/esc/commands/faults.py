"""``esc bench faults``: kill one node with SIGKILL mid-episode and see whether the run survives.

Each run is ``esc launch --respawn --episode SPLIT/ID --json`` in its own ROS domain (lockstep
or realtime). Once the planner has finished its look-around ("exploring"), the chosen node's
process gets SIGKILL. Reported per run: whether the episode completed (the simulator's metrics
came), its result, and the recovery time: from the kill until the restarted process printed
its first line again (its node is up; what it lost is rebuilt from latched topics and fresh
frames). The simulator is killed last: it is the world, not restarted, and its death must end
the episode with that reason.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

ORDER = ("perception_node", "reasoning_node", "planner_node", "mapping_node", "sim_bridge_node")
KILL_AFTER = "look-around done: exploring"  # the planner's line: the episode is under way


@dataclass
class _Stream:
    """The launcher's output, line by line with arrival times (monotonic s)."""

    lines: list[tuple[float, str]] = field(default_factory=list)
    lock: threading.Lock = field(default_factory=threading.Lock)

    def find(self, text: str, after: float = -1.0) -> float | None:
        with self.lock:
            return next((t for t, line in self.lines if t > after and text in line), None)


def _pump(proc: subprocess.Popen[str], stream: _Stream) -> None:
    assert proc.stdout is not None
    for line in proc.stdout:
        with stream.lock:
            stream.lines.append((time.monotonic(), line.rstrip("\n")))


def _node_pid(launcher_pid: int, node: str) -> int | None:
    import psutil  # type: ignore[import-untyped]

    try:
        children = psutil.Process(launcher_pid).children(recursive=True)
    except psutil.NoSuchProcess:  # the launcher has ended: it has no nodes
        return None
    for p in children:
        try:
            if any(part.endswith(f"/{node}") for part in p.cmdline()):
                return int(p.pid)
        except psutil.Error:
            continue
    return None


def run_with_fault(episode: str, node: str | None, lockstep: bool, params: Path,
                   domain_id: int, timeout_s: float, log: Path | None = None) -> dict[str, Any]:
    """One episode through ``esc launch --respawn``, ``node`` killed mid-episode (None: no
    fault, the reference run). Returns its record (see the module's docstring)."""
    cmd = [sys.executable, "-m", "esc.cli", "launch", "--respawn", "--episode", episode,
           "--params", str(params), "--domain-id", str(domain_id), "--json",
           "--duration", str(timeout_s)]
    if lockstep:
        cmd.append("--lockstep")
    env = dict(os.environ, PYTHONUNBUFFERED="1", ROS_DOMAIN_ID=str(domain_id),
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    proc = subprocess.Popen(cmd, env=env, text=True, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, start_new_session=True)
    stream = _Stream()
    pump = threading.Thread(target=_pump, args=(proc, stream), daemon=True)
    pump.start()
    rec: dict[str, Any] = {"node": node or "none", "mode": "lockstep" if lockstep else
                           "realtime", "killed": False, "recovery_s": None}
    t_start = time.monotonic()
    try:
        if node is not None:
            while proc.poll() is None and time.monotonic() - t_start < timeout_s:
                if stream.find(KILL_AFTER) is not None:
                    break
                time.sleep(0.1)
            pid = _node_pid(proc.pid, node)
            if pid is not None and proc.poll() is None:
                os.kill(pid, signal.SIGKILL)
                t_kill = time.monotonic()
                rec["killed"] = True
                rec["killed_after_s"] = round(t_kill - t_start, 1)
                if node != "sim_bridge_node":
                    # The restarted process's first line (the launcher prefixes it).
                    while proc.poll() is None and time.monotonic() - t_kill < 120:
                        restarted = stream.find(f"[launch] {node} exited", t_kill)
                        if restarted is not None:
                            first = stream.find(f"[{node}]", restarted)
                            if first is not None:
                                rec["recovery_s"] = round(first - t_kill, 2)
                                break
                        time.sleep(0.1)
        proc.wait(timeout=timeout_s + 120)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGINT)
        proc.wait(timeout=60)
    finally:
        pump.join(timeout=5)
    with stream.lock:
        text = [line for _, line in stream.lines]
    if log is not None:
        log.write_text("\n".join(text) + "\n")
    summary: dict[str, Any] = {}
    for line in reversed(text):
        if line.startswith("{"):
            try:
                summary = json.loads(line)
                break
            except ValueError:
                continue
    ep = summary.get("episode")
    rec.update(completed=ep is not None, exit_status=proc.returncode,
               seconds=round(time.monotonic() - t_start, 1),
               restarts=summary.get("restarts", {}),
               crashed=summary.get("crashed"))
    if ep is not None:
        rec.update(success=bool(ep["success"]), spl=round(float(ep["spl"]), 3),
                   steps=int(ep["steps"]), reason=ep["reason"])
    ended = [line for line in text if "exited with status" in line and "episode ends" in line]
    if ended:
        rec["end_line"] = ended[-1]
    return rec


def cmd_bench_faults(args: argparse.Namespace) -> int:
    """Kill each node in turn mid-episode, in lockstep and realtime; print what survived."""
    from esc.commands import UserError
    from esc.launch import default_params_file

    nodes = [n.strip() for n in args.nodes.split(",")] if args.nodes else list(ORDER)
    unknown = [n for n in nodes if n not in ORDER and n != "none"]
    if unknown:
        raise UserError(f"--nodes: unknown {', '.join(unknown)} (known: {', '.join(ORDER)})")
    modes = [m.strip() for m in args.modes.split(",")]
    if not set(modes) <= {"lockstep", "realtime"} or not modes:
        raise UserError("--modes: lockstep, realtime or both")
    from esc.commands.preflight import need_domains, need_graph, need_psutil

    need_domains(args.domain_id, len(modes) * len(nodes))  # each run takes the next
    need_graph()
    need_psutil("esc bench faults")
    params = yaml.safe_load(default_params_file().read_text())
    params["sim_bridge_node"]["ros__parameters"].update(image_width=args.width,
                                                        image_height=args.height)
    records = []
    with tempfile.TemporaryDirectory(prefix="esc-bench-faults-") as tmp:
        pfile = Path(tmp) / "params.yaml"
        pfile.write_text(yaml.safe_dump(params))
        runs = [(m, n) for m in modes for n in nodes]
        for i, (mode, node) in enumerate(runs):
            print(f"[{i + 1}/{len(runs)}] {mode}: kill {node} mid-episode on {args.episode} ...",
                  flush=True)
            log = Path(args.log_dir) / f"{mode}_{node}.log" if args.log_dir else None
            if log is not None:
                log.parent.mkdir(parents=True, exist_ok=True)
            rec = run_with_fault(args.episode, None if node == "none" else node,
                                 mode == "lockstep", pfile, args.domain_id + i, args.timeout,
                                 log)
            records.append(rec)
            print(f"    completed={rec['completed']} recovery_s={rec['recovery_s']} "
                  f"success={rec.get('success')} steps={rec.get('steps')} "
                  f"reason={rec.get('reason')!r} ({rec['seconds']} s)", flush=True)
    print(f"{'mode':<9} {'killed':<16} {'completed':>9} {'recovery s':>10} {'success':>8} "
          f"{'steps':>6}  reason")
    for r in records:
        print(f"{r['mode']:<9} {r['node']:<16} {r['completed']!s:>9} {r['recovery_s']!s:>10} "
              f"{r.get('success')!s:>8} {r.get('steps')!s:>6}  {r.get('reason', '')}"
              f"{'  ' + r['end_line'] if 'end_line' in r else ''}")
    if args.json:
        print(json.dumps({"runs": records}))
    return 0
