"""The ``home`` house profile: houses arranged like real homes (docs/sim.md, "The home profile").

Fixed from published descriptions before any ESC run, never from results:

* **Layout** (ProcTHOR-10K's room-spec trees, ``shared/data/procthor-house-structure.json``,
  allenai/procthor at 53d5bd4, Apache-2.0): public rooms are grouped together (kitchen and
  living room share a group in every spec), each bedroom is grouped with its own bathroom in
  the larger specs, bathrooms prefer a single door, a bedroom is about twice a bathroom's area.
  Here: a **public block** at the west end (the entrance side: living room, kitchen next to the
  dining room, sometimes an office or lounge), and a **hallway spine** running east into the
  **private wing** (bedrooms, some with an en-suite bathroom that opens only into the bedroom,
  bathrooms off the hallway, and a laundry room, office or gym). Public rooms near the
  entrance, private rooms deeper.
* **Open plan and L shapes**: in about half the houses kitchen, dining and living room are
  joined by wide openings with no wall between them, so a room's type (its floor) shows before
  its objects do; some living rooms and bedrooms are L-shaped, two rectangles of one room
  joined along their whole common side.
* **Functional groups** (ProcTHOR's asset groups, same file): the TV on one wall and the sofa
  facing it about 2.2 m away (``television-sofa``: 1.99-2.23 m), an armchair beside the sofa
  and a coffee table between; a nightstand by the bed's head; chairs at the dining table
  (``chair-diningtable-*``) and at the desk (``desk-with-chair``); stools at the kitchen
  counter; toilet, sink and bath or shower together in a bathroom. Then each room gets
  clutter drawn by the catalogue's placement weights, up to ProcTHOR's per-room floor-object
  cap (7 with p 0.865, else 6/5/4/1: ``SamplingVars.max_floor_objects_per_room``).
* **Size**: about 110 m² of navigable floor and 10-14 rooms, as HM3D's houses (docs/sim.md
  gives the measured figures and their sources).

The data model (:class:`~esc.sim.house.House` and its parts) is the small profile's; only the
arrangement differs.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from esc.sim.catalog import Catalog, ObjectSpec
from esc.sim.house import WALL_THICKNESS_M, Door, ObjectInstance, Part, Room
from esc.sim.small import (
    BASE_RGB,
    SINGLE_PER_ROOM,
    _chairs_around,
    _colour,
    _jitter,
    _parts,
    _place,
    _Placer,
)

HOME_VERSION = 1
HALLWAY_WIDTH_M = (1.2, 1.5)
ROW_DEPTH_M = (3.6, 4.8)  # depth of the rooms on each side of the hallway
DOOR_WIDTH_M = (0.85, 1.0)
OPENING_WIDTH_M = (1.8, 2.6)  # a wide opening between two public rooms (not open plan)
# Widths (m, along the hallway) of the private wing's rooms.
SLOT_WIDTH_M = {"bedroom": (3.2, 4.4), "bathroom": (2.2, 2.8), "office room": (2.8, 3.6),
                "gym": (3.2, 4.0), "laundry room": (2.2, 2.8), "lounge": (3.4, 4.4)}
ENSUITE_M = ((2.0, 2.5), (2.2, 2.8))  # en-suite column width, bathroom depth
P_OPEN_PLAN = 0.5
P_L_SHAPED = 0.35
MAX_OBJECTS = 150
# ProcTHOR SamplingVars.max_floor_objects_per_room: 7 with p 0.865, else 6, 5, 4 or 1.
FLOOR_CAP = ((7, 0.865), (6, 0.05), (5, 0.035), (4, 0.025), (1, 0.025))
HALLWAY_RGB = ((0.7, 0.68, 0.62), (0.9, 0.9, 0.88))


@dataclass
class _Rooms:
    rng: np.random.Generator
    cat: Catalog
    rooms: list[Room]
    doors: list[Door]
    counts: dict[str, int]

    def add(self, type_: str, rect: tuple[float, float, float, float], same_as: Room | None = None
            ) -> Room:
        """A room; ``same_as``: the second rectangle of an L-shaped room (its own name)."""
        if type_ == "hallway":
            floor, wall = HALLWAY_RGB
        elif same_as is not None:
            floor, wall = same_as.floor_rgb, same_as.wall_rgb
        else:
            spec = self.cat.rooms[type_]
            floor, wall = _jitter(spec.floor_rgb, self.rng), _jitter(spec.wall_rgb, self.rng)  # type: ignore[assignment]
        if same_as is not None:
            name = f"{same_as.name}_l"
        else:
            self.counts[type_] = self.counts.get(type_, 0) + 1
            name = f"{type_.replace(' ', '_')}_{self.counts[type_]}"
        room = Room(name, type_, tuple(round(v, 4) for v in rect), floor, wall)  # type: ignore[arg-type]
        self.rooms.append(room)
        return room

    def door(self, a: Room, b: Room, width: tuple[float, float] | None = DOOR_WIDTH_M,
             full: bool = False) -> None:
        """A doorway on the common side of ``a`` and ``b`` (``full``: the whole side open;
        ``width=None`` with full=False: a wide opening)."""
        ax0, ay0, ax1, ay1 = a.rect
        bx0, by0, bx1, by1 = b.rect
        if abs(ax1 - bx0) < 1e-6 or abs(bx1 - ax0) < 1e-6:
            axis, at = "y", (ax1 if abs(ax1 - bx0) < 1e-6 else ax0)
            lo, hi = max(ay0, by0), min(ay1, by1)
        elif abs(ay1 - by0) < 1e-6 or abs(by1 - ay0) < 1e-6:
            axis, at = "x", (ay1 if abs(ay1 - by0) < 1e-6 else ay0)
            lo, hi = max(ax0, bx0), min(ax1, bx1)
        else:
            raise ValueError(f"rooms {a.name} and {b.name} share no side")
        if hi - lo < 0.9:
            raise ValueError(f"rooms {a.name} and {b.name} share less than 0.9 m")
        if full:
            self.doors.append(Door((a.name, b.name), axis, at, lo, hi))
            return
        w = self.rng.uniform(*(width or OPENING_WIDTH_M))
        w = min(w, hi - lo - 0.3)
        start = self.rng.uniform(lo + 0.15, hi - 0.15 - w)
        self.doors.append(Door((a.name, b.name), axis, at, round(start, 4),
                               round(start + w, 4)))


def _widths(rng: np.random.Generator, types: list[str]) -> list[float]:
    return [float(rng.uniform(*SLOT_WIDTH_M[t])) for t in types]


Unit = tuple[str, bool]  # a private room's type, and whether it has an en-suite bathroom


def _private_rows(rng: np.random.Generator) -> tuple[list[Unit], list[Unit]]:
    """Room types of the private wing's two rows, each ``(type, has_ensuite)``."""
    n_bed = int(rng.choice([2, 3, 4], p=[0.35, 0.45, 0.2]))
    units: list[Unit] = [("bedroom", i == 0 or rng.random() < 0.3)
                                     for i in range(n_bed)]
    units.append(("bathroom", False))  # the bathroom off the hallway
    if n_bed >= 3 and rng.random() < 0.5:
        units.append(("bathroom", False))
    for t, p in (("laundry room", 0.5), ("office room", 0.35), ("gym", 0.2)):
        if rng.random() < p:
            units.append((t, False))
    order = [units[i] for i in rng.permutation(len(units))]
    rows: tuple[list[Unit], list[Unit]] = ([], [])
    width = [0.0, 0.0]
    for u in order:  # balance the rows' lengths
        r = int(width[1] < width[0])
        rows[r].append(u)
        width[r] += float(np.mean(SLOT_WIDTH_M[u[0]])) + (2.25 if u[1] else 0.0)
    return rows


