"""``esc bench fuzz``: malformed messages on every subscribed topic of a live graph.

The graph runs live (``esc launch --episode``) in its own ROS domain. Once the planner is
exploring, this process — rclpy and the message packages only, no node code of ours — sends
``--messages`` malformed messages round-robin over every topic a node subscribes to, malformed
requests to ``/sim/reset_episode`` and junk goals to the ``find_object`` action
(:mod:`esc.ros.fuzz`). Then good data returns: the fuzz publishers go away and the episode's
goal is latched again. Reported per node: alive, the ERROR lines it published during the fuzz
(rate-limited: one per kind every 5 s), the status lines it published after good data
returned; and whether the episode completed afterwards (every node working again).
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
from pathlib import Path
from typing import Any

import yaml

from esc.commands.faults import KILL_AFTER, ORDER, _node_pid, _pump, _Stream


def cmd_bench_fuzz(args: argparse.Namespace) -> int:
    """Fuzz every subscriber of a live graph; report per node alive, errors, recovery."""
    from esc.commands import UserError
    from esc.launch import default_params_file
    from esc.sim.episodes import find_episode

    if args.messages < 1:
        raise UserError("--messages must be at least 1")
    _, episode = find_episode(args.episode)
    params = yaml.safe_load(default_params_file().read_text())
    params["sim_bridge_node"]["ros__parameters"].update(image_width=args.width,
                                                        image_height=args.height)
    with tempfile.TemporaryDirectory(prefix="esc-bench-fuzz-") as tmp:
        pfile = Path(tmp) / "params.yaml"
        pfile.write_text(yaml.safe_dump(params))
        rec = fuzz_graph(args.episode, episode.goal, pfile, args.domain_id, args.messages,
                         args.seed, args.timeout, Path(args.log) if args.log else None)
    nodes = rec["nodes"]
    print(f"{rec['sent_total']} malformed messages on {len(rec['sent'])} topics in "
          f"{rec['fuzz_s']:.1f} s; episode completed afterwards: {rec['completed']} "
          f"({rec.get('reason')}, success={rec.get('success')})")
    print(f"{'node':<17} {'alive':>5} {'recovered':>9} {'error lines':>11}  kinds")
    for name, n in nodes.items():
        print(f"{name:<17} {n['alive']!s:>5} {n['recovered']!s:>9} {n['error_lines']:>11}  "
              f"{'; '.join(n['kinds'][:4])}")
    print(f"crashes: {rec['crashes']}")
    if args.json:
        print(json.dumps({**{k: {x: v[x] for x in ('alive', 'recovered', 'error_lines')}
                             for k, v in nodes.items()}, "crashes": rec["crashes"],
                          "completed": rec["completed"], "sent": rec["sent"]}))
    return 0 if rec["crashes"] == 0 else 1


def fuzz_graph(episode_id: str, goal: str, params: Path, domain_id: int, n_messages: int,
               seed: int, timeout_s: float, log_path: Path | None) -> dict[str, Any]:
    """Start the graph live on ``episode_id``, fuzz it, let the episode finish; the record."""
    cmd = [sys.executable, "-m", "esc.cli", "launch", "--episode", episode_id, "--params",
           str(params), "--domain-id", str(domain_id), "--json", "--duration", str(timeout_s)]
    env = dict(os.environ, PYTHONUNBUFFERED="1", ROS_DOMAIN_ID=str(domain_id),
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    proc = subprocess.Popen(cmd, env=env, text=True, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, start_new_session=True)
    stream = _Stream()
    threading.Thread(target=_pump, args=(proc, stream), daemon=True).start()
    t_start = time.monotonic()
    got: dict[str, Any] | None = None
    alive: dict[str, bool] = {}
    try:
        while proc.poll() is None and time.monotonic() - t_start < timeout_s:
            if stream.find(KILL_AFTER) is not None:
                break
            time.sleep(0.1)
        pids = {n: _node_pid(proc.pid, n) for n in ORDER}
        print(f"fuzzing {n_messages} messages ...", flush=True)
        with open(os.devnull, "w") as devnull:
            from esc.ros.fuzz import send_fuzz  # rclpy: only when the command runs

            got = send_fuzz(domain_id, n_messages, seed, goal, devnull)
        alive = {n: pid is not None and _alive(pid) for n, pid in pids.items()}
        proc.wait(timeout=timeout_s + 60)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGINT)
        proc.wait(timeout=60)
    finally:
        if got is not None:
            got["ex"].shutdown()
            got["node"].destroy_node()
            got["ctx"].try_shutdown()
    with stream.lock:
        text = [line for _, line in stream.lines]
    if log_path is not None:
        log_path.write_text("\n".join(text) + "\n")
    summary: dict[str, Any] = {}
    for line in reversed(text):
        if line.startswith("{"):
            try:
                summary = json.loads(line)
                break
            except ValueError:
                continue
    ep = summary.get("episode")
    completed = ep is not None
    status = got["status"] if got else []
    t0, t_good = (got["t0"], got["t_good"]) if got else (0.0, 0.0)
    nodes: dict[str, dict[str, Any]] = {}
    for name in ORDER:
        mine = [(t, m) for t, m in status if m.node.lstrip("/") == name]
        errors = [m.message for t, m in mine if t0 <= t <= t_good and m.level == 2]
        after = [m for t, m in mine if t > t_good]
        kinds = sorted({e.split(":")[0][:60] for e in errors})
        nodes[name] = {"alive": alive.get(name, False),
                       "recovered": alive.get(name, False) and completed,
                       "error_lines": len(errors), "lines_after": len(after), "kinds": kinds}
    crashes = sum(1 for n in nodes.values() if not n["alive"])
    rec: dict[str, Any] = {"nodes": nodes, "crashes": crashes, "completed": completed,
                           "sent": got["sent"] if got else {},
                           "sent_total": sum(got["sent"].values()) if got else 0,
                           "fuzz_s": got["fuzz_s"] if got else 0.0,
                           "seconds": round(time.monotonic() - t_start, 1)}
    if ep is not None:
        rec.update(success=bool(ep["success"]), reason=ep["reason"], steps=int(ep["steps"]))
    return rec


def _alive(pid: int) -> bool:
    import psutil  # type: ignore[import-untyped]

    try:
        p = psutil.Process(pid)
        return bool(p.is_running() and p.status() != psutil.STATUS_ZOMBIE)
    except psutil.Error:
        return False
