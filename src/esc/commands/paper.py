"""``esc paper table2|table4|table5``: one of the paper's tables with our numbers beside its own.

Each command runs what its table needs through ``esc eval``'s machinery (in-process graph,
discrete actions, resumable: episode runs already in the results folder are kept) and writes
``OUT/<table>.md`` in the paper's layout, with bootstrap 95% CIs on our numbers and the
paper's HM3D (tables 2 and 4) or MP3D (table 5) numbers in the last columns. The paper's
numbers are of its benchmark, not ours: they are there to compare the *pattern* (which rows
win, by how much), not to be matched.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

import numpy as np

from esc.commands import UserError

# The paper's numbers (ESC, ICML 2023), percent; FrontierDist in metres, time in seconds.
PAPER_TABLE2_HM3D = {  # table 2, HM3D columns: SPL, SR, SoftSPL
    "gow": (18.8, 33.1, 27.0), "esc-object": (21.8, 39.3, 30.6),
    "esc-room": (22.3, 39.3, 30.2), "esc": (22.3, 39.2, 31.1)}
PAPER_TABLE4_HM3D = {  # table 4: FrontierDist, exploration, detection, planning errors
    "gow": (8.2, 14.3, 40.6, 12.1), "esc": (7.6, 10.6, 40.8, 9.5)}
PAPER_TABLE5_MP3D = {  # table 5, object reasoning: SPL, SR, SoftSPL, inference time
    "admm": (12.9, 27.0, 22.1, 2.13), "onehot": (13.7, 27.8, 24.1, 0.25)}

TABLE2_ROWS = ("gow", "random-frontier", "esc-object", "esc-room", "esc", "esc@uniform",
               "esc@constant", "esc@shuffled", "esc@oracle", "esc@oracle-weights")
# Diagnostic rows (--diagnostics): which level holds a good prior back.
DIAGNOSTIC_ROWS = ("esc-object@oracle", "esc-room@oracle", "esc+truth-rooms",
                   "esc+truth-rooms@oracle")
ROW_NAMES = {"gow": "GoW (no commonsense, closest frontier)",
             "random-frontier": "random frontier (no commonsense, not greedy)",
             "esc-object": "ESC w/o room", "esc-room": "ESC w/o object", "esc": "ESC",
             "esc@uniform": "ESC, uniform prior (PSL without commonsense)",
             "esc@constant": "ESC, constant prior (the LM's median per goal and kind)",
             "esc@shuffled": "ESC, shuffled prior (the LM's scores on the wrong labels)",
             "esc@oracle": "ESC, calibrated oracle (measured co-occurrence)",
             "esc@oracle-weights": "ESC, placement-weight oracle (diagnostic)",
             "esc-object@oracle": "ESC w/o room, calibrated oracle (diagnostic)",
             "esc-room@oracle": "ESC w/o object, calibrated oracle (diagnostic)",
             "esc+truth-rooms": "ESC, true room layer (diagnostic)",
             "esc+truth-rooms@oracle": "ESC, true room layer, calibrated oracle (diagnostic)"}
# The paired comparisons of table 2: (row, over row, what it measures).
TABLE2_PAIRS = (
    ("esc", "gow", "ESC against the closest frontier"),
    ("esc", "random-frontier", "ESC against a frontier chosen at random"),
    ("esc", "esc@shuffled", "the commonsense effect: the right score on the right label"),
    ("esc", "esc@constant", "the ranking, against the scores' level alone"),
    ("esc", "esc@uniform", "the language-model prior against no prior"),
    ("esc@oracle", "esc@uniform", "the bound: perfect commonsense of these houses"),
    ("esc@oracle-weights", "esc@uniform", "the placement-weight oracle"),
    # --diagnostics: each level and the true room layer, against no prior and against the row
    # it changes.
    ("esc-object@oracle", "esc@uniform", "perfect object commonsense alone"),
    ("esc-object@oracle", "esc@oracle", "the bound without its room level"),
    ("esc-room@oracle", "esc@uniform", "perfect room commonsense alone"),
    ("esc-room@oracle", "esc@oracle", "the bound without its object level"),
    ("esc+truth-rooms", "esc@uniform", "ESC on true rooms, against no prior"),
    ("esc+truth-rooms", "esc", "what the paper's room boxes cost ESC"),
    ("esc+truth-rooms@oracle", "esc@uniform", "the bound on true rooms, against no prior"),
    ("esc+truth-rooms@oracle", "esc@oracle", "what the paper's room boxes cost the bound"),
)
TABLE5_SOLVERS = ("onehot", "admm")


def _ordinal(n: int) -> str:
    """``2nd``, ``3rd``, ``4th``, ``11th``, ``21st``: the English ordinal of ``n``.

    >>> [_ordinal(n) for n in (1, 2, 3, 4, 11, 12, 13, 21, 22, 101)]
    ['1st', '2nd', '3rd', '4th', '11th', '12th', '13th', '21st', '22nd', '101st']
    """
    suffix = "th" if 10 <= n % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(n % 10, "th")
    return f"{n}{suffix}"


def _eval(args: argparse.Namespace, methods: tuple[str, ...], solver: str) -> Path:
    """Run (or resume) the episode runs of ``methods`` with ``solver``; return the folder.
    With ``--report-only``, run nothing: the table is written from what is recorded."""
    from esc.commands.evaluate import cmd_eval

    out = Path(args.out) / "runs" / run_name(args.split, _noise(args), solver,
                                             getattr(args, "approach", "view-point"))
    if getattr(args, "report_only", False):
        ledger = _ledger(args, out)
        if not out.is_dir() and not (ledger is not None and ledger.is_dir()):
            raise UserError(f"--report-only: nothing recorded in {out}"
                            + (f" or in the ledger {ledger}" if ledger is not None else "")
                            + " yet")
        return out
    ns = argparse.Namespace(
        split=args.split, methods=",".join(methods), episodes=args.episodes, every=args.every,
        offset=0, graph="inproc", realtime=False, workers=args.workers, backend="local",
        ray_address=None, size=args.size, out=str(out), no_pictures=True, prior="embedding",
        solver=solver, action_space="discrete", noise=_noise(args), json=False,
        approach=getattr(args, "approach", "view-point"),
        ledger=(str(Path(args.ledger) / out.name) if getattr(args, "ledger", None) else None))
    rc = cmd_eval(ns)
    if rc not in (0, 1):
        raise UserError(f"esc eval stopped (exit {rc}); the same command resumes")
    return out


def run_name(split: str, noise: str, solver: str, approach: str) -> str:
    """The folder of one run (results and ledger): ``val-paper-onehot`` for the records of
    ``approach: paper-v1`` (the name they were committed under), with the approach appended
    for any other, so that the two never mix.

    >>> [run_name("val", "paper", "onehot", a) for a in ("paper-v1", "view-point")]
    ['val-paper-onehot', 'val-paper-onehot-view-point']
    """
    base = f"{split}-{noise}-{solver}"
    return base if approach == "paper-v1" else f"{base}-{approach}"


def _ledger(args: argparse.Namespace, folder: Path) -> Path | None:
    """The ledger folder of the run in ``folder`` (``--ledger``), or None."""
    return Path(args.ledger) / folder.name if getattr(args, "ledger", None) else None


def _records(folder: Path, methods: tuple[str, ...], args: argparse.Namespace
             ) -> dict[str, list[dict[str, Any]]]:
    """The records of ``methods`` for this command's episodes, by method: those of the
    results folder, and with ``--ledger`` those of the ledger too (a table from a fresh clone:
    the committed records alone; the results folder's record wins where both have one)."""
    from esc.eval.report import safe_name
    from esc.eval.store import read_ledger, read_records
    from esc.sim.episodes import load_split

    eps = load_split(args.split)[::args.every]
    if args.episodes is not None:
        eps = eps[:args.episodes]
    ids = {e.episode_id for e in eps}
    out: dict[str, list[dict[str, Any]]] = {m: [] for m in methods}
    ledger = _ledger(args, folder)
    for m in methods:
        by_id = read_ledger(ledger / f"{safe_name(m)}.jsonl.gz", m) if ledger else {}
        by_id.update({str(r.get("episode_id")): r for r in read_records(folder, m)})
        out[m] = [r for e, r in sorted(by_id.items()) if e in ids]
    return out


def _ci(values: list[float]) -> str:
    from esc.eval.bootstrap import bootstrap_ci

    if not values:
        return "–"
    lo, hi = bootstrap_ci(values)
    return f"{100 * float(np.mean(values)):.1f} [{100 * lo:.1f}, {100 * hi:.1f}]"


def _metric(recs: list[dict[str, Any]], key: str) -> list[float]:
    return [float(r["success"]) if key == "sr" else float(r[key]) for r in recs]


def _relative(a: list[dict[str, Any]], b: list[dict[str, Any]], key: str) -> str:
    from esc.eval.bootstrap import paired_bootstrap_ratio

    ra = {r["episode_id"]: r for r in a}
    rb = {r["episode_id"]: r for r in b}
    common = sorted(set(ra) & set(rb))
    if not common:
        return "–"
    c = paired_bootstrap_ratio(_metric([ra[e] for e in common], key),
                               _metric([rb[e] for e in common], key)).as_dict()
    if c["estimate"] is None:
        return f"undefined ({c.get('note') or 'no data'})"
    lo, hi = c["ci"]
    sig = "" if lo is None or hi is None else (" (significant)" if lo > 0 or hi < 0 else
                                               " (not significant)")
    ci = "" if lo is None or hi is None else f" [{100 * lo:+.1f}%, {100 * hi:+.1f}%]"
    return f"{100 * c['estimate']:+.1f}%{ci}{sig}, {len(common)} episodes"


def _failure_shares(recs: list[dict[str, Any]]) -> list[float]:
    """:func:`esc.eval.summary.failure_shares` in % of all episodes."""
    from esc.eval.summary import failure_shares

    return [100 * f for f in failure_shares(recs)]


def _noise(args: argparse.Namespace) -> str:
    return str(getattr(args, "noise", "paper"))


def _header(args: argparse.Namespace, title: str) -> list[str]:
    every = f", every {_ordinal(args.every)} episode" if args.every > 1 else ""
    if getattr(args, "report_only", False):
        every += " (--report-only: the episodes recorded so far; a row may have fewer)"
    first = f", first {args.episodes}" if args.episodes else ""
    return [f"# {title}", "", f"Ours: split `{args.split}`{every}{first}, in-process graph, "
            f"{args.size}, detector noise `{_noise(args)}`, Habitat's discrete actions, "
            f"approach `{getattr(args, 'approach', 'view-point')}`, "
            "500-step budget; means with bootstrap 95% CIs (2,000 resamples). Command: `esc "
            f"paper {args.table} --split {args.split} --noise {_noise(args)}"
            + (f" --every {args.every}" if args.every > 1 else "")
            + (f" --episodes {args.episodes}" if args.episodes else "")
            + (" --diagnostics" if getattr(args, "diagnostics", False) else "")
            + (f" --rows {','.join(args.rows)}" if getattr(args, "rows", None) else "")
            + (f" --ledger {args.ledger}" if getattr(args, "ledger", None) else "")
            + f" --approach {getattr(args, 'approach', 'view-point')}`.", ""]


def table2(args: argparse.Namespace) -> list[str]:
    """The ablation of commonsense levels, with the knowledge-free controls and the bounds."""
    rows = TABLE2_ROWS + (DIAGNOSTIC_ROWS if getattr(args, "diagnostics", False) else ())
    if getattr(args, "rows", None):
        unknown = [r for r in args.rows if r not in rows]
        if unknown:
            raise UserError(f"--rows: no table 2 row {', '.join(unknown)} (its rows: "
                            f"{', '.join(rows)}"
                            + ("" if getattr(args, "diagnostics", False) else
                               "; the diagnostic ones need --diagnostics") + ")")
        rows = tuple(r for r in rows if r in args.rows)
    folder = _eval(args, rows, "onehot")
    recs = _records(folder, rows, args)
    lines = _header(args, "Table 2: levels of commonsense reasoning")
    lines += ["| method | episodes | SR | SPL | SoftSPL | paper SR | paper SPL | paper SoftSPL |",
              "|---|---|---|---|---|---|---|---|"]
    for m in rows:
        p = PAPER_TABLE2_HM3D.get(m)
        paper = " | ".join(f"{v:.1f}" for v in (p[1], p[0], p[2])) if p else "– | – | –"
        r = recs[m]
        lines.append(f"| {ROW_NAMES[m]} | {len(r)} | {_ci(_metric(r, 'sr'))} | "
                     f"{_ci(_metric(r, 'spl'))} | {_ci(_metric(r, 'softspl'))} | {paper} |")
    lines += ["", "The paper has no random-frontier, uniform, constant, shuffled or oracle row; "
              "its CoW row (CLIP without commonsense) has no HM3D numbers and no counterpart "
              "here (our detector is the simulated GLIP stand-in). Every row's definition: "
              "docs/reproduction.md.", "", "Paired bootstrap, relative change (the same "
              "episodes):", ""]
    for a, b, what in TABLE2_PAIRS:
        if a in recs and b in recs:
            lines.append(f"- {a} over {b} ({what}): SR {_relative(recs[a], recs[b], 'sr')}; "
                         f"SPL {_relative(recs[a], recs[b], 'spl')}")
    lines += ["", "Where the language-model prior falls between no commonsense (uniform) and "
              "perfect commonsense (oracle), (ESC − uniform) / (oracle − uniform):", ""]
    for key in ("sr", "spl"):
        u, e, o = (float(np.mean(_metric(recs[m], key))) if recs.get(m) else math.nan
                   for m in ("esc@uniform", "esc", "esc@oracle"))
        gap = o - u
        share = "undefined (oracle no better than uniform)" if not gap > 0 else \
            f"{100 * (e - u) / gap:.0f}% of the gap"
        lines.append(f"- {key.upper()}: uniform {100 * u:.1f}, ESC {100 * e:.1f}, oracle "
                     f"{100 * o:.1f}: {share}")
    lines += ["", "Why episodes fail, % of all episodes (exploration / detection / planning, "
              "the paper's classes: docs/planner.md):", ""]
    for m in rows:
        if recs[m]:
            lines.append(f"- {ROW_NAMES[m]}: " + " / ".join(
                f"{v:.1f}" for v in _failure_shares(recs[m])))
    lines += ["", "How often commonsense decides: of each row's frontier choices, the share "
              "where a uniform prior, solved on the same groundings, would have chosen another "
              "frontier (a row whose share is small cannot be far from uniform, whatever its "
              "prior):", ""]
    for m in [r for r in rows if r.startswith("esc")]:
        flags = [f for r in recs[m] for f in r.get("prior_changed_choice", [])]
        eps = [r for r in recs[m] if r.get("prior_changed_choice")]
        lines.append(f"- {ROW_NAMES[m]}: " + (
            f"{100 * float(np.mean(flags)):.0f}% of {len(flags)} choices in {len(eps)} "
            "episodes" if flags else "no choice recorded with its counterfactual"))
    return lines


def table4(args: argparse.Namespace) -> list[str]:
    """Exploration efficiency and the error split of GoW and ESC."""
    rows = ("gow", "esc")
    folder = _eval(args, rows, "onehot")
    recs = _records(folder, rows, args)
    lines = _header(args, "Table 4: exploration efficiency and errors")
    lines += ["| method | episodes | FrontierDist to the goal object (m) | to its view points "
              "(m) | exploration % | detection % | planning % | paper FrontierDist | paper "
              "expl. | paper det. | paper plan. |",
              "|---|---|---|---|---|---|---|---|---|---|---|"]
    for m in rows:
        r = recs[m]
        obj = [d for x in r for d in x.get("frontier_object_distances_m") or ()
               if math.isfinite(d)]
        view = [d for x in r for d in x.get("frontier_distances_m") or () if math.isfinite(d)]
        errs = _failure_shares(r)
        p = PAPER_TABLE4_HM3D[m]
        lines.append(f"| {m} | {len(r)} | {np.mean(obj) if obj else math.nan:.2f} | "
                     f"{np.mean(view) if view else math.nan:.2f} | "
                     + " | ".join(f"{e:.1f}" for e in errs) + " | "
                     + " | ".join(f"{v:.1f}" for v in p) + " |")
    fails = [x for x in recs["gow"] if not x["success"]]
    share = (100 * sum(x.get("failure") == "exploration" for x in fails) / len(fails)
             if fails else math.nan)
    lines += ["", f"Errors are % of all episodes (the paper's definitions: docs/planner.md). Of "
              f"GoW's {len(fails)} failures, {share:.0f}% are exploration failures (the "
              "paper: 14.3 of 67.0 points, 21%)."]
    lines += ["", "Planning failures by what ended them (% of all episodes; "
              "esc.eval.failures.planning_cause):", ""]
    lines += planning_split_lines({m: recs[m] for m in rows})
    return lines


def planning_split_lines(recs: dict[str, list[dict[str, Any]]]) -> list[str]:
    """One line per row: its planning failures split by :func:`planning_cause`, as % of
    the row's episodes, most frequent first."""
    from collections import Counter

    from esc.eval.failures import planning_cause

    out = []
    for m, r in recs.items():
        causes = Counter(planning_cause(x) for x in r if x.get("failure") == "planning")
        parts = ", ".join(f"{cause} {100 * n / len(r):.1f}" for cause, n in
                          sorted(causes.items(), key=lambda kv: (-kv[1], kv[0])))
        out.append(f"- {m}: {parts or 'none'}")
    return out


def table5(args: argparse.Namespace) -> list[str]:
    """The PSL solvers' SR, SPL and inference time (object reasoning, as the paper)."""
    lines = _header(args, "Table 5: PSL solvers (object reasoning)")
    lines += ["| solver | episodes | SR | SPL | SoftSPL | inference ms (median) | paper SR | "
              "paper SPL | paper SoftSPL | paper time s |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for solver in TABLE5_SOLVERS:
        folder = _eval(args, ("esc-object",), solver)
        r = _records(folder, ("esc-object",), args)["esc-object"]
        ms_ok = [float(v) for x in r for v in x.get("solve_ms") or ()]
        p = PAPER_TABLE5_MP3D[solver]
        lines.append(f"| {solver} | {len(r)} | {_ci(_metric(r, 'sr'))} | "
                     f"{_ci(_metric(r, 'spl'))} | {_ci(_metric(r, 'softspl'))} | "
                     f"{np.median(ms_ok) if ms_ok else math.nan:.2f} ({len(ms_ok)} inferences) "
                     f"| {p[1]:.1f} | {p[0]:.1f} | {p[2]:.1f} | {p[3]:.2f} |")
    lines += ["", "Inference time: grounding plus solving per frontier choice on this machine "
              "(the paper's: per PSL inference on its machine)."]
    return lines


TABLES = {"table2": table2, "table4": table4, "table5": table5}


def cmd_paper(args: argparse.Namespace) -> int:
    """Run and write one of the paper's tables."""
    if args.every < 1:
        raise UserError("--every must be at least 1")
    if args.episodes is not None and args.episodes < 1:
        raise UserError("--episodes must be at least 1")
    lines = TABLES[args.table](args)
    out = Path(args.out) / f"{args.table}-{args.split}-{_noise(args)}.md"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    print(f"\nwritten: {out}")
    return 0
