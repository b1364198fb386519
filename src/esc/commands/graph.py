"""``esc launch`` and ``esc demo``: the node graph as processes."""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path
from typing import Any

from esc.commands import UserError, emit_json


def parse_sets(items: list[str], nodes: list[str]) -> dict[str, dict[str, object]]:
    """``NODE.PARAM=VALUE`` overrides by node; raises UserError with the reason."""
    import yaml

    from esc.docs import node_parameters

    out: dict[str, dict[str, object]] = {}
    for item in items:
        key, sep, value = item.partition("=")
        node, dot, name = key.partition(".")
        if not sep or not dot or not name:
            raise UserError(f"--set {item!r}: expected NODE.PARAM=VALUE")
        if node not in nodes:
            raise UserError(f"--set {item!r}: no node {node!r} (nodes: {', '.join(nodes)})")
        known = node_parameters(node)
        if known is not None and name not in known:  # rclpy would ignore it without a word
            import difflib

            near = difflib.get_close_matches(name, sorted(known), n=3)
            raise UserError(f"--set {item!r}: {node} has no parameter {name!r}"
                            + (f" (did you mean {', '.join(near)}?)" if near else
                               " (esc info --params lists them)"))
        out.setdefault(node, {})[name] = yaml.safe_load(value) if value else ""
    return out


def _episode(args: argparse.Namespace) -> Any:
    """The ``--episode SPLIT/ID`` to run, or None; its goal becomes ``--goal`` when none is
    given, and a ``--goal`` of another object replaces the episode's (the same house and
    start; raises UserError for an unknown episode, or a goal its house cannot run)."""
    name = getattr(args, "episode", None)
    if not name:
        return None
    from esc.sim.episodes import EpisodeError, find_episode, with_goal

    try:
        _, ep = find_episode(name)
    except EpisodeError as exc:
        raise UserError(f"--episode {name!r}: {exc}") from None
    args.episode_goal = ""
    if args.goal and args.goal.strip().lower() != ep.goal:
        from esc.sim.generate import generate_house
        from esc.sim.navgrid import NavGrid

        house = generate_house(ep.house_seed, profile=ep.house_profile)
        try:
            ep = with_goal(ep, args.goal, house, NavGrid.from_house(house))
        except EpisodeError as exc:
            raise UserError(f"--goal {args.goal!r} with --episode {name}: {exc}") from None
        args.episode_goal = ep.goal
    args.goal = ep.goal
    return ep


def _metrics_dict(m: Any) -> dict[str, Any]:
    return {"episode_id": m.episode_id, "goal": m.goal, "success": bool(m.success),
            "spl": round(float(m.spl), 4), "softspl": round(float(m.softspl), 4),
            "steps": int(m.steps), "path_length_m": round(float(m.path_length_m), 3),
            "d0_m": round(float(m.d0_m), 3),
            "distance_to_goal_m": round(float(m.distance_to_goal_m), 3), "reason": m.reason}


