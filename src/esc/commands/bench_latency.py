"""The measurement behind ``esc bench latency``: one live run of the whole graph, its latency
figures and the CPU time of its processes; :mod:`esc.commands.bench` prints them.

It stays in the commands layer because it runs the graph through
:func:`esc.commands.graph.run_graph` (``esc launch``'s supervisor loop, which prints and raises
:class:`~esc.commands.UserError` itself), and ``esc.eval`` may not import the commands.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path
from typing import Any


def measure_latency(width: int, height: int, episode: str, seconds: float,
                    domain_id: int | None, log: str | None = None, one_process: bool = False,
                    progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Run the graph live (the default parameters at ``width`` x ``height``) on ``episode``
    (SPLIT/ID) for at most ``seconds``; ``one_process`` puts the robot's nodes in one process.
    ``log`` keeps the nodes' output (default: a temporary file). ``progress`` gets the line
    saying what runs; ``run_graph`` prints its own ``esc launch:`` lines.

    Returns what ``esc bench latency --json`` prints for one run:

    - ``one_process`` (bool), ``size`` ("WxH"), ``episode`` (the simulator's episode metrics,
      or None when the run ended without them);
    - ``frame_to_cmd_ms_p50``, ``frame_to_cmd_ms_p95``: camera frame to the first /cmd_vel
      decided on a map that includes it, ms (the planner's last statistics; None without);
    - ``control_hz``: the planner's control rate, median of its statistics periods (the first
      and last left out when there are three or more), Hz;
    - ``cpu_s``: user + system CPU time of the graph's processes, s; ``cpu_s_per_step``: per
      simulator step of the episode, s (None without steps);
    - ``drops``: node -> its last drop counters; ``nodes``: node -> its last ``rate_hz``,
      ``latency_ms_p50``, ``latency_ms_p95`` and ``processed``.

    :raises UserError: when a node exits during the run.
    """
    import resource
    import statistics
    import tempfile

    import yaml

    from esc.commands import UserError
    from esc.commands.graph import run_graph
    from esc.launch import default_params_file

    say = progress if progress is not None else (lambda _: None)
    params = yaml.safe_load(default_params_file().read_text())
    params["sim_bridge_node"]["ros__parameters"].update(image_width=width, image_height=height)
    with tempfile.TemporaryDirectory(prefix="esc-bench-latency-") as tmp:
        pfile = Path(tmp) / "params.yaml"
        pfile.write_text(yaml.safe_dump(params))
        log_path = Path(log) if log else Path(tmp) / "graph.log"
        how = "the robot's nodes in one process" if one_process else "one process per node"
        say(f"live graph ({how}) at {width}x{height} on episode {episode} for at most "
            f"{seconds:g} s (node output: {log_path}) ...")
        run_args = argparse.Namespace(
            params=str(pfile), goal=None, seed=None, duration=seconds, domain_id=domain_id,
            lockstep=False, episode=episode, set=[], record=None, compression="none",
            json=False, until_stop=False, log=str(log_path), one_process=one_process)
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        summary = run_graph(run_args)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if "crashed" in summary:
        raise UserError(f"{summary['crashed']} exited during the run; see {log_path}")
    stats = summary.get("stats", {})

    def last(node: str) -> dict[str, Any]:
        lines = [x for x in stats.get(node, []) if x["processed"] > 0]
        return lines[-1] if lines else {}

    planner_lines = [x for x in stats.get("/planner_node", []) if x["processed"] > 0]
    rates = [x["rate_hz"] for x in planner_lines[1:-1]] or [x["rate_hz"] for x in planner_lines]
    cpu_s = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    wall = summary.get("episode", {}) or {}
    return {
        "one_process": one_process,
        "size": f"{width}x{height}", "episode": summary.get("episode"),
        "frame_to_cmd_ms_p50": last("/planner_node").get("latency_ms_p50"),
        "frame_to_cmd_ms_p95": last("/planner_node").get("latency_ms_p95"),
        "control_hz": round(statistics.median(rates), 2) if rates else None,
        "cpu_s": round(cpu_s, 1),
        "cpu_s_per_step": round(cpu_s / wall["steps"], 3) if wall.get("steps") else None,
        "drops": {n.lstrip("/"): last(n).get("drops", {}) for n in sorted(stats)},
        "nodes": {n.lstrip("/"): {k: last(n).get(k) for k in
                                  ("rate_hz", "latency_ms_p50", "latency_ms_p95", "processed")}
                  for n in sorted(stats)}}
