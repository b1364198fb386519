"""``esc bench fuzz``: malformed messages on every subscribed topic of a live graph.

The graph runs live (``esc launch --episode``) in its own ROS domain, with the episode's step
budget raised to ``--steps`` (the simulator's and the planner's ``max_steps``) so that it
cannot run out while the fuzz lasts. Once the planner is exploring, this process — rclpy and
the message packages only, no node code of ours — sends ``--messages`` malformed messages
round-robin over every topic a node subscribes to, malformed requests to
``/sim/reset_episode`` and junk goals to the ``find_object`` action (:mod:`esc.ros.fuzz`).
Then good data returns: the fuzz publishers go away and the episode's goal is latched again,
and the episode must finish.

A watcher polls every node's process from the start of the fuzz to the end of the run, so
each node's record says when it was gone; the launcher's report (``esc launch --json``)
gives its exit status, and its ``stopping the graph (REASON)`` line the moment the graph was
being stopped. A node is a **crash** when

* it exited with a status other than 0 (a negative status: killed by that signal), or
* it was gone before the graph was being stopped (whatever its status): the graph should
  have been up.

A node that exited with status 0 after the launcher began stopping the graph is not a crash,
whatever the reason the graph stopped; if that happened before the fuzz was over, the run
says ``ended_during_fuzz`` with the reason, and its fuzz did not reach a graph that was up the
whole time. Each node's record keeps its last lines and, when it printed one, its last
traceback. The log of a run with a crash is always kept under ``results/bench/fuzz/``.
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
from collections import Counter
from pathlib import Path
from typing import Any

import yaml

from esc.commands.faults import KILL_AFTER, ORDER, _node_pid, _pump, _Stream

DEFAULT_STEPS = 3000  # the episode's step budget while fuzzed: 300 s at the simulator's 10 Hz
KEEP_DIR = Path("results/bench/fuzz")  # where the log of a run with a crash is always kept
LAST_LINES = 15  # lines of each node's output kept in its record
GRAPH_STOPPING = "esc launch: stopping the graph ("


def parse_seeds(text: str) -> list[int]:
    """``"0-19"``, ``"3,5,8"`` or a mix (``"0-3,9"``): the seeds, in order.

    :raises ValueError: a part that is not an integer or a range ``A-B`` with ``A <= B``.

    >>> parse_seeds("0-3,9")
    [0, 1, 2, 3, 9]
    """
    out: list[int] = []
    for part in (p.strip() for p in text.split(",")):
        if not part:
            continue
        lo, dash, hi = part.partition("-")
        if dash and lo.strip().isdigit() and hi.strip().isdigit() and int(lo) <= int(hi):
            out.extend(range(int(lo), int(hi) + 1))
        elif not dash and part.lstrip("-").isdigit():
            out.append(int(part))
        else:
            raise ValueError(f"{part!r}: expected an integer or a range A-B")
    if not out:
        raise ValueError("no seeds")
    return out


def cmd_bench_fuzz(args: argparse.Namespace) -> int:
    """Fuzz every subscriber of a live graph, ``--runs`` times; per run and node: exit
    status, crash and its cause, errors logged, recovery; then a summary line."""
    from esc.commands import UserError
    from esc.launch import default_params_file
    from esc.sim.episodes import find_episode

    if args.messages < 1:
        raise UserError("--messages must be at least 1")
    if args.runs < 1:
        raise UserError("--runs must be at least 1")
    if args.steps < 1:
        raise UserError("--steps must be at least 1")
    try:
        seeds = (parse_seeds(args.seeds) if args.seeds
                 else [args.seed + i for i in range(args.runs)])
    except ValueError as exc:
        raise UserError(f"--seeds: {exc}") from None
    _, episode = find_episode(args.episode)
    from esc.commands.preflight import need_domains, need_graph, need_psutil

    need_domains(args.domain_id, min(len(seeds), 20))  # each run takes the next of 20
    need_graph()
    need_psutil("esc bench fuzz")
    params = yaml.safe_load(default_params_file().read_text())
    params["sim_bridge_node"]["ros__parameters"].update(image_width=args.width,
                                                        image_height=args.height)
    keep = Path(args.keep_dir)
    records = []
    print(f"fuzz: {len(seeds)} run(s) of {args.episode} live, {args.messages} messages each "
          f"(seeds {_seed_text(seeds)}); the episode's step budget is {args.steps} steps "
          f"({args.steps / 10:.0f} s at 10 Hz) so that the graph stays up for the whole fuzz",
          flush=True)
    with tempfile.TemporaryDirectory(prefix="esc-bench-fuzz-") as tmp:
        pfile = Path(tmp) / "params.yaml"
        pfile.write_text(yaml.safe_dump(params))
        for i, seed in enumerate(seeds):
            log = Path(args.log) if args.log and len(seeds) == 1 else (
                Path(args.log) / f"seed-{seed}.log" if args.log else None)
            if log is not None:
                log.parent.mkdir(parents=True, exist_ok=True)
            rec = fuzz_graph(args.episode, episode.goal, pfile, args.domain_id + i % 20,
                             args.messages, seed, args.timeout, log, steps=args.steps,
                             keep_dir=keep)
            records.append(rec)
            _print_run(i, len(seeds), rec)
    summary = summarize(records)
    print(summary_line(summary))
    if args.json:
        print(json.dumps({"summary": summary, "runs": records}))
    return 0 if summary["crashes"] == 0 else 1


def _seed_text(seeds: list[int]) -> str:
    if seeds == list(range(seeds[0], seeds[0] + len(seeds))) and len(seeds) > 2:
        return f"{seeds[0]}-{seeds[-1]}"
    return ",".join(map(str, seeds))


def _print_run(i: int, n: int, rec: dict[str, Any]) -> None:
    nodes = rec["nodes"]
    if not rec.get("fuzzed", True):
        print(f"[{i + 1}/{n}] seed {rec['seed']}: not fuzzed: the launcher ended with status "
              f"{rec['launcher_status']} before the episode was under way", flush=True)
    else:
        _print_fuzzed(i, n, rec)
    _print_nodes(nodes)
    if rec.get("log"):
        print(f"  log: {rec['log']}", flush=True)


def _print_fuzzed(i: int, n: int, rec: dict[str, Any]) -> None:
    print(f"[{i + 1}/{n}] seed {rec['seed']}: {rec['sent_total']} malformed messages on "
          f"{len(rec['sent'])} topics in {rec['fuzz_s']:.1f} s; graph up for the whole fuzz: "
          f"{not rec['ended_during_fuzz']}"
          + (f" (it was stopped during it: {rec['stopped_by']})" if rec["ended_during_fuzz"]
             else "")
          + f"; episode completed afterwards: {rec['completed']} ({rec.get('reason')}, "
          f"success={rec.get('success')})", flush=True)


def _print_nodes(nodes: dict[str, dict[str, Any]]) -> None:
    print(f"  {'node':<17} {'exit':>5} {'crash':>5} {'recovered':>9} {'errors':>6}  cause / "
          f"error kinds")
    for name, nd in nodes.items():
        what = nd["cause"] if nd["crash"] else "; ".join(nd["kinds"][:3])
        print(f"  {name:<17} {_status_text(nd['exit_status']):>5} {nd['crash']!s:>5} "
              f"{nd['recovered']!s:>9} {nd['error_lines']:>6}  {what}")
        if nd["crash"] and nd["traceback"]:
            print("    " + "\n    ".join(nd["traceback"][-6:]))


def _status_text(code: int | None) -> str:
    if code is None:
        return "?"
    if code < 0:
        try:
            return signal.Signals(-code).name
        except ValueError:
            return str(code)
    return str(code)


class _EndedEarlyError(Exception):
    """The launcher exited before the graph was up (a node failed to start, say)."""


def fuzz_graph(episode_id: str, goal: str, params: Path, domain_id: int, n_messages: int,
               seed: int, timeout_s: float, log_path: Path | None, *,
               steps: int = DEFAULT_STEPS, keep_dir: Path = KEEP_DIR) -> dict[str, Any]:
    """Start the graph live on ``episode_id`` (step budget ``steps``), fuzz it, let the
    episode finish; the run's record (see the module's docstring). The log goes to
    ``log_path`` when given, and under ``keep_dir`` whenever a node crashed."""
    cmd = [sys.executable, "-m", "esc.cli", "launch", "--episode", episode_id, "--params",
           str(params), "--domain-id", str(domain_id), "--json", "--duration", str(timeout_s),
           "--set", f"sim_bridge_node.max_steps={steps}",
           "--set", f"planner_node.max_steps={steps}"]
    env = dict(os.environ, PYTHONUNBUFFERED="1", ROS_DOMAIN_ID=str(domain_id),
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    proc = subprocess.Popen(cmd, env=env, text=True, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, start_new_session=True)
    stream = _Stream()
    pump = threading.Thread(target=_pump, args=(proc, stream), daemon=True)
    pump.start()
    t_start = time.monotonic()
    wall_offset = time.time() - t_start  # unix time = monotonic + this
    got: dict[str, Any] | None = None
    pids: dict[str, int | None] = {}
    gone: dict[str, float] = {}  # node -> monotonic time it was first seen gone
    watching = threading.Event()
    t_fuzz_end = None
    try:
        while proc.poll() is None and time.monotonic() - t_start < timeout_s:
            if stream.find(KILL_AFTER) is not None:
                break
            time.sleep(0.1)
        if proc.poll() is not None:  # the launcher ended before the episode was under way
            raise _EndedEarlyError
        pids = {n: _node_pid(proc.pid, n) for n in ORDER}
        watcher = threading.Thread(target=_watch, args=(pids, gone, watching), daemon=True)
        watcher.start()
        print(f"  fuzzing {n_messages} messages (seed {seed}) ...", flush=True)
        with open(os.devnull, "w") as devnull:
            from esc.ros.fuzz import send_fuzz  # rclpy: only when the command runs

            got = send_fuzz(domain_id, n_messages, seed, goal, devnull)
        t_fuzz_end = time.monotonic()
        proc.wait(timeout=timeout_s + 60)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGINT)
        proc.wait(timeout=60)
    except _EndedEarlyError:  # nothing fuzzed: each node is "not running when the fuzz began"
        print(f"  the launcher ended with status {proc.returncode} before the episode was "
              "under way; nothing fuzzed", flush=True)
    finally:
        watching.set()
        if got is not None:
            got["ex"].shutdown()
            got["node"].destroy_node()
            got["ctx"].try_shutdown()
        pump.join(timeout=5)
    with stream.lock:
        timed = list(stream.lines)
    text = [line for _, line in timed]
    summary = _launcher_summary(text)
    # When the launcher began stopping the graph: its own clock, read before it told any
    # node (the line's arrival here can lag behind a node's exit on a loaded machine).
    stamp = summary.get("stopping_at_unix")
    t_stop = (float(stamp) - wall_offset if isinstance(stamp, (int, float)) else
              next((t for t, line in timed if line.startswith(GRAPH_STOPPING)), None))
    status = got["status"] if got else []
    t0, t_good = (got["t0"], got["t_good"]) if got else (t_start, t_start)
    t_fuzz_end = t_fuzz_end or time.monotonic()
    codes: dict[str, int] = summary.get("nodes", {})
    ep = summary.get("episode")
    completed = ep is not None
    nodes: dict[str, dict[str, Any]] = {}
    for name in ORDER:
        mine = [(t, m) for t, m in status if m.node.lstrip("/") == name]
        errors = [m.message for t, m in mine if t0 <= t <= t_good and m.level == 2]
        after = [m for t, m in mine if t > t_good]
        out = [line[len(name) + 3:] for line in text if line.startswith(f"[{name}] ")]
        gone_at = gone.get(name)
        code = codes.get(name)
        crash, cause = classify(code, gone_at, t_stop, pids.get(name) is not None)
        if summary.get("crashed") == name and not crash:  # the launcher saw it go first
            crash, cause = True, f"gone at status {code} while the graph was up"
        nodes[name] = {
            "exit_status": code, "signal": _signal_name(code), "crash": crash, "cause": cause,
            "alive_after_fuzz": gone_at is None or gone_at > t_fuzz_end,
            "gone_at_s": None if gone_at is None else round(gone_at - t0, 2),
            "recovered": (gone_at is None or gone_at > t_fuzz_end) and completed and not crash,
            "error_lines": len(errors), "lines_after": len(after),
            "kinds": sorted({e.split(":")[0][:60] for e in errors}),
            "last_lines": out[-LAST_LINES:], "traceback": last_traceback(out)}
    ended_during = t_stop is not None and t_stop < t_fuzz_end
    rec: dict[str, Any] = {
        "seed": seed, "steps_budget": steps, "nodes": nodes,
        "crashes": sum(1 for n in nodes.values() if n["crash"]), "completed": completed,
        "ended_during_fuzz": ended_during, "stopped_by": summary.get("stopped_by"),
        "graph_stopped_at_s": None if t_stop is None else round(t_stop - t0, 2),
        "fuzz_end_s": round(t_fuzz_end - t0, 2), "launcher_status": proc.returncode,
        "sent": got["sent"] if got else {},
        "sent_total": sum(got["sent"].values()) if got else 0,
        "fuzz_s": got["fuzz_s"] if got else 0.0, "fuzzed": got is not None,
        "seconds": round(time.monotonic() - t_start, 1), "log": None}
    if ep is not None:
        rec.update(success=bool(ep["success"]), reason=ep["reason"], steps=int(ep["steps"]))
    where = log_path
    if rec["crashes"] and where is None:
        keep_dir.mkdir(parents=True, exist_ok=True)
        where = keep_dir / f"seed-{seed}-{time.strftime('%Y%m%d-%H%M%S')}.log"
    if where is not None:
        where.write_text("\n".join(text) + "\n")
        rec["log"] = str(where)
    return rec


def classify(code: int | None, gone_at: float | None, t_stop: float | None,
             had_pid: bool) -> tuple[bool, str]:
    """Whether one node crashed, and why (see the module's docstring).

    :param code: its exit status from the launcher's report (None: not reported).
    :param gone_at: when it was first seen gone (None: alive until the watch ended).
    :param t_stop: when the launcher began stopping the graph (None: it never said so).
    :param had_pid: its process was found when the fuzz began.

    >>> classify(0, 10.0, 9.0, True)
    (False, '')
    >>> classify(0, 8.0, 9.0, True)
    (True, 'gone at status 0 while the graph was up')
    >>> classify(-11, 10.0, 9.0, True)
    (True, 'killed by SIGSEGV')
    """
    if not had_pid:
        return True, "not running when the fuzz began"
    if code is not None and code != 0:
        return True, (f"killed by {_signal_name(code)}" if code < 0 else f"exit status {code}")
    if gone_at is not None and (t_stop is None or gone_at < t_stop):
        return True, (f"gone at status {code} while the graph was up" if code is not None
                      else "gone while the graph was up (exit status not reported)")
    return False, ""


def _signal_name(code: int | None) -> str | None:
    if code is None or code >= 0:
        return None
    try:
        return signal.Signals(-code).name
    except ValueError:
        return f"signal {-code}"


def last_traceback(lines: list[str]) -> list[str]:
    """The last Python traceback in a node's output lines (from its ``Traceback`` or
    ``Exception ignored`` line through the exception's line), or ``[]``.

    >>> last_traceback(["ok", "Traceback (most recent call last):", '  File "a.py"',
    ...                 "ValueError: x", "after"])
    ['Traceback (most recent call last):', '  File "a.py"', 'ValueError: x']
    """
    start = None
    for i, line in enumerate(lines):
        opens = line.startswith(("Traceback (most recent call last)", "Exception ignored in"))
        if opens and not (i and lines[i - 1].startswith("Exception ignored in")):
            start = i
    if start is None:
        return []
    block = [lines[start]]
    for line in lines[start + 1:]:
        block.append(line)
        if line and not line.startswith((" ", "Traceback", "Exception ignored", "During",
                                         "The above")):
            break
    return block


def _launcher_summary(text: list[str]) -> dict[str, Any]:
    for line in reversed(text):
        if line.startswith("{"):
            try:
                out = json.loads(line)
            except ValueError:
                continue
            if isinstance(out, dict):
                return out
    return {}


def _watch(pids: dict[str, int | None], gone: dict[str, float],
           stop: threading.Event) -> None:
    """Note the first moment each node's process is gone, every 50 ms, until ``stop``."""
    from esc.commands.stopbench import _alive

    while not stop.is_set():
        now = time.monotonic()
        for name, pid in pids.items():
            if pid is not None and name not in gone and not _alive(pid):
                gone[name] = now
        if len(gone) == sum(1 for p in pids.values() if p is not None):
            return
        time.sleep(0.05)


def summarize(records: list[dict[str, Any]]) -> dict[str, Any]:
    """Crashes in all, by node and by cause; runs whose graph was stopped during the fuzz;
    episodes completed afterwards, and how many of them the robot still won (a graph that
    answers but lost what it needs, a latched table say, completes and fails)."""
    by_node: Counter[str] = Counter()
    by_cause: Counter[str] = Counter()
    for r in records:
        for name, n in r["nodes"].items():
            if n["crash"]:
                by_node[name] += 1
                by_cause[n["cause"]] += 1
    return {"runs": len(records), "crashes": sum(by_node.values()),
            "runs_with_a_crash": sum(1 for r in records if r["crashes"]),
            "crashes_by_node": dict(by_node), "crashes_by_cause": dict(by_cause),
            "ended_during_fuzz": sum(1 for r in records if r["ended_during_fuzz"]),
            "completed_afterwards": sum(1 for r in records if r["completed"]),
            "succeeded_afterwards": sum(1 for r in records if r.get("success")),
            "messages": sum(r["sent_total"] for r in records),
            "tracebacks": sum(1 for r in records for n in r["nodes"].values()
                              if n["traceback"]),
            "logs": [r["log"] for r in records if r["crashes"] and r["log"]]}


def summary_line(s: dict[str, Any]) -> str:
    """The one line ``esc bench fuzz`` ends with."""
    by_node = ", ".join(f"{k} {v}" for k, v in s["crashes_by_node"].items()) or "none"
    by_cause = "; ".join(f"{k}: {v}" for k, v in s["crashes_by_cause"].items()) or "none"
    return (f"runs {s['runs']}  crashes {s['crashes']} (by node: {by_node}; by cause: "
            f"{by_cause})  graph stopped during the fuzz {s['ended_during_fuzz']}  "
            f"completed afterwards {s['completed_afterwards']}/{s['runs']} (succeeded "
            f"{s['succeeded_afterwards']})  "
            f"tracebacks {s['tracebacks']}  messages {s['messages']}")
