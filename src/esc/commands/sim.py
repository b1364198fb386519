"""``esc sim`` and ``esc episodes``: houses and the episode dataset."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from esc.commands import UserError, emit_json


def _survey(first: int, n: int, profile: str) -> dict[str, Any]:
    import numpy as np

    from esc.sim.generate import generate_house
    from esc.sim.navgrid import NavGrid

    rows: dict[str, list[float]] = {k: [] for k in (
        "rooms", "doors", "objects", "floor_m2", "navigable_m2", "room_side_m", "door_m",
        "attempts", "hallway")}
    cats: dict[str, int] = {}
    for seed in range(first, first + n):
        h = generate_house(seed, profile=profile)
        nav = NavGrid.from_house(h)
        typed = [r for r in h.rooms if r.type != "hallway"]
        rows["rooms"].append(sum(not r.name.endswith("_l") for r in typed))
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
    return {"houses": n, "first_seed": first, "profile": profile, "stats": stats,
            "houses_with_category": dict(sorted(cats.items()))}


def cmd_sim(args: argparse.Namespace) -> int:
    if args.survey:
        res = _survey(args.seed, args.survey, args.profile)
        print(f"{args.survey} {args.profile} houses from seed {args.seed}:  min / median / max")
        for k, v in res["stats"].items():
            if "median" in v:
                print(f"  {k:<13} {v['min']:>7} {v['median']:>7} {v['max']:>7}")
        print(f"  houses with a hallway: {res['stats']['hallway']['fraction']:.0%}")
        print("  houses containing each category: " + ", ".join(
            f"{k} {v}" for k, v in res["houses_with_category"].items()))
        if args.json:
            emit_json(res)
        return 0
    from esc.sim.episodes import load_split
    from esc.sim.generate import generate_house
    from esc.sim.navgrid import NavGrid
    from esc.sim.topdown import draw_house, save

    profile = args.profile
    eps = []
    if args.split:
        from esc.sim.episodes import SPLITS

        eps = [e for e in load_split(args.split) if e.house_seed == args.seed]
        if args.split in SPLITS:
            profile = SPLITS[args.split].profile
    house = generate_house(args.seed, profile=profile)
    nav = NavGrid.from_house(house)
    starts: list[tuple[float, float, float]] = []
    goals: list[str] = []
    if eps:
        starts, goals = [e.start for e in eps], sorted({e.goal for e in eps})
    out = Path(args.out or f"results/sim/house_{args.seed}.png")
    save(draw_house(house, starts, goals), out)
    w, h = house.size_m
    counts: dict[str, int] = {}
    for o in house.objects:
        counts[o.category] = counts.get(o.category, 0) + 1
    rooms = [{"name": r.name, "type": r.type, "area_m2": round(r.area_m2, 2)}
             for r in house.rooms]
    info = {"seed": house.seed, "profile": house.profile, "digest": house.digest(),
            "size_m": [round(w, 2), round(h, 2)],
            "rooms": rooms,
            "doors": len(house.doors), "objects": len(house.objects), "categories": counts,
            "navigable_m2": round(float(nav.navigable.sum()) * nav.resolution**2, 2),
            "episodes_drawn": len(starts), "picture": str(out)}
    print(f"{house.profile} house {house.seed} ({info['digest']}): {w:.1f} x {h:.1f} m, "
          f"{house.room_count()} rooms ({len(house.rooms)} rectangles), "
          f"{len(house.doors)} doors, {len(house.objects)} objects, "
          f"{info['navigable_m2']} m^2 navigable")
    for r in rooms:
        print(f"  {r['name']!s:<16} {r['type']!s:<13} {r['area_m2']:6.1f} m^2")
    print("  objects: " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())))
    print(f"picture: {out}")
    if args.json:
        emit_json(info)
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
    s = summary(eps, houses=True)
    s["split"] = args.split
    print(f"split {args.split}: {s['episodes']} episodes over {s['houses']} "
          f"{'/'.join(s['profiles'])} houses; d0 median "
          f"{s['d0_m']['median']:.2f} m (min {s['d0_m']['min']:.2f}, max {s['d0_m']['max']:.2f})")
    print(f"  houses: {s['floor_m2_mean']} m^2 of navigable floor and {s['rooms_mean']} rooms "
          "on average")
    print("  goals: " + ", ".join(f"{k} {v}" for k, v in s["goals"].items()))
    if args.list:
        for e in eps:
            print(f"  {e.episode_id:<8} house {e.house_seed:<5} {e.goal:<16} d0 {e.d0_m:6.2f} m "
                  f"start ({e.start[0]:.2f}, {e.start[1]:.2f}, {e.start[2]:.2f})")
    if args.json:
        emit_json(s)
    return 0
