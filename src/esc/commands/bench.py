"""``esc bench ...``: speed figures (measured, never asserted in tests)."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING, Any

from esc.commands import UserError, emit_json

if TYPE_CHECKING:
    from esc.eval.bench_runs import DecisionBench, EvalBench, GraphBench


def _progress(line: str) -> None:
    """Print a line of a running benchmark at once."""
    print(line, flush=True)


def cmd_bench_render(args: argparse.Namespace) -> int:
    from esc.eval.benchmarks import render_speed

    res: dict[str, Any] = {"frames": args.frames, "house_seed": args.seed}
    ratios: dict[str, float] = {}
    for w, h in ((640, 480), (320, 240)):
        r = render_speed(args.seed, args.frames, w, h, args.renderer)
        med, size = r.median_s, f"{w}x{h}"
        res["renderer"] = r.renderer
        res[f"fps_{size}"] = round(1.0 / med["current"], 1)
        res[f"ms_median_{size}"] = round(1000 * med["current"], 2)
        res[f"fps_{size}_reference"] = round(1.0 / med["reference"], 1)
        res[f"fps_{size}_no_segmentation"] = round(1.0 / med["no_segmentation"], 1)
        ratios[size] = round(med["reference"] / med["current"], 3)
        ratios[f"{size}_no_segmentation"] = round(med["reference"] / med["no_segmentation"], 3)
        print(f"{size} RGB + depth + semantic: median {1000 * med['current']:.1f} ms/frame = "
              f"{1 / med['current']:.1f} FPS, x{ratios[size]:.2f} the reference "
              f"({1 / med['reference']:.1f} FPS); without the semantic pass "
              f"{1 / med['no_segmentation']:.1f} FPS, x{ratios[size + '_no_segmentation']:.2f} "
              f"({res['renderer']}, {args.frames} frames, house {args.seed})", flush=True)
    res["ratio_to_reference"] = ratios  # FPS / reference FPS
    if args.json:
        emit_json(res)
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
        emit_json(res)
    return 0


def format_decision(r: DecisionBench) -> list[str]:
    """The summary of ``esc bench decision``: a heading and one line per path."""
    rows, cols = r.grid_shape
    lines = [f"whole decision (frontiers, path distances, groundings, solve) on {r.cases} "
             f"recorded decisions, {cols} x {rows} cells at {r.resolution_m * 100:.0f} cm, "
             f"median of {r.repeat} runs each:"]
    for name, label in (("reference", "reference (first implementation)"),
                        ("current", f"current (distance_stride {r.distance_stride}, the "
                                    "default)"),
                        ("coarse", f"with distance_stride {r.coarse_distance_stride}")):
        lines.append(f"  {label:<46} {r.ms_median[name]:8.2f} ms  "
                     f"x{r.ratio_to_reference(name):6.1f}  "
                     f"changed choices {r.changed_choices[name]}/{r.cases}")
    return lines


def cmd_bench_decision(args: argparse.Namespace) -> int:
    """Time the whole frontier decision on recorded decisions: the current code against the
    reference (the first implementation, kept callable), and count changed choices."""
    from pathlib import Path

    from esc.eval.bench_runs import decision_speed
    from esc.eval.decisions import DecisionFileError, load_or_record

    if args.repeat < 1 or args.episodes < 1 or args.every < 1:
        raise UserError("--repeat, --episodes and --every must be at least 1")
    try:
        cases = load_or_record(Path(args.decisions), args.split, args.episodes, args.every,
                               progress=_progress)
    except DecisionFileError as exc:
        raise UserError(f"--decisions {exc.path}: {exc}; delete it to record again") from None
    if not cases:
        raise UserError("no decisions recorded (every episode ended without one)")
    res = decision_speed(cases, args.repeat, progress=_progress)
    for line in format_decision(res):
        print(line)
    if args.json:
        emit_json(res.as_json())
    return 0


def format_graph(r: GraphBench) -> str:
    """The summary line of ``esc bench graph`` (the figures of its ``--json``)."""
    res = r.as_json()
    return (f"episodes per hour: graph {res['graph_episodes_per_hour']} "
            f"({res['graph_steps_per_s']} steps/s), in-process "
            f"{res['inproc_episodes_per_hour']} ({res['inproc_steps_per_s']} steps/s): the "
            f"graph at {100 * res['graph_ratio_to_inproc']:.0f}% of the in-process rate")


def cmd_bench_graph(args: argparse.Namespace) -> int:
    """Episodes per hour through the full node graph in lockstep (and in-process, the same
    core without the transport, measured in the same run), and each node's resident memory
    after a long episode."""
    from esc.commands.evaluate import _parse_size
    from esc.commands.preflight import need_graph, need_psutil
    from esc.eval.bench_runs import graph_speed
    from esc.eval.rows import parse_row
    from esc.sim.episodes import EpisodeError, load_split

    w, h = _parse_size(args.size)
    if args.episodes < 1:
        raise UserError("--episodes must be at least 1")
    try:
        row = parse_row(args.method)
    except ValueError as exc:
        raise UserError(f"--method: {exc}") from None
    if row.prior is not None:  # as esc eval: the graph's planner takes a method, no prior
        raise UserError(f"--method {args.method}: a row's own prior applies in-process only")
    try:
        episodes = load_split(args.split)[:args.episodes]
        long_split, _, long_id = args.long.partition("/")
        long_ep = next((e for e in load_split(long_split) if e.episode_id == long_id), None)
    except (EpisodeError, OSError) as exc:
        raise UserError(str(exc)) from None
    if long_ep is None:
        raise UserError(f"--long {args.long}: no such episode")
    if not episodes:
        raise UserError(f"--split {args.split}: no episodes")
    need_graph()  # what the runs need, before the first one
    need_psutil("esc bench graph")
    print(f"{len(episodes)} episodes of {args.split}, {args.method}, {w}x{h}: in-process, "
          "then through the node graph (lockstep)", flush=True)
    res = graph_speed(episodes, args.split, args.method, long_ep, long_split, w, h,
                      progress=_progress)
    print(format_graph(res), flush=True)
    if args.json:
        emit_json(res.as_json())
    return 0


def cmd_bench_mapping(args: argparse.Namespace) -> int:
    import numpy as np

    from esc.eval.benchmarks import mapping_accuracy, mapping_speed

    res: dict[str, Any] = {}
    speed = mapping_speed(args.seeds[0], args.repeat)
    upd, fr = speed.update_s, speed.frontier_s
    res["update_ms_median"] = round(1000 * upd["current"], 2)
    res["update_ms_median_reference"] = round(1000 * upd["reference"], 2)
    ratios = {"update": round(res["update_ms_median"] / res["update_ms_median_reference"], 4)}
    print(f"map update, 640x480 depth -> 40 m x 40 m grid at 5 cm: median "
          f"{res['update_ms_median']} ms; reference (first implementation) "
          f"{res['update_ms_median_reference']} ms: x{1 / ratios['update']:.1f} "
          f"({args.repeat} runs; same grid: {speed.same_grid})", flush=True)
    res["frontier_ms_median"] = round(1000 * fr["current"], 2)
    res["frontier_ms_median_reference"] = round(1000 * fr["reference"], 2)
    ratios["frontier"] = round(res["frontier_ms_median"] / res["frontier_ms_median_reference"],
                               4)
    res["ratio_to_reference"] = ratios
    print(f"frontiers with path distances, 800 x 800 cells ({speed.clusters} clusters, 400 x "
          f"400 known): median {res['frontier_ms_median']} ms; reference "
          f"{res['frontier_ms_median_reference']} ms: x{1 / ratios['frontier']:.1f} "
          f"({args.repeat} runs; esc bench decision times whole decisions on recorded maps)",
          flush=True)

    def house(r: Any) -> None:
        print(f"house {r.house_seed}: {r.frames} frames, free IoU {r.free_iou:.3f} (precision "
              f"{r.free_precision:.3f}, recall {r.free_recall:.3f}); objects: {r.objects_mapped} "
              f"instances from {r.objects_true_seen} true objects detected, error to centre "
              f"median {np.median(r.object_errors_m):.2f} m, to footprint "
              f"{np.median(r.object_surface_errors_m):.2f} m; rooms: "
              f"{r.room_labelled_cells / max(r.mapped_free_cells, 1):.0%} of mapped free cells "
              f"labelled, {r.room_accuracy:.3f} right", flush=True)

    # Accuracy: scripted sweep of whole houses (ground truth from the simulator), with the
    # sim detector on perfect settings feeding the semantic map.
    acc = mapping_accuracy(list(args.seeds), args.width, args.height, progress=house)
    errors, surface = acc.object_errors_m, acc.object_surface_errors_m
    res["free_iou"] = round(float(np.median(list(acc.free_iou.values()))), 4)
    res["free_iou_per_house"] = {str(s): round(v, 4) for s, v in acc.free_iou.items()}
    res["object_error_m_median"] = round(float(np.median(errors)), 3) if errors else None
    res["object_footprint_error_m_median"] = (round(float(np.median(surface)), 3)
                                              if surface else None)
    res["instances_per_true_object"] = round(acc.objects_mapped / max(acc.objects_seen, 1), 2)
    spill = acc.extent_spill_m
    res["extent_spill_m_median"] = round(float(np.median(spill)), 3) if spill else None
    res["extent_spill_m_p90"] = round(float(np.percentile(spill, 90)), 3) if spill else None
    res["room_accuracy"] = round(acc.rooms_correct / max(acc.rooms_labelled, 1), 4)
    print(f"over {len(acc.free_iou)} houses: free-space IoU median {res['free_iou']}; object "
          f"error median {res['object_error_m_median']} m to the centre, "
          f"{res['object_footprint_error_m_median']} m to the footprint "
          f"({res['instances_per_true_object']} instances per true object); extent spill "
          f"(95th percentile of an instance's cells beyond its object's footprint) median "
          f"{res['extent_spill_m_median']} m, p90 {res['extent_spill_m_p90']} m; room "
          f"accuracy {res['room_accuracy']}", flush=True)
    if args.json:
        emit_json(res)
    return 0


def cmd_bench_perception(args: argparse.Namespace) -> int:
    """Sim detector: time per frame, precision and recall at each named noise level."""
    import numpy as np

    from esc.eval.benchmarks import detector_quality_by_level

    def house(name: str, seed: int, q: Any) -> None:
        print(f"{name}, house {seed}: {q.frames} frames, precision {q.precision:.3f}, "
              f"recall {q.recall:.3f}, detect median {np.median(q.detect_ms):.1f} ms",
              flush=True)

    totals = detector_quality_by_level(list(args.seeds), args.width, args.height, house)
    res: dict[str, Any] = {}
    for name, tot in totals.items():
        res[f"{name}_precision"] = round(tot.precision, 4)
        res[f"{name}_recall"] = round(tot.recall, 4)
        res[f"{name}_detect_ms_median"] = round(float(np.median(tot.detect_ms)), 2)
        res[f"{name}_detections_per_frame"] = round(tot.kept / max(tot.frames, 1), 2)
        print(f"{name}: precision {res[f'{name}_precision']}, recall {res[f'{name}_recall']} "
              f"over {tot.frames} frames of {len(args.seeds)} houses at {args.width}x"
              f"{args.height}; detect median {res[f'{name}_detect_ms_median']} ms", flush=True)
    if args.json:
        emit_json(res)
    return 0


def cmd_bench_psl(args: argparse.Namespace) -> int:
    """PSL solvers: time per inference at 50/200/500 frontiers, agreement with brute force."""
    from esc.planner.psl import SOLVERS, bench

    sizes = tuple(args.sizes)
    names = list(dict.fromkeys(getattr(args, "solvers", None) or SOLVERS.names()))
    print(f"PSL inference, ESC rules ({args.hinge} hinge), {args.objects} objects, {args.rooms} "
          f"rooms, one random instance per size; psl = the real PSL engine (pslpython)",
          flush=True)
    res = bench(sizes=sizes, objects=args.objects, rooms=args.rooms, with_psl=not args.no_psl,
                hinge=args.hinge, solvers=names)
    print(f"{'solver':8s} " + " ".join(f"{'F=' + str(n):>24s}" for n in sizes))
    for solver in names:
        cells = []
        for n in sizes:
            e = res.get(f"{solver}_{n}")
            if e is None:
                cells.append(f"{'-':>24s}")
                continue
            ratio = e.get("ratio_to_psl")
            extra = f" x{ratio:.0f}" if ratio and solver != "psl" else ""
            ok = "ok" if e.get("agrees_with_bruteforce") else "differs"
            cells.append(f"{e['ms_median']:9.3f} ms {ok:>7s}{extra:>6s}")
        print(f"{solver:8s} " + " ".join(cells), flush=True)
    print("ms: median per inference; ok/differs: choice vs the brute-force one-hot optimum "
          "(admm and psl take the largest relaxed Choose, which may differ); xN: psl time / "
          "solver time")
    if args.json:
        emit_json({k: v for k, v in res.items()})
    return 0


def format_latency(res: dict[str, Any]) -> list[str]:
    """The summary of one ``esc bench latency`` run (the dict of its ``--json``)."""
    lines = [f"frame -> first /cmd_vel on a map that includes it: p50 "
             f"{res['frame_to_cmd_ms_p50']} ms, p95 {res['frame_to_cmd_ms_p95']} ms",
             f"planner control rate (median of its 5 s periods): {res['control_hz']} Hz "
             "(target 1 / control_period_s, on simulated time)",
             f"CPU time of the graph's processes: {res['cpu_s']} s "
             f"({res['cpu_s_per_step']} s per simulator step)",
             f"{'node':<18} {'rate Hz':>8} {'p50 ms':>8} {'p95 ms':>8} {'processed':>10}  drops"]
    for name, n in res["nodes"].items():
        drops = ", ".join(f"{k} {v}" for k, v in res["drops"][name].items()) or "none"
        lines.append(f"{name:<18} {n['rate_hz']!s:>8} {n['latency_ms_p50']!s:>8} "
                     f"{n['latency_ms_p95']!s:>8} {n['processed']!s:>10}  {drops}")
    if res["episode"]:
        e = res["episode"]
        lines.append(f"episode {e['episode_id']}: success={e['success']} spl={e['spl']:.3f} "
                     f"steps={e['steps']} ({e['reason']})")
    return lines


def format_latency_comparison(a: dict[str, Any], b: dict[str, Any]) -> str:
    """The line comparing a run with the robot's nodes in one process (``b``) against one
    with a process per node (``a``)."""

    def ratio(key: str) -> str:
        x, y = a.get(key), b.get(key)
        return f"{y / x:.2f}x" if x and y else "n/a"

    return (f"one process against one per node (same run, same episode): frame->cmd p50 "
            f"{a['frame_to_cmd_ms_p50']} -> {b['frame_to_cmd_ms_p50']} ms "
            f"({ratio('frame_to_cmd_ms_p50')}), p95 {a['frame_to_cmd_ms_p95']} -> "
            f"{b['frame_to_cmd_ms_p95']} ms ({ratio('frame_to_cmd_ms_p95')}), CPU per step "
            f"{a['cpu_s_per_step']} -> {b['cpu_s_per_step']} s ({ratio('cpu_s_per_step')})")


def cmd_bench_latency(args: argparse.Namespace) -> int:
    """The whole graph live on an episode: frame-to-command latency, control rate, drops,
    CPU time; with ``--one-process`` also the robot's nodes in one process, in the same run."""
    from esc.commands.bench_latency import measure_latency

    if args.width < 16 or args.height < 16:
        raise UserError("--width and --height must be at least 16")
    if args.seconds <= 0:
        raise UserError("--seconds must be positive")
    from esc.commands.preflight import need_graph

    need_graph()
    runs = []
    for one_process in (False, True) if args.one_process else (False,):
        runs.append(measure_latency(args.width, args.height, args.episode, args.seconds,
                                    args.domain_id, args.log, one_process,
                                    progress=_progress))
        for line in format_latency(runs[-1]):
            print(line)
    if args.one_process:
        print(format_latency_comparison(*runs))
    if args.json:
        emit_json(runs[0] if len(runs) == 1 else {"separate": runs[0], "one_process": runs[1]})
    return 0


