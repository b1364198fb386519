"""``esc eval``: ESC against its baselines on an episode split."""

from __future__ import annotations

import argparse
import multiprocessing as mp
import sys
import time
from pathlib import Path
from typing import Any

from esc.commands import UserError, emit_json


def _parse_size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise UserError(f"--size {text!r}: expected WIDTHxHEIGHT, e.g. 320x240") from None
    if not (16 <= w <= 1920 and 16 <= h <= 1080):
        raise UserError(f"--size {text!r}: out of range")
    return w, h


def cmd_eval(args: argparse.Namespace) -> int:
    """Run every (episode, method), write the results folder, print the table."""
    from esc.eval import worker
    from esc.eval.inproc import EvalSettings
    from esc.eval.report import write_results
    from esc.eval.rows import parse_row
    from esc.eval.tables import markdown_table
    from esc.planner.methods import METHODS
    from esc.sim.episodes import EpisodeError, load_split
    from esc.sim.generate import generate_house
    if getattr(args, "realtime", False):
        if args.graph != "ros":
            raise UserError("--realtime applies to --graph ros (the node graph)")
        args.graph = "ros-realtime"
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    if not methods:
        raise UserError(f"--methods: none given (one or more of {', '.join(METHODS)}, "
                        "each optionally METHOD@PRIOR)")
    for m in methods:
        try:
            row = parse_row(m)
        except ValueError as exc:
            raise UserError(f"--methods: {exc}") from None
        if row.prior is not None and args.graph != "inproc":
            raise UserError(f"--methods {m}: a row's own prior applies to --graph inproc")
    try:
        episodes = load_split(args.split)
    except (EpisodeError, FileNotFoundError, OSError) as exc:
        raise UserError(f"--split {args.split}: {exc}") from exc
    if args.every < 1:
        raise UserError("--every must be at least 1")
    if not 0 <= args.offset < args.every:
        raise UserError("--offset must be in [0, --every)")
    from esc.sim.episodes import SPLITS

    profile = SPLITS[args.split].profile if args.split in SPLITS else "small"
    episodes = episodes[args.offset::args.every]
    if args.episodes is not None:
        if args.episodes < 1:
            raise UserError("--episodes must be at least 1")
        episodes = episodes[:args.episodes]
    if args.workers < 1:
        raise UserError("--workers must be at least 1")
    w, h = _parse_size(args.size)
    import dataclasses

    from esc.reasoning.backend import PRIORS
    from esc.reasoning.config import ReasoningConfig

    backend, _, model = args.prior.partition(":")
    if backend not in PRIORS:
        raise UserError(f"--prior {args.prior!r}: backend one of {', '.join(PRIORS)}")
    if backend != "embedding" and args.graph != "inproc":
        raise UserError("--prior applies to --graph inproc (the graph reads its parameter "
                        "file: esc launch --set reasoning_node.backend=...)")
    reasoning = dataclasses.replace(ReasoningConfig(), backend=backend, model=model)
    from esc.planner.config import PlannerConfig
    from esc.planner.psl import SOLVERS

    if args.solver not in SOLVERS:
        raise UserError(f"--solver {args.solver!r}: one of {', '.join(SOLVERS)}")
    planner = PlannerConfig(action_space=args.action_space, solver=args.solver,
                            approach=getattr(args, "approach", "view-point"))
    from esc.perception.sim_detector import SimNoise, noise_level

    noise = getattr(args, "noise", "paper")
    if not isinstance(noise, SimNoise):  # esc calibrate passes a SimNoise of its own
        try:
            noise = noise_level(noise)
        except ValueError as exc:
            raise UserError(f"--noise: {exc}") from None
    settings = EvalSettings(width=w, height=h, noise=noise, reasoning=reasoning,
                            planner=planner)
    jobs = [(ep, m, args.split) for ep in sorted(episodes, key=lambda e: e.house_seed)
            for m in methods]
    out = Path(args.out)
    from esc.eval.record import SCHEMA_VERSION
    from esc.eval.store import Ledger, RecordStore, StoreError

    # A folder of records of another schema is refused like one of other settings.
    run_config = {"split": args.split, "graph": args.graph, "record_schema": SCHEMA_VERSION,
                  "settings": settings.record()}
    try:
        store = RecordStore(out, run_config)
        ledger = Ledger(args.ledger, run_config) if getattr(args, "ledger", None) else None
    except StoreError as exc:
        raise UserError(str(exc)) from None
    records: list[dict[str, Any]] = []
    errors: list[dict[str, Any]] = []
    pending = []
    kept = {m: ledger.records(m) for m in methods} if ledger is not None else {}
    restored = 0
    for job in jobs:
        done = store.get(job[1], job[0].episode_id)
        if done is None and job[0].episode_id in kept.get(job[1], {}):
            done = kept[job[1]][job[0].episode_id]  # recorded on another machine
            store.put(done)
            restored += 1
        if done is None:
            pending.append(job)
        else:
            records.append(done)
            if ledger is not None and job[0].episode_id not in kept.get(job[1], {}):
                ledger.put(done)  # a results folder from before the ledger
    backend = args.backend
    where = f"{args.workers} worker(s)" if backend == "local" else \
        f"Ray ({args.ray_address or 'local, ' + str(args.workers) + ' CPUs'})"
    print(f"esc eval: {len(episodes)} episodes of {args.split} x {len(methods)} methods "
          f"({', '.join(methods)}), graph {args.graph}, {w}x{h}, prior {args.prior}, "
          f"solver {args.solver}, {args.action_space} actions, "
          f"{where} -> {out}", flush=True)
    if records:
        print(f"resuming: {len(records)} of {len(jobs)} already recorded in {out}"
              + (f" ({restored} from the ledger {args.ledger})" if restored else ""),
              flush=True)
    t0 = time.monotonic()
    resumed = len(records)

    def progress(rec: dict[str, Any]) -> None:
        if "error" not in rec:
            store.put(rec)
            if ledger is not None:
                ledger.put(rec)
        n = len(records) + len(errors)
        elapsed = time.monotonic() - t0
        eta = elapsed / max(n - resumed, 1) * (len(jobs) - n)
        if "error" in rec:
            line = f"ERROR {rec['error']}"
        else:
            line = (f"{'success' if rec['success'] else rec['failure']:<11} SPL "
                    f"{rec['spl']:.2f} steps {rec['steps']:3d} ({rec['wall_s']:.0f} s)")
        print(f"[{n:4d}/{len(jobs)}] {rec['method']:<15} {rec['episode_id']:<14} "
              f"{rec.get('goal', ''):<16} {line}  eta {eta / 60:.1f} min", flush=True)

    def take(rec: dict[str, Any]) -> None:
        (errors if "error" in rec else records).append(rec)
        progress(rec)

    try:
        if not pending:
            pass
        elif backend == "ray":
            try:
                from esc.eval.raypool import ray_records

                for rec in ray_records(pending, settings, args.graph, args.workers,
                                       args.ray_address):
                    take(rec)
            except ImportError as exc:
                raise UserError(f"--backend ray: Ray is not installed ({exc}); "
                                "pip install ray") from None
        elif args.workers == 1:
            worker.init_worker(settings, args.graph, profile)
            try:
                for group in worker.by_episode(pending):
                    for rec in worker.run_episode(group):
                        take(rec)
            finally:  # stop the graph and its rclpy context before the interpreter exits
                worker.close_worker()
        else:
            ctx = mp.get_context("spawn")
            with ctx.Pool(args.workers, initializer=worker.init_worker,
                          initargs=(settings, args.graph, profile)) as pool:
                for recs in pool.imap_unordered(worker.run_episode,
                                                worker.by_episode(pending)):
                    for rec in recs:
                        take(rec)
    except KeyboardInterrupt:
        print(f"\ninterrupted: {len(records)} of {len(jobs)} episode runs recorded in {out}; "
              "the same command resumes", file=sys.stderr, flush=True)
        return 130
    if not records:
        raise UserError(f"every episode failed; first error: {errors[0]['error']}")
    order = {(ep.episode_id, m): i for i, (ep, m, _) in enumerate(jobs)}
    records.sort(key=lambda r: order[(r["episode_id"], r["method"])])
    summary = write_results(records, out, houses=generate_house, pictures=not args.no_pictures)
    print()
    print(markdown_table(summary))
    if errors:
        print(f"{len(errors)} episode(s) failed to run; first: {errors[0]['error']}",
              file=sys.stderr)
    print(f"results: {out} ({(time.monotonic() - t0) / 60:.1f} min)")
    if args.json:
        emit_json({m: {"episodes": v["episodes"], "sr": v["sr"], "spl": v["spl"],
                       "softspl": v["softspl"]} for m, v in summary["methods"].items()})
    return 1 if errors else 0