def _layout(rng: np.random.Generator, cat: Catalog) -> tuple[list[Room], list[Door], float, float]:
    rb = _Rooms(rng, cat, [], [], {})
    hw = float(rng.uniform(*HALLWAY_WIDTH_M))
    d_s, d_n = (float(rng.uniform(*ROW_DEPTH_M)) for _ in range(2))
    y_h0, y_h1 = d_s, d_s + hw
    top = y_h1 + d_n
    # -- private wing: slots along the hallway, both rows stretched to one length
    rows = _private_rows(rng)
    widths = [_widths(rng, [t for t, _ in row]) for row in rows]
    ens = [[float(rng.uniform(*ENSUITE_M[0])) if e else 0.0 for _, e in row] for row in rows]
    lengths = [sum(w) + sum(e) for w, e in zip(widths, ens, strict=True)]
    wing = max(lengths)
    for r in range(2):
        k = (wing - sum(ens[r])) / max(sum(widths[r]), 1e-6)
        widths[r] = [w * k for w in widths[r]]
    # -- public block: living room south (spanning to the hallway's far side), kitchen and
    # dining room north; kitchen next to dining; sometimes an office or lounge as well.
    x_liv = float(rng.uniform(5.5, 7.5))
    north = ["kitchen", "dining room"] if rng.random() < 0.5 else ["dining room", "kitchen"]
    extra = rng.random()
    if extra < 0.25:
        north.append("lounge")
    elif extra < 0.45:
        north.append("office room")
    nw = {"kitchen": (3.2, 4.2), "dining room": (3.2, 4.0), "lounge": (3.4, 4.2),
          "office room": (2.8, 3.4)}
    l_shaped = rng.random() < P_L_SHAPED
    l_width = float(rng.uniform(2.8, 3.6)) if l_shaped else 0.0
    n_widths = [float(rng.uniform(*nw[t])) for t in north]
    x_pub = max(x_liv, l_width + sum(n_widths))
    k = (x_pub - l_width) / sum(n_widths)
    n_widths = [w * k for w in n_widths]
    open_plan = rng.random() < P_OPEN_PLAN
    living = rb.add("living room", (0.0, 0.0, x_pub, y_h1))
    public: list[Room] = []
    x = 0.0
    if l_shaped:
        living_l = rb.add("living room", (0.0, y_h1, l_width, top), same_as=living)
        rb.door(living, living_l, full=True)
        x = l_width
        public.append(living_l)
    for t, w in zip(north, n_widths, strict=True):
        public.append(rb.add(t, (x, y_h1, x + w, top)))
        x += w
    kitchen = next(r for r in public if r.type == "kitchen")
    dining = next(r for r in public if r.type == "dining room")
    rb.door(kitchen, dining, width=None if open_plan else DOOR_WIDTH_M, full=open_plan)
    for room in public:  # each north room opens into the living room below it
        if room.name.endswith("_l"):
            continue
        if open_plan and room is dining:
            rb.door(living, room, full=True)
        elif open_plan and room is kitchen:
            rb.door(living, room, width=None)
        else:
            rb.door(living, room, width=DOOR_WIDTH_M)
    # -- hallway and the private rooms along it
    hall = rb.add("hallway", (x_pub, y_h0, x_pub + wing, y_h1))
    rb.door(living, hall, full=True)  # the spine starts at the public block
    for r, row in enumerate(rows):
        x = x_pub
        y0, y1 = (0.0, y_h0) if r == 0 else (y_h1, top)
        back_lo = r == 0  # the south row's back wall is at y = 0
        for (t, ensuite), w, e in zip(row, widths[r], ens[r], strict=True):
            main = rb.add(t, (x, y0, x + w, y1))
            rb.door(main, hall)
            if ensuite:
                # the bedroom's part in front of the en-suite stays at least 1.2 m deep
                de = min(float(rng.uniform(*ENSUITE_M[1])), (y1 - y0) - 1.2)
                xb = x + w
                if back_lo:
                    bath_rect = (xb, y0, xb + e, y0 + de)
                    ext_rect = (xb, y0 + de, xb + e, y1)
                else:
                    bath_rect = (xb, y1 - de, xb + e, y1)
                    ext_rect = (xb, y0, xb + e, y1 - de)
                ext = rb.add(t, ext_rect, same_as=main)
                rb.door(main, ext, full=True)
                bath = rb.add("bathroom", bath_rect)
                rb.door(bath, main)  # one door, into the bedroom only
            x += w + e
    return rb.rooms, rb.doors, x_pub + wing, top