def run_graph(args: argparse.Namespace) -> dict[str, Any]:
    """Start the graph (and a recorder), supervise it, stop it; return a summary."""
    from esc import launch
    from esc.params import load_param_file

    episode = _episode(args)

    params = Path(args.params) if args.params else launch.default_params_file()
    load_param_file(params)  # refuse a bad file before any node starts
    env = launch.launch_env(args.domain_id)
    if args.domain_id is not None:
        os.environ["ROS_DOMAIN_ID"] = str(args.domain_id)
    import tempfile

    scratch = tempfile.TemporaryDirectory(prefix="esc-launch-")
    argvs = []
    sets = parse_sets(getattr(args, "set", []) or [], [spec.name for spec in launch.GRAPH])
    ep = (None if episode is None else
          (args.episode.partition("/")[0], args.episode.partition("/")[2],
           episode.house_seed))  # the split's own id (a --goal of another object aside)
    try:
        chosen = launch.select_nodes(getattr(args, "nodes", None) or "all")
    except ValueError as exc:
        raise UserError(f"--nodes: {exc}") from None
    try:
        remaps = launch.camera_remaps(getattr(args, "camera", None) or "sim")
    except ValueError as exc:
        raise UserError(f"--camera: {exc}") from None
    for spec in launch.GRAPH:
        if spec.name not in chosen:
            continue
        overrides = launch.graph_overrides(spec, seed=args.seed, lockstep=args.lockstep,
                                           episode=ep, managed=True,
                                           episode_goal=getattr(args, "episode_goal", ""))
        overrides.update(sets.get(spec.name, {}))
        files = [params]
        if overrides:
            files.append(launch.write_overrides(spec, overrides, Path(scratch.name)))
        argvs.append((spec.name, launch.node_argv(
            spec, files, env, remaps if spec.name != launch.SIM_NODE else ())))
    if getattr(args, "one_process", False) and getattr(args, "respawn", False):
        raise UserError("--respawn restarts a dead node's process; with --one-process every "
                        "node shares one: use one of them")
    if getattr(args, "one_process", False):
        # The robot's nodes share a process; the simulator, which stands in for the robot's
        # camera driver and base, keeps its own (its EGL renderer is bound to its main thread).
        robot = [(n, a) for n, a in argvs if n != launch.SIM_NODE]
        if robot:
            argvs = [(n, a) for n, a in argvs if n == launch.SIM_NODE] + [
                ("graph_node", launch.one_process_argv(robot, env))]
    if args.record:
        from esc.bag.io import check_new_bag_dir

        check_new_bag_dir(Path(args.record))

    log_path = getattr(args, "log", None)
    log = Path(log_path).open("w") if log_path else None  # noqa: SIM115 - closed below
    sup = launch.Supervisor(out=log)
    summary: dict[str, Any] = {"params": str(params), "goal": args.goal, "nodes": {}}
    goal_pub = None
    with launch.StopRequested() as stop:
        if args.record:
            rec = sup.start("recorder", [sys.executable, "-m", "esc.cli", "bag", "record",
                                         args.record, "--compression", args.compression],
                            env, ready_marker="recording to ")
            if not rec.ready.wait(timeout=30.0):
                sup.stop()
                raise UserError("the recorder did not start within 30 s")
        respawn = bool(getattr(args, "respawn", False))
        for name, argv in argvs:  # the simulator is the world: never restarted mid-episode
            sup.start(name, argv, env, respawn=respawn and name not in launch.NOT_RESPAWNED)
        nodes_text = (f"{len(argvs)} processes (the robot's nodes in one)"
                      if any(n == "graph_node" for n, _ in argvs) else f"{len(argvs)} nodes")
        print(f"esc launch: started {nodes_text}"
              f"{' and a recorder' if args.record else ''} (Ctrl-C to stop)", flush=True)
        from esc.ros.goal import GoalPublisher

        # perception, reasoning and planner subscribe to the goal, and the recorder if any
        managed = [n for n in launch.MANAGED if n in chosen]
        goal_pub = GoalPublisher(args.goal or "", wait_for=3 + bool(args.record),
                                 held=bool(managed))
        up = _bring_up(goal_pub.node, managed, sup, stop) if managed else None
        goal_pub.release()  # the goal once the nodes are active
        if up is not None and up.error:
            print(f"esc launch: error: {up.error}; stopping the graph", file=sys.stderr,
                  flush=True)
            summary["lifecycle_error"] = up.error
        if up is not None:
            summary["lifecycle"] = up.timings()

        def planner_done() -> bool:
            s = goal_pub.last_status.get("/planner_node")
            return s is not None and s.phase == "done" and (
                bool(getattr(args, "until_stop", False)) or episode is not None)

        def finished() -> bool:  # the simulator ended the episode, or the planner stopped
            return bool(goal_pub.metrics) or planner_done()

        watch = _RespawnWatch(up.driver if up is not None else None, sup)
        if "lifecycle_error" in summary:
            reason, child = "lifecycle_error", None
        else:
            reason, child = launch.supervise(sup, stop, args.duration, done=finished,
                                             on_tick=watch.tick)
        if reason == "done":
            reason = "the episode ended" if goal_pub.metrics else "the planner stopped"
        # The agent's STOP (or the end of a cut-short run) goes to the simulator. On a
        # stop signal the metrics are worth 1 s at most: the user asked for a quick stop.
        wait_s = 1.0 if reason == "signal" else 10.0
        if episode is not None and child is None and reason != "lifecycle_error" and \
                not goal_pub.stop_episode(wait_s):
            print("esc launch: the simulator sent no episode metrics", file=sys.stderr)
        if args.record and (reason == "done" or goal_pub.metrics):
            time.sleep(1.0)  # let the recorder take the last messages
        if goal_pub.metrics:
            summary["episode"] = _metrics_dict(goal_pub.metrics[-1])
            e = summary["episode"]
            print(f"esc launch: episode {e['episode_id']} over ({e['reason']}): success="
                  f"{e['success']} spl={e['spl']:.3f} steps={e['steps']} path "
                  f"{e['path_length_m']:.2f} m", flush=True)
        summary["stopped_by"] = reason
        if child is not None:
            summary["crashed"] = child.name
            why = ("the episode ends: the simulator is not restarted"
                   if child.name in launch.NOT_RESPAWNED and episode is not None
                   else "stopping the graph")
            print(f"esc launch: {child.name} exited with status {child.proc.returncode}; "
                  f"{why}", file=sys.stderr, flush=True)
        # One line a reader of the log (and esc bench fuzz) can time the graph's end by.
        summary["stopping_at_unix"] = round(time.time(), 3)  # before any node is told
        print(f"esc launch: stopping the graph ({reason})", flush=True)
        codes = sup.stop(last=("recorder",))
        summary["nodes"] = codes
        summary["restarts"] = {c.name: c.restarts for c in sup.children if c.restarts}
        summary["status"] = {
            n: {"level": int(s.level), "phase": s.phase, "message": s.message}
            for n, s in goal_pub.last_status.items()
        }
        summary["stats"] = {n: [stats_dict(m) for m in lines]
                            for n, lines in goal_pub.stats.items()}
        goal_pub.close()
    scratch.cleanup()
    if log is not None:
        log.close()
    return summary


