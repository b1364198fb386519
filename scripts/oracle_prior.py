#!/usr/bin/env python3
"""Write a prior table (``table`` backend) from the simulator's own placement weights.

A diagnostic, never a default: it tells ESC where the world really puts things, so
``esc eval --prior table:FILE`` separates "the PSL machinery and policy help" from "the
language-model prior is good enough". Room score of (goal, room) = weight / 2; object score of
(goal, other) = the best room where both are placed, min(weight_goal, weight_other) / 2.

    python scripts/oracle_prior.py results/oracle_prior.yaml
"""

from __future__ import annotations

import sys
from pathlib import Path

import yaml

from esc.perception.prompts import MP3D_OBJECTS, ROOMS
from esc.sim.catalog import load_catalog


def main(path: str) -> int:
    cat = load_catalog()
    table: dict[str, dict[str, dict[str, float]]] = {}
    for goal, spec in cat.objects.items():
        rooms = {r: spec.weights.get(r, 0) / 2 for r in ROOMS}
        objects = {}
        for other in MP3D_OBJECTS:
            if other == goal or other not in cat.objects:
                objects[other] = 0.0 if other != goal else 1.0
                continue
            ow = cat.objects[other].weights
            objects[other] = max(min(spec.weights.get(r, 0), ow.get(r, 0)) for r in ROOMS) / 2
        table[goal] = {"room": rooms, "object": {k: v for k, v in objects.items() if k != goal}}
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(yaml.safe_dump(table, sort_keys=True))
    print(f"{path}: {len(table)} goals")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1] if len(sys.argv) > 1 else "results/oracle_prior.yaml"))
