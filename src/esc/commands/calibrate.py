"""``esc calibrate``: fit the ``paper`` noise level (see :mod:`esc.perception.calibration`)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from esc.commands import UserError, emit_json

GOALS_HM3D = ("chair", "bed", "plant", "toilet", "tv_monitor", "sofa")


def cmd_calibrate(args: argparse.Namespace) -> int:
    """Run ESC (and GoW) on the calib split at each scale; fit and report the scale."""
    from esc.commands.evaluate import cmd_eval
    from esc.eval.detector_quality import DetectorQuality, score_frames, sweep_frames
    from esc.eval.store import read_records
    from esc.perception.calibration import PAPER_DETECTION_SHARE, detection_share, fit_scale
    from esc.perception.sim_detector import BASE_NOISE, NOISE_LEVELS, PAPER_SCALE
    from esc.text import PhraseEmbedder

    if "esc" not in args.methods:
        raise UserError("--methods must include esc (the fit is on ESC's failures)")
    from esc.sim.episodes import SPLITS

    if args.split in ("val", "test", "small-val", "small-test"):
        raise UserError(f"--split {args.split}: calibrate on houses outside val and test")
    profile = SPLITS[args.split].profile if args.split in SPLITS else "small"
    scales = sorted(set(args.scales))
    if not scales or min(scales) <= 0:
        raise UserError("--scales: one or more positive numbers")
    out = Path(args.out)
    rows: list[dict[str, Any]] = []
    for s in scales:
        noise = BASE_NOISE.scaled(s, s, f"x{s:g}")
        folder = out / "runs" / f"x{s:g}"
        print(f"esc calibrate: noise scale {s:g} on split {args.split} ...", flush=True)
        ns = argparse.Namespace(
            split=args.split, methods=",".join(args.methods), episodes=args.episodes,
            every=args.every, offset=0, graph="inproc", realtime=False, workers=args.workers,
            backend="local", ray_address=None, size=args.size, out=str(folder),
            no_pictures=True, prior="embedding", solver="onehot", action_space="discrete",
            noise=noise, json=False,
            ledger=str(Path(args.ledger) / f"x{s:g}") if getattr(args, "ledger", None) else None)
        rc = cmd_eval(ns)
        if rc not in (0, 1):
            raise UserError(f"esc eval stopped (exit {rc}); the same command resumes")
        row: dict[str, Any] = {"scale": s}
        for m in args.methods:
            mine = read_records(folder, m)
            share, det, failed = detection_share(mine)
            row[m] = {"episodes": len(mine), "sr": sum(bool(r["success"]) for r in mine)
                      / max(len(mine), 1), "failed": failed, "detection": det,
                      "share": share,
                      "split": {k: sum(r.get("failure") == k for r in mine)
                                for k in ("exploration", "detection", "planning")}}
        rows.append(row)
    try:
        fit, verdict = fit_scale(scales, [r["esc"]["share"] for r in rows],
                                 PAPER_DETECTION_SHARE["esc"])
    except ValueError as exc:
        raise UserError(f"{exc}; run more episodes or larger --scales") from None
    print(f"fitted scale {fit:g} ({verdict}); NOISE_LEVELS['paper'] has {PAPER_SCALE:g}",
          flush=True)
    emb = PhraseEmbedder()
    sweeps = [sweep_frames(seed, *_size(args.size), profile=profile)
              for seed in args.sweep_houses]  # once
    recall: dict[str, dict[str, float | None]] = {}
    for name, noise in (("fitted", BASE_NOISE.scaled(fit, fit, "fitted")),
                        *NOISE_LEVELS.items()):
        tot = DetectorQuality()
        for sweep in sweeps:
            tot.add(score_frames(sweep, noise, embedder=emb))
        recall[name] = {g: tot.class_recall(g) for g in GOALS_HM3D}
        recall[name]["all"] = tot.recall
        recall[name]["precision"] = tot.precision
    lines = _markdown(args, rows, fit, verdict, recall)
    out.mkdir(parents=True, exist_ok=True)
    (out / "calibration.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    print(f"\nwritten: {out / 'calibration.md'}")
    if args.json:
        emit_json({"scales": rows, "fitted_scale": fit, "verdict": verdict, "recall": recall})
    return 0


def _size(text: str) -> tuple[int, int]:
    from esc.commands.evaluate import _parse_size

    return _parse_size(text)


def _pct(v: float | None) -> str:
    return "-" if v is None else f"{100 * v:.0f}%"


def _markdown(args: argparse.Namespace, rows: list[dict[str, Any]], fit: float, verdict: str,
              recall: dict[str, dict[str, float | None]]) -> list[str]:
    from esc.perception.calibration import PAPER_DETECTION_SHARE

    lines = ["# Noise calibration", "",
             f"Split `{args.split}` (houses outside val and test), discrete actions, "
             f"{args.size}. Target: the paper's table 4 (HM3D), detection failures / failures "
             f"= ESC {_pct(PAPER_DETECTION_SHARE['esc'])}, GoW "
             f"{_pct(PAPER_DETECTION_SHARE['gow'])}.", "",
             "| scale | " + " | ".join(f"{m} SR | {m} failures (expl/det/plan) | {m} det. share"
                                      for m in args.methods) + " |",
             "|---" * (1 + 3 * len(args.methods)) + "|"]
    for r in rows:
        cells = []
        for m in args.methods:
            e = r[m]
            sp = e["split"]
            cells += [f"{100 * e['sr']:.0f}", f"{e['failed']} ({sp['exploration']}/"
                      f"{sp['detection']}/{sp['planning']})", _pct(e["share"])]
        lines.append(f"| {r['scale']:g} | " + " | ".join(cells) + " |")
    lines += ["", f"Fitted scale: **{fit:g}** ({verdict}).", "",
              f"Per-class recall on the sweep frames of houses {args.sweep_houses} (measured, "
              "not fitted: no published per-class recall of GLIP-L on Habitat frames was "
              "found):", "",
              "| level | " + " | ".join(GOALS_HM3D) + " | all classes | precision |",
              "|---" * (3 + len(GOALS_HM3D)) + "|"]
    for name, rec in recall.items():
        lines.append(f"| {name} | " + " | ".join(
            _pct(rec[g]) for g in (*GOALS_HM3D, "all", "precision")) + " |")
    return lines