def format_eval(r: EvalBench) -> str:
    """The summary line of ``esc bench eval`` (the figures of its ``--json``)."""
    res = r.as_json()
    return (f"runs per hour: reference {res['runs_per_hour']['reference']}, fast "
            f"{res['runs_per_hour']['fast']} ({res['speedup_total']}x; median over episodes "
            f"{res['speedup_median_episode']}x); ms per step {res['ms_per_step']}; "
            f"{r.identical} of {r.runs} records identical")


def cmd_bench_eval(args: argparse.Namespace) -> int:
    """Episode runs per hour of the in-process evaluation, with its exact reuse (frames by
    camera pose, the driving field) against the same code with reuse off, in the same run;
    every record must come out the same (exit status 1 otherwise)."""
    from esc.commands.paper import TABLE2_ROWS
    from esc.eval.bench_runs import eval_speed
    from esc.eval.inproc import cache_friendly
    from esc.eval.rows import parse_row
    from esc.sim.episodes import EpisodeError, load_split

    if args.episodes < 1 or args.every < 1:
        raise UserError("--episodes and --every must be at least 1")
    try:
        eps = load_split(args.split)[::args.every][:args.episodes]
    except EpisodeError as exc:
        raise UserError(str(exc)) from None
    if not eps:
        raise UserError(f"--split {args.split}: no episodes")
    rows = cache_friendly(list(args.rows or TABLE2_ROWS))
    for row in rows:
        try:
            parse_row(row)
        except ValueError as exc:
            raise UserError(f"--rows: {exc}") from None
    print(f"esc bench eval: {len(eps)} episodes of {args.split} x {len(rows)} rows "
          f"({', '.join(rows)}), reference and fast alternating", flush=True)
    res = eval_speed(eps, args.split, rows, progress=_progress)
    print(format_eval(res))
    if args.json:
        emit_json(res.as_json())
    return 0 if res.different == 0 else 1