def cmd_report(args: argparse.Namespace) -> int:
    """Re-summarise the episode records of one or more results folders into one."""
    import json

    from esc.eval.report import write_results
    from esc.eval.tables import markdown_table
    from esc.sim.generate import generate_house
    records: dict[tuple[str, str], dict[str, Any]] = {}
    for folder in args.folders:
        files = sorted(Path(folder).glob("episodes/*/*.json"))
        if not files:
            raise UserError(f"{folder}: no episodes/<method>/<id>.json records")
        for f in files:
            rec = json.loads(f.read_text())
            records[(rec["method"], rec["episode_id"])] = rec  # a later folder wins
    out = Path(args.out)
    summary = write_results(list(records.values()), out, houses=generate_house,
                            pictures=not args.no_pictures)
    print(markdown_table(summary))
    print(f"results: {out} ({len(records)} records from {len(args.folders)} folder(s))")
    if args.json:
        emit_json({m: {"episodes": v["episodes"], "sr": v["sr"], "spl": v["spl"],
                       "softspl": v["softspl"]} for m, v in summary["methods"].items()})
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    """Print (and with ``--out`` write) :func:`esc.eval.compare.compare` of two runs."""
    from esc.eval.compare import compare, identical, read_run

    runs = []
    for name in ("before", "after"):
        folder = Path(getattr(args, name))
        if not folder.is_dir():
            raise UserError(f"--{name} {folder}: no such folder")
        recs = {row: read_run(folder, row) for row in args.rows}
        if not any(recs.values()):
            raise UserError(f"--{name} {folder}: no records of {', '.join(args.rows)}")
        runs.append(recs)
    lines = [f"# {args.after} against {args.before}", "",
             *compare(runs[0], runs[1], args.view_distance), "",
             "Records the same field by field (the fields both hold, timings aside):", "",
             *identical(runs[0], runs[1])]
    text = "\n".join(lines) + "\n"
    print(text, end="")
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(text)
    return 0
