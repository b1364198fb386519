"""The ``esc`` command line.

Subcommands that report figures take ``--json`` and then print one JSON object as the last
line of their output. Errors a user can fix (a missing bag, a bad parameter file, an unbuilt
workspace) print one ``esc: error: ...`` line and exit with status 2.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from esc import __version__


class UserError(Exception):
    """An error the user can fix; printed as one line."""


def _emit_json(obj: dict[str, Any]) -> None:
    print(json.dumps(obj, sort_keys=True))


def _human_size(n: float) -> str:
    for unit in ("B", "KiB", "MiB", "GiB"):
        if n < 1024 or unit == "GiB":
            return f"{n:.1f} {unit}" if unit != "B" else f"{int(n)} B"
        n /= 1024
    return f"{n:.1f} GiB"


# -- bag ----------------------------------------------------------------------------------
def cmd_bag_info(args: argparse.Namespace) -> int:
    from dataclasses import asdict

    from esc.bag import bag_info

    info = bag_info(args.bag)
    print(f"Bag:         {info.path}")
    print(f"Storage:     {info.storage} (compression: {info.compression})")
    print(f"Size:        {_human_size(info.size_bytes)}")
    print(f"Duration:    {info.duration_s:.3f} s")
    print(f"Messages:    {info.messages}")
    print("Topics:")
    width = max((len(t.name) for t in info.topics), default=0)
    for t in info.topics:
        q = t.qos[0] if t.qos else {}
        qos = f"{q.get('reliability', '?')}/{q.get('durability', '?')}" if q else "-"
        print(f"  {t.name:<{width}}  {t.count:>7}  {t.type}  [{qos}]")
    if args.json:
        obj = asdict(info)
        obj["duration_s"] = info.duration_s
        _emit_json(obj)
    return 0


def cmd_bag_record(args: argparse.Namespace) -> int:
    from esc.ros.bag_record import record

    counts = record(Path(args.bag), args.topics or None, args.all, args.compression,
                    args.discovery_timeout, args.duration)
    total = sum(counts.values())
    print(f"wrote {total} messages on {len(counts)} topics to {args.bag}")
    for name, n in sorted(counts.items()):
        print(f"  {name}: {n}")
    return 0


def cmd_bag_play(args: argparse.Namespace) -> int:
    from esc.ros.bag_play import play

    counts = play(Path(args.bag), args.topics or None, args.rate, args.loop, not args.no_clock,
                  args.delay)
    print(f"published {sum(counts.values())} messages on {len(counts)} topics")
    return 0


# -- launch -------------------------------------------------------------------------------
def _default_params() -> Path:
    from esc import ament

    try:
        return ament.share_dir("esc_bringup") / "params" / "esc.yaml"
    except ament.NotInstalledError:
        return Path(__file__).resolve().parents[1] / "esc_bringup" / "params" / "esc.yaml"


def _launch_env(args: argparse.Namespace) -> dict[str, str]:
    env = dict(os.environ)
    if args.domain_id is not None:
        env["ROS_DOMAIN_ID"] = str(args.domain_id)
    profile = Path(__file__).resolve().parents[1] / "esc_bringup" / "config" / "fastdds_shm.xml"
    try:
        from esc import ament

        profile = ament.share_dir("esc_bringup") / "config" / "fastdds_shm.xml"
    except Exception:
        pass
    env.setdefault("FASTRTPS_DEFAULT_PROFILES_FILE", str(profile))
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    env["PYTHONUNBUFFERED"] = "1"
    return env


def run_graph(args: argparse.Namespace) -> dict[str, Any]:
    """Start the graph (and a recorder), supervise it, stop it; return a summary."""
    from esc import launch
    from esc.params import load_param_file

    params = Path(args.params) if args.params else _default_params()
    load_param_file(params)  # refuse a bad file before any node starts
    env = _launch_env(args)
    if args.domain_id is not None:
        os.environ["ROS_DOMAIN_ID"] = str(args.domain_id)
    import tempfile

    scratch = tempfile.TemporaryDirectory(prefix="esc-launch-")
    argvs = []
    for spec in launch.GRAPH:
        overrides: dict[str, object] = {}
        if spec.executable == "sim_bridge_node":
            if args.seed is not None:
                overrides["house_seed"] = int(args.seed)
            if args.lockstep:
                overrides["mode"] = "lockstep"
        files = [params]
        if overrides:
            files.append(launch.write_overrides(spec, overrides, Path(scratch.name)))
        argvs.append((spec.name, launch.node_argv(spec, files, env)))
    if args.record:
        from esc.bag.io import check_new_bag_dir

        check_new_bag_dir(Path(args.record))

    sup = launch.Supervisor()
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
        for name, argv in argvs:
            sup.start(name, argv, env)
        print(f"esc launch: started {len(argvs)} nodes"
              f"{' and a recorder' if args.record else ''} (Ctrl-C to stop)", flush=True)
        from esc.ros.goal import GoalPublisher

        # perception, reasoning and planner subscribe to the goal, and the recorder if any
        goal_pub = GoalPublisher(args.goal or "", wait_for=3 + bool(args.record))
        reason, child = launch.supervise(sup, stop, args.duration)
        summary["stopped_by"] = reason
        if child is not None:
            summary["crashed"] = child.name
            print(f"esc launch: {child.name} exited with status {child.proc.returncode}; "
                  "stopping the graph", file=sys.stderr, flush=True)
        codes = sup.stop()
        summary["nodes"] = codes
        summary["status"] = {
            n: {"level": int(s.level), "phase": s.phase, "message": s.message}
            for n, s in goal_pub.last_status.items()
        }
        goal_pub.close()
    scratch.cleanup()
    return summary


def cmd_launch(args: argparse.Namespace) -> int:
    summary = run_graph(args)
    print("esc launch: stopped:", ", ".join(f"{k}={v}" for k, v in summary["nodes"].items()))
    if args.json:
        _emit_json(summary)
    return 1 if "crashed" in summary else 0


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
        _emit_json(result)
    return 1 if "crashed" in summary else 0


# -- sim and episodes ---------------------------------------------------------------------
def _survey(first: int, n: int) -> dict[str, Any]:
    import numpy as np

    from esc.sim.house import generate_house
    from esc.sim.navgrid import NavGrid

    rows: dict[str, list[float]] = {k: [] for k in (
        "rooms", "doors", "objects", "floor_m2", "navigable_m2", "room_side_m", "door_m",
        "attempts", "hallway")}
    cats: dict[str, int] = {}
    for seed in range(first, first + n):
        h = generate_house(seed)
        nav = NavGrid.from_house(h)
        typed = [r for r in h.rooms if r.type != "hallway"]
        rows["rooms"].append(len(typed))
        rows["doors"].append(len(h.doors))
        rows["objects"].append(len(h.objects))
        rows["floor_m2"].append(sum(r.area_m2 for r in h.rooms))
        rows["navigable_m2"].append(float(nav.navigable.sum()) * nav.resolution**2)
        rows["room_side_m"] += [min(r.rect[2] - r.rect[0], r.rect[3] - r.rect[1]) for r in typed]
        rows["door_m"] += [d.width_m for d in h.doors]
        rows["attempts"].append(h.attempts)
        rows["hallway"].append(float(len(h.rooms) > len(typed)))
        for c in h.categories():
            cats[c] = cats.get(c, 0) + 1
    stats = {k: {"min": round(float(np.min(v)), 2), "median": round(float(np.median(v)), 2),
                 "max": round(float(np.max(v)), 2)} for k, v in rows.items()}
    stats["hallway"] = {"fraction": round(float(np.mean(rows["hallway"])), 2)}
    return {"houses": n, "first_seed": first, "stats": stats,
            "houses_with_category": dict(sorted(cats.items()))}


def cmd_sim(args: argparse.Namespace) -> int:
    if args.survey:
        res = _survey(args.seed, args.survey)
        print(f"{args.survey} houses from seed {args.seed}:  min / median / max")
        for k, v in res["stats"].items():
            if "median" in v:
                print(f"  {k:<13} {v['min']:>7} {v['median']:>7} {v['max']:>7}")
        print(f"  houses with a hallway: {res['stats']['hallway']['fraction']:.0%}")
        print("  houses containing each category: " + ", ".join(
            f"{k} {v}" for k, v in res["houses_with_category"].items()))
        if args.json:
            _emit_json(res)
        return 0
    from esc.sim.episodes import load_split
    from esc.sim.house import generate_house
    from esc.sim.navgrid import NavGrid
    from esc.sim.topdown import draw_house, save

    house = generate_house(args.seed)
    nav = NavGrid.from_house(house)
    starts, goals = [], []
    if args.split:
        eps = [e for e in load_split(args.split) if e.house_seed == args.seed]
        starts, goals = [e.start for e in eps], sorted({e.goal for e in eps})
    out = Path(args.out or f"results/sim/house_{args.seed}.png")
    save(draw_house(house, starts, goals), out)
    w, h = house.size_m
    counts: dict[str, int] = {}
    for o in house.objects:
        counts[o.category] = counts.get(o.category, 0) + 1
    rooms = [{"name": r.name, "type": r.type, "area_m2": round(r.area_m2, 2)}
             for r in house.rooms]
    info = {"seed": house.seed, "digest": house.digest(), "size_m": [round(w, 2), round(h, 2)],
            "rooms": rooms,
            "doors": len(house.doors), "objects": len(house.objects), "categories": counts,
            "navigable_m2": round(float(nav.navigable.sum()) * nav.resolution**2, 2),
            "episodes_drawn": len(starts), "picture": str(out)}
    print(f"house {house.seed} ({info['digest']}): {w:.1f} x {h:.1f} m, {len(house.rooms)} rooms, "
          f"{len(house.doors)} doors, {len(house.objects)} objects, "
          f"{info['navigable_m2']} m^2 navigable")
    for r in rooms:
        print(f"  {r['name']!s:<16} {r['type']!s:<13} {r['area_m2']:6.1f} m^2")
    print("  objects: " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())))
    print(f"picture: {out}")
    if args.json:
        _emit_json(info)
    return 0


def cmd_episodes(args: argparse.Namespace) -> int:
    from esc.sim.episodes import EpisodeError, generate_split, load_split, save_split, summary

    if args.regenerate:
        def progress(i: int, n: int) -> None:
            print(f"\r  houses {i}/{n}", end="", flush=True, file=sys.stderr)

        path = save_split(generate_split(args.split, progress))
        print(file=sys.stderr)
        print(f"wrote {path}")
    try:
        eps = load_split(args.split)
    except EpisodeError as exc:
        raise UserError(str(exc)) from None
    s = summary(eps)
    s["split"] = args.split
    print(f"split {args.split}: {s['episodes']} episodes over {s['houses']} houses; d0 median "
          f"{s['d0_m']['median']:.2f} m (min {s['d0_m']['min']:.2f}, max {s['d0_m']['max']:.2f})")
    print("  goals: " + ", ".join(f"{k} {v}" for k, v in s["goals"].items()))
    if args.list:
        for e in eps:
            print(f"  {e.episode_id:<8} house {e.house_seed:<5} {e.goal:<16} d0 {e.d0_m:6.2f} m "
                  f"start ({e.start[0]:.2f}, {e.start[1]:.2f}, {e.start[2]:.2f})")
    if args.json:
        _emit_json(s)
    return 0


# -- bench ------------------------------------------------------------------------------
def cmd_bench_render(args: argparse.Namespace) -> int:
    import time

    import numpy as np

    from esc.sim.config import SimConfig
    from esc.sim.world import World

    res: dict[str, Any] = {"frames": args.frames, "house_seed": args.seed}
    for w, h in ((640, 480), (320, 240)):
        world = World(SimConfig(image_width=w, image_height=h, house_seed=args.seed,
                                renderer=args.renderer))
        world.render()  # warm-up
        times = []
        for _ in range(args.frames):
            world.step(0.0, 0.5)
            t0 = time.perf_counter()
            world.render()
            times.append(time.perf_counter() - t0)
        res["renderer"] = world.renderer
        world.close()
        med = float(np.median(times))
        res[f"fps_{w}x{h}"] = round(1.0 / med, 1)
        res[f"ms_median_{w}x{h}"] = round(1000 * med, 2)
        print(f"{w}x{h} RGB + depth + semantic: median {1000 * med:.1f} ms/frame = "
              f"{1 / med:.1f} FPS ({res['renderer']}, {args.frames} frames, house {args.seed})",
              flush=True)
    if args.json:
        _emit_json(res)
    return 0



def cmd_bench_transport(args: argparse.Namespace) -> int:
    from esc.ros.bench_transport import run

    print(f"{args.frames} {args.width}x{args.height} rgb8 images at {args.rate:g} Hz between two "
          "processes, reliable; each setting in turn ...", flush=True)
    res = run(args.frames, args.rate, args.width, args.height, args.domain_id)
    print(f"{'setting':<10} {'received':>9} {'lost':>5} {'p50 ms':>8} {'p95 ms':>8} {'max ms':>8}")
    for name in ("builtin", "esc_shm"):
        r = res[name]
        print(f"{name:<10} {r['received']:>9} {r['lost']:>5} {r['p50_ms']!s:>8} "
              f"{r['p95_ms']!s:>8} {r['max_ms']!s:>8}")
    if args.json:
        _emit_json(res)
    return 0


# -- info ---------------------------------------------------------------------------------
def cmd_info(args: argparse.Namespace) -> int:
    from esc import ament, launch, topics

    if args.topics:
        print(topics.markdown_table())
        return 0
    if args.params:
        from esc.docs import parameters_markdown

        print(parameters_markdown())
        return 0
    info: dict[str, Any] = {"version": __version__, "python": sys.version.split()[0],
                            "executables": {}}
    for name in ("rclpy", "pybullet", "rosbags", "mcap", "numpy", "cv2", "torch"):
        try:
            mod = __import__(name)
            info[name] = str(getattr(mod, "__version__", "present"))
        except ImportError:
            info[name] = None
    for spec in launch.GRAPH:
        try:
            info["executables"][f"{spec.package}/{spec.executable}"] = str(
                ament.executable(spec.package, spec.executable))
        except ament.NotInstalledError:
            info["executables"][f"{spec.package}/{spec.executable}"] = None
    info["ros_domain_id"] = os.environ.get("ROS_DOMAIN_ID", "0")
    info["rmw"] = os.environ.get("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
    info["fastdds_profile"] = os.environ.get("FASTRTPS_DEFAULT_PROFILES_FILE")
    info["topics"] = len(topics.TOPICS)
    for key, value in info.items():
        if key == "executables":
            print("executables:")
            for exe, path in value.items():
                print(f"  {exe:<36} {path or 'NOT INSTALLED (make build)'}")
        else:
            print(f"{key + ':':<17}{value}")
    if args.json:
        _emit_json(info)
    return 0


# -- parser -------------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="esc", description="ESC zero-shot object navigation "
                                "for ROS 2 Jazzy.")
    p.add_argument("--version", action="version", version=f"esc {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def graph_args(sp: argparse.ArgumentParser) -> None:
        sp.add_argument("--params", help="ROS 2 parameter file (default: esc_bringup's "
                        "params/esc.yaml)")
        sp.add_argument("--goal", help="object to find, latched on /esc/goal")
        sp.add_argument("--seed", type=int, help="house seed for the simulator")
        sp.add_argument("--duration", type=float, help="stop after this many seconds")
        sp.add_argument("--domain-id", type=int, help="ROS_DOMAIN_ID for the graph")
        sp.add_argument("--lockstep", action="store_true",
                        help="simulator steps once per planner answer (reproducible)")
        sp.add_argument("--compression", choices=("none", "zstd"), default="zstd",
                        help="MCAP chunk compression of the recording (default: %(default)s)")
        sp.add_argument("--json", action="store_true", help="print a JSON summary last")

    sp = sub.add_parser("launch", help="start the whole graph as separate node processes")
    graph_args(sp)
    sp.add_argument("--record", metavar="DIR", help="also record every graph topic to DIR")
    sp.set_defaults(func=cmd_launch)

    sp = sub.add_parser("demo", help="run the graph on the simulated house, record it, and "
                        "write a picture of the run")
    graph_args(sp)
    sp.add_argument("--out", default="results/demo", help="output folder (default: %(default)s)")
    sp.set_defaults(func=cmd_demo, goal="toilet", duration=20.0, seed=0, lockstep=True)

    bag = sub.add_parser("bag", help="record, play and inspect MCAP bags")
    bsub = bag.add_subparsers(dest="bag_command", required=True, metavar="BAG_COMMAND")
    sp = bsub.add_parser("record", help="record topics to a new MCAP bag folder")
    sp.add_argument("bag", help="bag folder to create (must not exist)")
    sp.add_argument("--topics", nargs="+", metavar="TOPIC",
                    help="topics to record (default: every graph topic)")
    sp.add_argument("--all", action="store_true", help="also record any other topic that appears")
    sp.add_argument("--compression", choices=("none", "zstd"), default="none",
                    help="MCAP chunk compression (default: %(default)s)")
    sp.add_argument("--duration", type=float, help="stop after this many seconds")
    sp.add_argument("--discovery-timeout", type=float, default=10.0, metavar="S",
                    help="fail when a named non-graph topic has no publisher after S seconds")
    sp.set_defaults(func=cmd_bag_record)
    sp = bsub.add_parser("play", help="republish a bag with its timing and a /clock")
    sp.add_argument("bag", help="bag folder")
    sp.add_argument("--topics", nargs="+", metavar="TOPIC", help="topics to play (default: all)")
    sp.add_argument("--rate", type=float, default=1.0, help="time scale (default: %(default)s)")
    sp.add_argument("--loop", action="store_true", help="start again at the end")
    sp.add_argument("--no-clock", action="store_true", help="do not publish /clock")
    sp.add_argument("--delay", type=float, default=1.0, metavar="S",
                    help="wait S seconds for subscribers before the first message")
    sp.set_defaults(func=cmd_bag_play)
    sp = bsub.add_parser("info", help="topics, types, counts, duration and size of a bag")
    sp.add_argument("bag", help="bag folder")
    sp.add_argument("--json", action="store_true", help="print a JSON object last")
    sp.set_defaults(func=cmd_bag_info)

    bench = sub.add_parser("bench", help="measure speed (figures, not tests)")
    bsub2 = bench.add_subparsers(dest="bench_command", required=True, metavar="BENCH")
    sp = bsub2.add_parser("transport", help="image latency between processes, with and without "
                          "the project's FastDDS profile")
    sp.add_argument("--frames", type=int, default=100)
    sp.add_argument("--rate", type=float, default=10.0, help="Hz (default: %(default)s)")
    sp.add_argument("--width", type=int, default=640)
    sp.add_argument("--height", type=int, default=480)
    sp.add_argument("--domain-id", type=int, default=199, help="ROS domain (default: %(default)s)")
    sp.add_argument("--json", action="store_true", help="print a JSON object last")
    sp.set_defaults(func=cmd_bench_transport)
    sp = bsub2.add_parser("render", help="RGB + depth + semantic frames per second")
    sp.add_argument("--frames", type=int, default=50)
    sp.add_argument("--seed", type=int, default=0, help="house seed (default: %(default)s)")
    sp.add_argument("--renderer", choices=("auto", "egl", "tiny"), default="auto")
    sp.add_argument("--json", action="store_true", help="print a JSON object last")
    sp.set_defaults(func=cmd_bench_render)

    sp = sub.add_parser("sim", help="generate a house and write a top-down picture of it")
    sp.add_argument("--seed", type=int, default=0, help="house seed (default: %(default)s)")
    sp.add_argument("--split", help="also draw this split's episode starts and goals")
    sp.add_argument("--survey", type=int, metavar="N",
                    help="instead: statistics of N houses from --seed on")
    sp.add_argument("--out", help="picture path (default: results/sim/house_SEED.png)")
    sp.add_argument("--json", action="store_true", help="print a JSON object last")
    sp.set_defaults(func=cmd_sim)

    sp = sub.add_parser("episodes", help="summarise, list or regenerate an episode split")
    sp.add_argument("--split", default="val", help="smoke, val or test (default: %(default)s)")
    sp.add_argument("--list", action="store_true", help="print every episode")
    sp.add_argument("--regenerate", action="store_true", help="rebuild the split file")
    sp.add_argument("--json", action="store_true", help="print a JSON object last")
    sp.set_defaults(func=cmd_episodes)

    sp = sub.add_parser("info", help="versions, installed executables and the topic table")
    sp.add_argument("--topics", action="store_true", help="print the topic/QoS table")
    sp.add_argument("--params", action="store_true", help="print every node's parameters")
    sp.add_argument("--json", action="store_true", help="print a JSON object last")
    sp.set_defaults(func=cmd_info)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``esc``."""
    from esc.ament import NotInstalledError
    from esc.bag import BagError
    from esc.params import ParamFileError

    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except (UserError, BagError, ParamFileError, NotInstalledError) as exc:
        print(f"esc: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:  # output piped into `head` and the like
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":
    sys.exit(main())