class _BringUp:
    """The lifecycle bring-up's result and the driver that did it (for respawned nodes)."""

    def __init__(self, driver: Any, result: Any) -> None:
        self.driver, self.result = driver, result
        self.ok, self.error = result.ok, result.error

    def timings(self) -> dict[str, dict[str, float]]:
        return dict(self.result.timings())


SERVICE_WAIT_S = 120.0  # s: a node's lifecycle services appear once it has imported and started
TRANSITION_TIMEOUT_S = 120.0  # s: configure loads the detector and the language model


def _bring_up(node: Any, names: list[str], sup: Any, stop: Any) -> _BringUp:
    """Configure every managed node, then activate each (esc.lifecycle_plan's order), over
    their lifecycle services; wait on the transitions and say how long each took."""
    from esc.ros.lifecycle_manager import LifecycleDriver

    driver = LifecycleDriver(node, names)
    start = time.monotonic()
    res = driver.drive("active", service_wait_s=SERVICE_WAIT_S,
                       transition_timeout_s=TRANSITION_TIMEOUT_S,
                       stop=lambda: bool(stop) or sup.first_exited() is not None)
    if res.ok:
        took = ", ".join(f"{n.removesuffix('_node')} {t.get('configure', 0.0):.1f} s"
                         for n, t in res.timings().items())
        print(f"esc launch: {len(names)} managed nodes active in "
              f"{time.monotonic() - start:.1f} s (configure: {took})", flush=True)
    elif res.error == "stopped":
        res.error = ""  # a stop signal, or a node that died: the supervising loop says so
    return _BringUp(driver, res)


class _RespawnWatch:
    """Brings a node that ``--respawn`` restarted (it starts unconfigured) back to active."""

    RETRY_S = 2.0  # s: between two tries on a restarted node that did not come up

    def __init__(self, driver: Any, sup: Any) -> None:
        self.driver, self.sup = driver, sup
        self.seen = {c.name: c.restarts for c in sup.children}
        self.next_try: dict[str, float] = {}
        self.said: set[tuple[str, int]] = set()

    def tick(self) -> None:
        if self.driver is None:
            return
        now = time.monotonic()
        for c in self.sup.children:
            if c.restarts == self.seen.get(c.name, 0) or c.name not in self.driver.names:
                continue
            if c.proc.poll() is not None or now < self.next_try.get(c.name, 0.0) or \
                    self.driver.wait_for_services([c.name], 0.0):
                continue  # dead again, or not up yet: a later tick
            res = self.driver.drive("active", [c.name], service_wait_s=1.0,
                                    transition_timeout_s=TRANSITION_TIMEOUT_S)
            if res.ok:
                self.seen[c.name] = c.restarts
                print(f"esc launch: {c.name} restarted and active again", flush=True)
            else:  # (its old process may still be in the graph for a moment): try again
                self.next_try[c.name] = time.monotonic() + self.RETRY_S
                if (c.name, c.restarts) not in self.said:
                    self.said.add((c.name, c.restarts))
                    print(f"esc launch: {c.name} restarted but not active yet: {res.error}",
                          file=sys.stderr, flush=True)


def stats_dict(m: Any) -> dict[str, Any]:
    """One statistics line of ``/esc/status`` as plain values."""
    def ms(v: float) -> float | None:
        return round(float(v), 1) if v == v else None  # NaN: no latency yet

    return {"rate_hz": round(float(m.rate_hz), 2),
            "latency_ms_p50": ms(m.latency_ms_p50), "latency_ms_p95": ms(m.latency_ms_p95),
            "processed": int(m.processed),
            "drops": dict(zip(m.drop_reasons, (int(v) for v in m.drop_counts), strict=True)),
            "stale": list(m.stale_inputs)}


def cmd_launch(args: argparse.Namespace) -> int:
    summary = run_graph(args)
    print("esc launch: stopped:", ", ".join(f"{k}={v}" for k, v in summary["nodes"].items()))
    if args.json:
        emit_json(summary)
    return 1 if "crashed" in summary or "lifecycle_error" in summary else 0


def cmd_demo(args: argparse.Namespace) -> int:
    from esc.demo import report

    out = Path(args.out)
    bag = out / "bag"
    if bag.exists():
        import shutil

        shutil.rmtree(bag)  # the demo's own output folder: rerunning replaces it
    out.mkdir(parents=True, exist_ok=True)
    args.record = str(bag)
    summary = run_graph(args)
    result = report(bag, out, summary)
    if args.json:
        emit_json(result)
    return 1 if "crashed" in summary else 0
