"""Houses as plain data: rooms, doorways, walls and furniture, and their generator profiles.

World frame: x east, y north, z up, metres; the house's south-west corner is at (0, 0).
Walls are built per room, each room owning the inner 5 cm of its walls (two rooms back to back
make a 10 cm wall), so every wall pixel the camera sees belongs to exactly one room.

This module is the data model only; the generators are :mod:`esc.sim.small` (profile
``small``) and :mod:`esc.sim.home` (profile ``home``), and :func:`esc.sim.generate.
generate_house` draws a house of either. The same seed gives the same house, byte for byte
(:meth:`House.to_json`).
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, field

import numpy as np

WALL_HEIGHT_M = 2.5
WALL_THICKNESS_M = 0.05  # per room: two rooms back to back make a 10 cm wall
HALLWAY_WIDTH_M = 1.4
DOOR_WIDTH_M = (0.9, 1.1)
DOOR_CLEARANCE_M = 1.0  # kept free of furniture in front of and behind every doorway
GENERATOR_VERSION = 1


@dataclass(frozen=True)
class Room:
    """A rectangular room.

    :param name: unique name, e.g. ``bedroom_2``.
    :param type: room type (one of the catalogue's, or ``hallway``).
    :param rect: ``(x0, y0, x1, y1)`` in the world frame, metres (inner floor area).
    """

    name: str
    type: str
    rect: tuple[float, float, float, float]
    floor_rgb: tuple[float, float, float]
    wall_rgb: tuple[float, float, float]

    @property
    def polygon(self) -> list[tuple[float, float]]:
        """Corners counter-clockwise from the south-west one."""
        x0, y0, x1, y1 = self.rect
        return [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]

    @property
    def area_m2(self) -> float:
        """Floor area, square metres."""
        x0, y0, x1, y1 = self.rect
        return (x1 - x0) * (y1 - y0)


@dataclass(frozen=True)
class Door:
    """An opening in the wall between two rooms.

    :param axis: ``"x"`` for an opening in a wall running along x (at ``y = at``), ``"y"`` for
        one in a wall along y (at ``x = at``).
    :param lo: start of the opening along the wall, metres.
    :param hi: end of the opening along the wall, metres.
    """

    rooms: tuple[str, str]
    axis: str
    at: float
    lo: float
    hi: float

    @property
    def width_m(self) -> float:
        """Opening width, metres."""
        return self.hi - self.lo

    @property
    def center(self) -> tuple[float, float]:
        """Centre of the opening in the world frame."""
        mid = (self.lo + self.hi) / 2
        return (mid, self.at) if self.axis == "x" else (self.at, mid)


@dataclass(frozen=True)
class Part:
    """A box of an object, in the world frame: centre and half extents (axis-aligned), metres."""

    center: tuple[float, float, float]
    half: tuple[float, float, float]
    rgb: tuple[float, float, float]
    shape: str = "box"  # "box" or "cylinder" (radius = half[0], half height = half[2])


@dataclass(frozen=True)
class ObjectInstance:
    """One object of the house.

    :param id: instance id, unique in the house (>= 1).
    :param category: object category, e.g. ``toilet``.
    :param room: name of the room it stands in.
    :param parts: its boxes; the union is its shape.
    :param blocks: whether it blocks the robot (wall-mounted items above it do not count).
    """

    id: int
    category: str
    room: str
    parts: tuple[Part, ...]
    blocks: bool = True

    @property
    def center(self) -> tuple[float, float, float]:
        """Centre of the bounding box of its parts, world frame, metres."""
        lo, hi = self.bounds
        return ((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2)

    @property
    def bounds(self) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """Axis-aligned bounding box ``(min, max)`` of its parts."""
        lo = np.min([np.subtract(p.center, p.half) for p in self.parts], axis=0)
        hi = np.max([np.add(p.center, p.half) for p in self.parts], axis=0)
        return tuple(lo.tolist()), tuple(hi.tolist())


@dataclass(frozen=True)
class WallBox:
    """One wall segment: axis-aligned box in the world frame, owned by one room."""

    room: str
    center: tuple[float, float, float]
    half: tuple[float, float, float]


@dataclass
class House:
    """A generated house."""

    seed: int
    rooms: list[Room]
    doors: list[Door]
    walls: list[WallBox]
    objects: list[ObjectInstance]
    size_m: tuple[float, float]
    version: int = GENERATOR_VERSION
    attempts: int = 1
    meta: dict[str, float] = field(default_factory=dict)
    profile: str = "small"  # the generator profile (PROFILES); "small" is left out of to_json

    def room(self, name: str) -> Room:
        """The room called ``name``."""
        return next(r for r in self.rooms if r.name == name)

    def room_at(self, x: float, y: float) -> Room | None:
        """The room whose floor contains ``(x, y)``, if any."""
        for r in self.rooms:
            x0, y0, x1, y1 = r.rect
            if x0 <= x <= x1 and y0 <= y <= y1:
                return r
        return None

    def room_count(self) -> int:
        """Rooms as a person counts them: an L-shaped room's second rectangle (``*_l``) is
        not a room of its own; hallways count."""
        return sum(not r.name.endswith("_l") for r in self.rooms)

    def categories(self) -> list[str]:
        """Object categories present, sorted."""
        return sorted({o.category for o in self.objects})

    def instances_of(self, category: str) -> list[ObjectInstance]:
        """All instances of a category."""
        return [o for o in self.objects if o.category == category]

    def to_json(self) -> str:
        """Canonical JSON (sorted keys, rounded floats): identical for identical houses."""
        d = asdict(self)
        if d["profile"] == "small":  # the first profile's houses keep their digests
            del d["profile"]
        return json.dumps(_rounded(d), sort_keys=True, separators=(",", ":"))

    def digest(self) -> str:
        """SHA-256 of :meth:`to_json`, first 16 hex digits."""
        return hashlib.sha256(self.to_json().encode()).hexdigest()[:16]


def _rounded(x: object) -> object:
    if isinstance(x, float):
        return round(x, 6)
    if isinstance(x, dict):
        return {k: _rounded(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_rounded(v) for v in x]
    return x


def build_walls(rooms: list[Room], doors: list[Door]) -> list[WallBox]:
    """Each room's four walls, 5 cm thick inside its rectangle, minus its doorways."""
    t, h = WALL_THICKNESS_M, WALL_HEIGHT_M / 2
    boxes: list[WallBox] = []
    for r in rooms:
        x0, y0, x1, y1 = r.rect
        sides = (("x", y0, x0, x1, y0 + t / 2), ("x", y1, x0, x1, y1 - t / 2),
                 ("y", x0, y0, y1, x0 + t / 2), ("y", x1, y0, y1, x1 - t / 2))
        for axis, at, lo, hi, mid in sides:
            gaps = sorted((d.lo, d.hi) for d in doors if r.name in d.rooms and d.axis == axis
                          and abs(d.at - at) < 1e-6)
            cursor = lo
            for glo, ghi in [*gaps, (hi, hi)]:
                if glo - cursor > 1e-3:
                    c = (cursor + glo) / 2
                    half = (glo - cursor) / 2
                    if axis == "x":
                        boxes.append(WallBox(r.name, (c, mid, h), (half, t / 2, h)))
                    else:
                        boxes.append(WallBox(r.name, (mid, c, h), (t / 2, half, h)))
                cursor = max(cursor, ghi)
    return boxes



PROFILES = {"small": GENERATOR_VERSION, "home": 1}
"""Generator profiles and their versions: ``small`` (this module: 4-9 rooms in two rows, the
first benchmark's houses) and ``home`` (:mod:`esc.sim.home`: houses arranged like real homes,
HM3D-sized)."""


# Where the evaluators and launchers put the mapping node's 40 m map window (its corner cell's
# map-frame x, y; the map frame is the house's frame in the simulator) for a profile's houses.
# One window per profile, never per house: `small` houses (at most 16 m) fit the node's default
# [-20, 20] m; `home` houses (up to 27 m long) need it moved east and north. Whole metres, so
# the cells stay on the default lattice.
MAP_ORIGIN_M: dict[str, tuple[float, float]] = {"small": (-20.0, -20.0), "home": (-6.0, -14.0)}
MAP_SIZE_M = 40.0


def check_profile(profile: str) -> str:
    """``profile`` if it is a known generator profile; ValueError naming them otherwise."""
    if profile not in PROFILES:
        raise ValueError(f"unknown house profile {profile!r} (one of {', '.join(PROFILES)})")
    return profile


