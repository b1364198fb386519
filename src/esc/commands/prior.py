"""``esc prior`` and ``esc bench prior``: commonsense tables from the command line."""

from __future__ import annotations

import argparse
import dataclasses
import time
from typing import Any

from esc.commands import UserError, emit_json


def _config(args: argparse.Namespace) -> Any:
    from esc.reasoning.config import ReasoningConfig

    changes: dict[str, Any] = {"backend": args.backend, "use_cache": not args.no_cache}
    for field in ("model", "cache_dir", "device", "control_of"):
        value = getattr(args, field, None)
        if value:
            changes[field] = value
    if getattr(args, "chat_base_url", None):  # the chat backend's chat.base_url
        from esc.reasoning.chat import ChatSettings

        changes["backends"] = {"chat": ChatSettings(base_url=args.chat_base_url)}
    return dataclasses.replace(ReasoningConfig(), **changes)


def cmd_prior(args: argparse.Namespace) -> int:
    """Score a goal against candidates and print the table, best first."""
    from esc.perception.prompts import with_goal
    from esc.reasoning.backend import PriorError
    from esc.reasoning.service import PriorService

    config = _config(args)
    if args.candidates:
        cands = [c.strip() for c in args.candidates.split(",") if c.strip()]
        if not cands:
            raise UserError("--candidates is empty")
    else:
        cands = list(with_goal(config.object_candidates if args.kind == "object"
                               else config.room_candidates, ""))
    service = PriorService(config)
    try:
        r = service.table(args.goal, cands, args.kind)
    except PriorError as exc:
        raise UserError(f"{config.backend}: {exc}") from exc
    rows = sorted(zip(r.candidates, r.scores, strict=True), key=lambda p: -p[1])
    question = {"object": f"how likely is a {r.goal} near each object",
                "room": f"how likely is a {r.goal} inside each room"}[r.kind]
    print(f"{question} ({r.backend}, {r.model}, {r.prompt_version})")
    width = max((len(c) for c, _ in rows), default=8)
    for c, s in rows:
        print(f"  {c:<{width}}  {s:5.3f}  {'#' * round(20 * s)}")
    source = "cache hit" if r.cached else (
        f"scored (backend load {service.load_seconds:.2f} s)")
    print(f"{len(rows)} candidates, {source}, {1000 * r.seconds:.1f} ms")
    if args.json:
        emit_json({"goal": r.goal, "kind": r.kind, "backend": r.backend, "model": r.model,
                   "prompt_version": r.prompt_version, "cached": r.cached,
                   "seconds": round(r.seconds, 4),
                   "scores": {c: round(s, 6) for c, s in zip(r.candidates, r.scores,
                                                             strict=True)}})
    return 0


def cmd_bench_prior(args: argparse.Namespace) -> int:
    """Rank quality against ProcTHOR placements, top-1 rooms, load/score/cache times."""
    import tempfile

    import numpy as np

    from esc.eval.prior_quality import evaluate, goal_sets, hm3d_top1, load_weights
    from esc.perception.prompts import MP3D_OBJECTS, ROOMS
    from esc.reasoning.config import ReasoningConfig
    from esc.reasoning.embedding import PHRASINGS, EmbeddingBackend
    from esc.reasoning.service import PriorService
    from esc.reasoning.uniform import UniformBackend

    res: dict[str, Any] = {}
    room_types, weights = load_weights()
    sets = goal_sets(weights)
    print(f"truth: ProcTHOR placement weights, rooms {', '.join(room_types)}; goal sets: "
          f"prompt {len(sets['prompt'])} categories (reported), selection "
          f"{len(sets['selection'])} other types (phrasings chosen here)", flush=True)
    # Default backend: load time (first construction in this process), scoring, cache.
    with tempfile.TemporaryDirectory() as cache_dir:
        config = dataclasses.replace(ReasoningConfig(), cache_dir=cache_dir)
        service = PriorService(config)
        t0 = time.perf_counter()
        service.backend()
        res["embedding_load_s"] = round(time.perf_counter() - t0, 3)
        # Goals outside the object prompt, so no sentence of theirs is embedded already (the
        # prompt's categories are the centring reference and get embedded on the first call).
        goals = [g for g, _ in sets["selection"][:20]]
        miss, hit = [], []
        for g in goals:
            for kind, cands in (("object", MP3D_OBJECTS), ("room", ROOMS)):
                miss.append(service.table(g, cands, kind).seconds)
                r = service.table(g, cands, kind)
                assert r.cached
                hit.append(r.seconds)
        res["embedding_score_ms_median"] = round(1000 * float(np.median(miss)), 2)
        res["cache_hit_ms_median"] = round(1000 * float(np.median(hit)), 3)
    print(f"embedding backend: load {res['embedding_load_s']} s; one table for a new goal "
          f"median {res['embedding_score_ms_median']} ms, the same from the cache median "
          f"{res['cache_hit_ms_median']} ms ({len(miss)} tables of {len(goals)} goals)",
          flush=True)
    # Phrasings, raw and centred, on both goal sets.
    print(f"\n{'phrasing':34s} {'':8s} {'selection: room':>16s} {'object':>7s} | "
          f"{'prompt: room':>13s} {'per goal':>8s} {'object':>7s}")
    table: dict[str, Any] = {}
    for name in PHRASINGS:
        for centred in (False, True):
            b = EmbeddingBackend(name, name, centred)
            sel = evaluate(b.score, sets["selection"], room_types, weights)
            rep = evaluate(b.score, sets["prompt"], room_types, weights)
            key = f"{name}/{'centred' if centred else 'raw'}"
            table[key] = {"selection_room_auc": round(sel.room_auc, 4),
                          "selection_object_auc": round(sel.object_auc, 4),
                          "prompt_room_auc": round(rep.room_auc, 4),
                          "prompt_room_auc_per_goal": round(rep.room_auc_per_goal, 4),
                          "prompt_object_auc": round(rep.object_auc, 4)}
            print(f"{name:34s} {'centred' if centred else 'raw':8s} {sel.room_auc:16.3f} "
                  f"{sel.object_auc:7.3f} | {rep.room_auc:13.3f} {rep.room_auc_per_goal:8.3f} "
                  f"{rep.object_auc:7.3f}", flush=True)
    res["phrasings"] = table
    # The default backend and the no-knowledge baseline on the reported set.
    print()
    default = EmbeddingBackend()
    for name, score in (("embedding", default.score), ("uniform", UniformBackend().score)):
        q = evaluate(score, sets["prompt"], room_types, weights)
        res[f"{name}_room_auc"] = round(q.room_auc, 4)
        res[f"{name}_room_auc_per_goal"] = round(q.room_auc_per_goal, 4)
        res[f"{name}_object_auc"] = round(q.object_auc, 4)
        top = hm3d_top1(score)
        res[f"{name}_hm3d_top1"] = {g: r for g, (r, _) in top.items()}
        res[f"{name}_hm3d_top1_right"] = sum(ok for _, ok in top.values())
        print(f"{name}{' (default: ' + default.prompt_version + ')' if name == 'embedding' else ''}"
              f": room AUC {q.room_auc:.3f} (per goal {q.room_auc_per_goal:.3f}), object AUC "
              f"{q.object_auc:.3f}; HM3D top-1 room: "
              + ", ".join(f"{g} -> {r}{'' if ok else ' (x)'}" for g, (r, ok) in top.items()),
              flush=True)
    print("deberta and chat: not measured here (no weights, no endpoint on this machine)")
    if args.json:
        emit_json(res)
    return 0