# -- furniture -----------------------------------------------------------------------------
@dataclass(frozen=True)
class _Slot:
    """A footprint against a wall: centre, whether its width runs along x, the room-inward
    normal (nx, ny) and the along-wall tangent."""

    cx: float
    cy: float
    axis_x: bool
    normal: tuple[float, float]
    depth: float = 0.0  # the anchor's depth (m), for objects flush beside it

    @property
    def tangent(self) -> tuple[float, float]:
        return (1.0, 0.0) if self.axis_x else (0.0, 1.0)

    def at(self, along: float, out: float) -> tuple[float, float]:
        """A point ``along`` the wall and ``out`` into the room from the centre, metres."""
        tx, ty = self.tangent
        nx, ny = self.normal
        return self.cx + along * tx + out * nx, self.cy + along * ty + out * ny

    @property
    def back(self) -> int:
        """``_parts``' back-rest side: towards the wall."""
        n = self.normal[1] if self.axis_x else self.normal[0]
        return -1 if n > 0 else 1


class _Furnisher:
    def __init__(self, rng: np.random.Generator, cat: Catalog, rooms: list[Room],
                 doors: list[Door]) -> None:
        self.rng, self.cat = rng, cat
        self.p = _Placer(rng, rooms, doors)
        self.objects: list[ObjectInstance] = []

    def _size(self, category: str, scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
              ) -> tuple[float, float, float]:
        spec = self.cat.objects[category]
        return tuple(float(self.rng.uniform(*r)) * s  # type: ignore[return-value]
                     for r, s in zip(spec.size_m, scale, strict=True))

    def put(self, room: Room, category: str, cx: float, cy: float, size: tuple[float, ...],
            axis_x: bool, back: int = -1, margin: float = 0.05, z0: float = 0.0,
            mounted: bool = False) -> ObjectInstance | None:
        """Place one object if its footprint is free; return it."""
        w, d, h = size
        hx, hy = (w / 2, d / 2) if axis_x else (d / 2, w / 2)
        box = (cx - hx, cy - hy, cx + hx, cy + hy)
        if len(self.objects) >= MAX_OBJECTS or not self.p.free(room, box, margin=margin,
                                                                 mounted=mounted):
            return None
        (self.p.mounted if mounted else self.p.footprints).append((category, *box))
        rgb = _colour(self.rng, BASE_RGB.get(category, (0.5, 0.5, 0.5)))
        o = ObjectInstance(len(self.objects) + 1, category, room.name,
                           _parts(category, cx, cy, w, d, h, axis_x, z0, rgb, back),
                           blocks=not mounted or z0 < 1.05)
        self.objects.append(o)
        return o

    def wall_slot(self, room: Room, w: float, d: float, side: int | None = None,
                  along: float | None = None) -> _Slot | None:
        """A random spot against a wall of the room for a ``w`` x ``d`` footprint."""
        x0, y0, x1, y1 = room.rect
        t = WALL_THICKNESS_M + 0.01
        side = int(self.rng.integers(4)) if side is None else side
        axis_x = side < 2
        lo, hi = (x0 + t, x1 - t) if axis_x else (y0 + t, y1 - t)
        if hi - lo < w + 0.05:
            return None
        u = float(self.rng.uniform(lo + w / 2, hi - w / 2)) if along is None else along
        v = (y0 + t + d / 2, y1 - t - d / 2, x0 + t + d / 2, x1 - t - d / 2)[side]
        normal = ((0.0, 1.0), (0.0, -1.0), (1.0, 0.0), (-1.0, 0.0))[side]
        cx, cy = (u, v) if axis_x else (v, u)
        return _Slot(cx, cy, axis_x, normal)

    def against_wall(self, room: Room, category: str, size: tuple[float, float, float] | None
                     = None, tries: int = 30) -> tuple[ObjectInstance, _Slot] | None:
        size = size or self._size(category)
        for _ in range(tries):
            s = self.wall_slot(room, size[0], size[1])
            if s is None:
                continue
            o = self.put(room, category, s.cx, s.cy, size, s.axis_x, s.back)
            if o is not None:
                return o, s
        return None

    def anchored(self, room: Room, category: str, tries: int = 30,
                 size: tuple[float, float, float] | None = None
                 ) -> tuple[ObjectInstance, _Slot, tuple[float, float, float]] | None:
        size = size or self._size(category)
        got = self.against_wall(room, category, size, tries)
        if got is None:
            return None
        o, s = got
        return o, dataclasses.replace(s, depth=size[1]), size

    def pair(self, room: Room, anchor: str, partner: str, gap: float,
             partner_size: tuple[float, float, float] | None = None, tries: int = 40
             ) -> tuple[ObjectInstance, _Slot, tuple[float, float, float]] | None:
        """An anchor against a wall with a partner flush beside it (either side), placed only
        where both fit; else the anchor alone (the partner's spot taken by nothing)."""
        size = self._size(anchor)
        psize = partner_size or self._size(partner)
        for _ in range(tries):
            s = self.wall_slot(room, size[0], size[1])
            if s is None:
                continue
            s = dataclasses.replace(s, depth=size[1])
            hx, hy = (size[0] / 2, size[1] / 2) if s.axis_x else (size[1] / 2, size[0] / 2)
            if not self.p.free(room, (s.cx - hx, s.cy - hy, s.cx + hx, s.cy + hy), margin=0.05):
                continue
            for sgn in ((1, -1) if self.rng.random() < 0.5 else (-1, 1)):
                px, py = s.at(sgn * (size[0] / 2 + gap + psize[0] / 2), (psize[1] - size[1]) / 2)
                qx, qy = (psize[0] / 2, psize[1] / 2) if s.axis_x else (psize[1] / 2,
                                                                        psize[0] / 2)
                if self.p.free(room, (px - qx, py - qy, px + qx, py + qy), margin=0.05):
                    o = self.put(room, anchor, s.cx, s.cy, size, s.axis_x, s.back)
                    if o is None:
                        break
                    self.put(room, partner, px, py, psize, s.axis_x, s.back, margin=0.0)
                    return o, s, size
        got = self.anchored(room, anchor, size=size)
        return got

    # -- the functional groups, per room type --------------------------------------------
    def bathroom(self, room: Room) -> None:
        self.pair(room, "toilet", "sink", gap=0.15)
        wet = "bathtub" if self.rng.random() < 0.55 else "shower"
        if self.against_wall(room, wet) is None and wet == "bathtub":
            self.against_wall(room, "shower")
        self.mounted(room, "towel")

    def bedroom(self, room: Room, main: bool) -> None:
        night = (float(self.rng.uniform(0.4, 0.5)), float(self.rng.uniform(0.35, 0.45)),
                 float(self.rng.uniform(0.5, 0.62)))
        got = self.pair(room, "bed", "table", gap=0.05, partner_size=night)
        if got is not None:
            bed = got[0]
            if self.rng.random() < 0.8:
                self.on_top(bed, "cushion")
        self.against_wall(room, "chest_of_drawers")

    def living(self, room: Room) -> None:
        x0, y0, x1, y1 = room.rect
        for _ in range(20):
            side = int(self.rng.integers(4))
            depth = (y1 - y0) if side < 2 else (x1 - x0)
            gap = float(self.rng.uniform(1.99, 2.23))  # ProcTHOR television-sofa
            if depth < gap + 1.4:
                continue
            tv_size = self._size("tv_monitor")
            s = self.wall_slot(room, tv_size[0], tv_size[1], side)
            if s is None:
                continue
            z0 = float(self.rng.uniform(*self.cat.objects["tv_monitor"].mount_m))
            tv = self.put(room, "tv_monitor", s.cx, s.cy, tv_size, s.axis_x, s.back,
                          mounted=True, z0=z0)
            if tv is None:
                continue
            sofa_size = self._size("sofa")
            sx, sy = s.at(0.0, gap)
            facing_back = -s.back  # the sofa faces the TV: its back away from the wall
            sofa = self.put(room, "sofa", sx, sy, sofa_size, s.axis_x, facing_back)
            if sofa is None:
                continue
            self.on_top(sofa, "cushion")
            ct = (float(self.rng.uniform(0.9, 1.2)), float(self.rng.uniform(0.5, 0.6)), 0.45)
            cx, cy = s.at(0.0, gap - sofa_size[1] / 2 - 0.45 - ct[1] / 2)
            self.put(room, "table", cx, cy, ct, s.axis_x)
            arm = self._size("seating")
            side_sgn = 1 if self.rng.random() < 0.5 else -1
            ax, ay = s.at(side_sgn * (sofa_size[0] / 2 + 0.25 + arm[0] / 2), gap - 0.3)
            self.put(room, "seating", ax, ay, arm, not s.axis_x)
            return
        self.against_wall(room, "sofa")

    def kitchen(self, room: Room) -> None:
        got = self.pair(room, "counter", "sink", gap=0.0)
        if got is None:
            return
        _, s, (w, d, _) = got
        n = int(self.rng.integers(2, 4))
        stool = self._size("stool")
        for k in range(n):
            along = (k - (n - 1) / 2) * min(0.6, w / n)
            cx, cy = s.at(along, d / 2 + 0.3 + stool[1] / 2)
            self.put(room, "stool", cx, cy, stool, s.axis_x, margin=0.02)

    def dining(self, room: Room) -> None:
        x0, y0, x1, y1 = room.rect
        size = self._size("table")
        cx, cy = (x0 + x1) / 2 + self.rng.uniform(-0.3, 0.3), (y0 + y1) / 2 + \
            self.rng.uniform(-0.3, 0.3)
        axis_x = (x1 - x0) >= (y1 - y0)
        table = self.put(room, "table", cx, cy, size, axis_x)
        if table is not None:
            self.objects += _chairs_around(self.p, self.cat, room, table, len(self.objects) + 1)
        self.against_wall(room, "chest_of_drawers")

    def office(self, room: Room) -> None:
        got = self.anchored(room, "table")
        if got is not None:
            _, s, (_, d, _) = got
            chair = self._size("chair")
            cx, cy = s.at(0.0, d / 2 + 0.1 + chair[1] / 2)
            self.put(room, "chair", cx, cy, chair, s.axis_x, -s.back, margin=0.02)
        self.against_wall(room, "cabinet")

    def laundry(self, room: Room) -> None:
        self.pair(room, "washing_machine", "sink", gap=0.05)

    def gym(self, room: Room) -> None:
        self.free_standing(room, "gym_equipment")
        self.free_standing(room, "gym_equipment")

    def lounge(self, room: Room) -> None:
        self.free_standing(room, "seating")
        self.against_wall(room, "sofa")

    # -- single objects -----------------------------------------------------------------
    def mounted(self, room: Room, category: str) -> None:
        spec = self.cat.objects[category]
        for _ in range(20):
            size = self._size(category)
            s = self.wall_slot(room, size[0], size[1])
            if s is None:
                continue
            z0 = float(self.rng.uniform(*spec.mount_m))
            if self.put(room, category, s.cx, s.cy, size, s.axis_x, s.back, mounted=True,
                        z0=z0, margin=0.1):
                return

    def free_standing(self, room: Room, category: str) -> None:
        spec = self.cat.objects[category]
        o = _place(self.p, room, spec, len(self.objects) + 1, self.objects)
        if o is not None and len(self.objects) < MAX_OBJECTS:
            self.objects.append(o)

    def on_top(self, host: ObjectInstance, category: str) -> None:
        spec = self.cat.objects[category]
        (hx0, hy0, _), (hx1, hy1, hz1) = host.bounds
        w, d, h = (float(self.rng.uniform(*r)) * spec.on_top_scale for r in spec.size_m)
        w, d = min(w, hx1 - hx0), min(d, hy1 - hy0)
        cx = float(self.rng.uniform(hx0 + w / 2, max(hx0 + w / 2, hx1 - w / 2)))
        cy = float(self.rng.uniform(hy0 + d / 2, max(hy0 + d / 2, hy1 - d / 2)))
        rgb = _colour(self.rng, BASE_RGB.get(category, (0.5, 0.5, 0.5)))
        if len(self.objects) < MAX_OBJECTS:
            self.objects.append(ObjectInstance(len(self.objects) + 1, category, host.room,
                                               (Part((cx, cy, hz1 + h / 2), (w / 2, d / 2, h / 2),
                                                     rgb),), blocks=False))  # type: ignore[arg-type]

    def clutter(self, room: Room) -> None:
        """Further objects by the catalogue's weights, up to ProcTHOR's per-room cap."""
        caps, probs = zip(*FLOOR_CAP, strict=True)
        cap = int(self.rng.choice(caps, p=np.array(probs) / sum(probs)))
        if room.type == "hallway":
            names = ["picture", "plant", "cabinet", "chest_of_drawers"]
            specs = [self.cat.objects[n] for n in names]
            weights = np.ones(len(specs))
            cap = max(1, round(room.area_m2 / 6))
        else:
            specs = [s for s in self.cat.objects.values() if s.weights[room.type] > 0]
            weights = np.array([s.weights[room.type] for s in specs], float)
        have = [o for o in self.objects if o.room == room.name]
        floor = sum(o.blocks for o in have)
        for _ in range(3 * cap):
            if floor >= cap or len(self.objects) >= MAX_OBJECTS:
                return
            spec: ObjectSpec = specs[int(self.rng.choice(len(specs), p=weights / weights.sum()))]
            same = sum(o.category == spec.category for o in self.objects if o.room == room.name)
            if same >= (1 if spec.category in SINGLE_PER_ROOM else 2):
                continue
            o = _place(self.p, room, spec, len(self.objects) + 1, self.objects)
            if o is not None:
                self.objects.append(o)
                floor += int(o.blocks)


