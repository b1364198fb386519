"""``esc bench ...``: speed figures (measured, never asserted in tests)."""

from __future__ import annotations

import argparse
from typing import Any

from esc.commands import emit_json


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
