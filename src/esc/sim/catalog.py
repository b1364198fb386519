"""The object and room catalogue of the simulated houses (``data/placement.yaml``).

This is the world's ground truth, never the agent's prior: only the house generator reads it.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from typing import Any

import yaml

PLACES = ("wall", "floor", "wall_mounted", "on_top")


@dataclass(frozen=True)
class RoomSpec:
    """A room type: side length range (m), how many a house has, colours (RGB in [0, 1])."""

    type: str
    side_m: tuple[float, float]
    count: tuple[int, int]
    floor_rgb: tuple[float, float, float]
    wall_rgb: tuple[float, float, float]


@dataclass(frozen=True)
class ObjectSpec:
    """An object category: placement weights per room type, size ranges (m), how it is placed."""

    category: str
    weights: dict[str, int]
    size_m: tuple[tuple[float, float], tuple[float, float], tuple[float, float]]
    place: str
    required: tuple[str, ...]
    on: tuple[str, ...]
    mount_m: tuple[float, float]
    procthor: tuple[str, ...]
    overrides: tuple[str, ...]
    on_top_p: float = 1.0  # chance to go on a host when ``place`` is not ``on_top``
    on_top_scale: float = 1.0  # size factor when on a host


@dataclass(frozen=True)
class Catalog:
    """Everything in ``placement.yaml``, validated."""

    room_types: tuple[str, ...]
    rooms: dict[str, RoomSpec]
    objects: dict[str, ObjectSpec]


def _pair(v: Any) -> tuple[float, float]:
    lo, hi = float(v[0]), float(v[1])
    if not 0 <= lo <= hi:
        raise ValueError(f"bad range {v}")
    return lo, hi


@lru_cache(maxsize=1)
def load_catalog() -> Catalog:
    """Read and validate the packaged ``placement.yaml``.

    :raises ValueError: when the file is inconsistent (unknown room type, bad range, ...).
    """
    text = resources.files("esc.sim").joinpath("data/placement.yaml").read_text()
    raw = yaml.safe_load(text)
    room_types = tuple(raw["room_types"])
    rooms = {}
    for t in room_types:
        r, c = raw["rooms"][t], raw["colours"][t]
        rooms[t] = RoomSpec(t, _pair(r["side_m"]), (int(r["count"][0]), int(r["count"][1])),
                            tuple(c["floor"]), tuple(c["wall"]))
    objects = {}
    for name, o in raw["objects"].items():
        weights = {str(k): int(v) for k, v in o["weights"].items()}
        if set(weights) != set(room_types) or not all(0 <= v <= 2 for v in weights.values()):
            raise ValueError(f"{name}: weights must give 0..2 for every room type")
        if o["place"] not in PLACES:
            raise ValueError(f"{name}: unknown place {o['place']!r}")
        req = tuple(o.get("required", ()))
        if any(r not in room_types or weights[r] == 0 for r in req):
            raise ValueError(f"{name}: required in a room type where its weight is 0")
        size = tuple(_pair(s) for s in o["size_m"])
        objects[name] = ObjectSpec(
            name, weights, size, o["place"], req, tuple(o.get("on_top_of", ())),  # type: ignore[arg-type]
            _pair(o.get("mount_m", (0.0, 0.0))), tuple(o.get("procthor", ())),
            tuple(o.get("overrides", ())), float(o.get("on_top_p", 1.0 if o["place"] ==
                                                           "on_top" else 0.0)),
            float(o.get("on_top_scale", 1.0)))
    return Catalog(room_types, rooms, objects)