def furnish(rng: np.random.Generator, cat: Catalog, rooms: list[Room], doors: list[Door]
            ) -> list[ObjectInstance]:
    """Functional groups per room, then clutter; object ids 1.. in placement order."""
    f = _Furnisher(rng, cat, rooms, doors)
    groups = {"bathroom": f.bathroom, "living room": f.living, "kitchen": f.kitchen,
              "dining room": f.dining, "office room": f.office, "laundry room": f.laundry,
              "gym": f.gym, "lounge": f.lounge}
    for r in rooms:
        if r.name.endswith("_l"):
            continue  # the second rectangle of an L-shaped room: clutter only
        if r.type == "bedroom":
            f.bedroom(r, main=r.name == "bedroom_1")
        elif r.type in groups:
            groups[r.type](r)
    for r in rooms:
        f.clutter(r)
    return f.objects


def layout_and_furnish(rng: np.random.Generator, cat: Catalog
                       ) -> tuple[list[Room], list[Door], list[ObjectInstance], float, float]:
    """One candidate home: rooms, doorways, objects and the house's size (m)."""
    rooms, doors, w, h = _layout(rng, cat)
    objects = furnish(rng, cat, rooms, doors)
    return rooms, doors, objects, w, h


__all__ = ["HOME_VERSION", "furnish", "layout_and_furnish"]
