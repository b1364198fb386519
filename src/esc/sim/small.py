"""The ``small`` generator profile: the first benchmark's houses (4-9 rooms in two rows).

A house is two rows of rooms, with a hallway between them in most houses; every room gets a
doorway (0.9-1.1 m wide) to the hallway or, without one, to its neighbours along a spanning
tree of the adjacency graph, so every room is reachable. Furniture is drawn per room from the
catalogue; chairs stand at tables and small items on their hosts. The furniture helpers
(:class:`_Placer`, :func:`_place`, :func:`_parts`) are shared with :mod:`esc.sim.home`.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np

from esc.sim.catalog import Catalog, ObjectSpec
from esc.sim.house import (
    DOOR_CLEARANCE_M,
    DOOR_WIDTH_M,
    HALLWAY_WIDTH_M,
    WALL_THICKNESS_M,
    Door,
    ObjectInstance,
    Part,
    Room,
)


# -- layout --------------------------------------------------------------------------------
def room_types(rng: np.random.Generator, cat: Catalog) -> list[str]:
    """4 to 9 room types: always a living room, kitchen, bathroom and bedroom."""
    n = int(rng.integers(4, 10))
    types = ["living room", "kitchen", "bathroom", "bedroom"]
    counts = {t: types.count(t) for t in cat.room_types}
    while len(types) < n:
        pool = [t for t in cat.room_types if counts[t] < cat.rooms[t].count[1]]
        t = str(rng.choice(pool))
        types.append(t)
        counts[t] += 1
    return types


def _jitter(rgb: tuple[float, float, float], rng: np.random.Generator) -> tuple[float, ...]:
    return tuple(float(np.clip(c + rng.uniform(-0.06, 0.06), 0, 1)) for c in rgb)


def layout(rng: np.random.Generator, cat: Catalog, types: list[str]
            ) -> tuple[list[Room], list[Door], float, float]:
    order = list(rng.permutation(len(types)))
    rows: list[list[str]] = [[], []]
    for i in order:  # alternate, so both rows get rooms
        rows[len(rows[0]) > len(rows[1])].append(types[i])
    hallway = bool(rng.random() < 0.7)
    widths = [[rng.uniform(*cat.rooms[t].side_m) for t in row] for row in rows]
    depths = [max(rng.uniform(*cat.rooms[t].side_m) for t in row) for row in rows]
    total = max(sum(w) for w in widths)
    for w in widths:  # stretch each row to the house width
        scale = total / sum(w)
        w[:] = [v * scale for v in w]
    gap = HALLWAY_WIDTH_M if hallway else 0.0
    y_rows = [(0.0, depths[0]), (depths[0] + gap, depths[0] + gap + depths[1])]
    rooms: list[Room] = []
    seen: dict[str, int] = {}
    grid: list[list[Room]] = [[], []]
    for r, row in enumerate(rows):
        x = 0.0
        for t, width in zip(row, widths[r], strict=True):
            seen[t] = seen.get(t, 0) + 1
            spec = cat.rooms[t]
            room = Room(f"{t.replace(' ', '_')}_{seen[t]}", t,
                        (x, y_rows[r][0], x + width, y_rows[r][1]),
                        _jitter(spec.floor_rgb, rng), _jitter(spec.wall_rgb, rng))  # type: ignore[arg-type]
            rooms.append(room)
            grid[r].append(room)
            x += width
    doors: list[Door] = []

    def door_on(a: Room, b: Room, axis: str, at: float, lo: float, hi: float) -> None:
        width = rng.uniform(*DOOR_WIDTH_M)
        lo, hi = lo + 0.3, hi - 0.3 - width
        start = rng.uniform(lo, hi) if hi > lo else (lo + hi) / 2
        doors.append(Door((a.name, b.name), axis, at, start, start + width))

    if hallway:
        hall = Room("hallway_1", "hallway", (0.0, depths[0], total, depths[0] + gap),
                    (0.7, 0.68, 0.62), (0.9, 0.9, 0.88))
        rooms.append(hall)
        for r, row_rooms in enumerate(grid):
            at = depths[0] if r == 0 else depths[0] + gap
            for room in row_rooms:
                door_on(room, hall, "x", at, room.rect[0], room.rect[2])
    else:
        edges = _adjacency(grid)
        tree = _spanning_tree(rng, [r.name for r in rooms], edges)
        for e in edges:
            if e[:2] in tree:
                door_on(*e[2])  # type: ignore[arg-type]
    for row_rooms in grid:  # a few extra doors between side-by-side rooms
        for a, b in itertools.pairwise(row_rooms):
            if rng.random() < 0.25 and not any({a.name, b.name} == set(d.rooms) for d in doors):
                door_on(a, b, "y", a.rect[2], a.rect[1], a.rect[3])
    return rooms, doors, total, y_rows[1][1]


def _adjacency(grid: list[list[Room]]) -> list[tuple[str, str, tuple[object, ...]]]:
    edges: list[tuple[str, str, tuple[object, ...]]] = []
    for row in grid:
        for a, b in itertools.pairwise(row):
            edges.append((a.name, b.name, (a, b, "y", a.rect[2], a.rect[1], a.rect[3])))
    for a in grid[0]:
        for b in grid[1]:
            lo, hi = max(a.rect[0], b.rect[0]), min(a.rect[2], b.rect[2])
            if hi - lo >= 1.8:
                edges.append((a.name, b.name, (a, b, "x", a.rect[3], lo, hi)))
    return edges


def _spanning_tree(rng: np.random.Generator, names: list[str],
                   edges: list[tuple[str, str, tuple[object, ...]]]) -> set[tuple[str, str]]:
    parent = {n: n for n in names}

    def find(n: str) -> str:
        while parent[n] != n:
            n = parent[n]
        return n

    tree: set[tuple[str, str]] = set()
    for i in rng.permutation(len(edges)):
        a, b, _ = edges[i]
        ra, rb = find(a), find(b)
        if ra != rb:
            parent[ra] = rb
            tree.add((a, b))
    return tree


# -- furniture -----------------------------------------------------------------------------
@dataclass
class _Placer:
    rng: np.random.Generator
    house_rooms: list[Room]
    doors: list[Door]
    footprints: list[tuple[str, float, float, float, float]] = field(default_factory=list)
    mounted: list[tuple[str, float, float, float, float]] = field(default_factory=list)

    def keepout(self, room: Room) -> list[tuple[float, float, float, float]]:
        """Rectangles in front of and behind each doorway of the room."""
        out = []
        for d in self.doors:
            if room.name not in d.rooms:
                continue
            lo, hi, c = d.lo - 0.2, d.hi + 0.2, DOOR_CLEARANCE_M
            out.append((lo, d.at - c, hi, d.at + c) if d.axis == "x"
                       else (d.at - c, lo, d.at + c, hi))
        return out

    def free(self, room: Room, box: tuple[float, float, float, float], margin: float = 0.12,
             mounted: bool = False) -> bool:
        x0, y0, x1, y1 = box
        rx0, ry0, rx1, ry1 = room.rect
        t = WALL_THICKNESS_M - 1e-6
        if x0 < rx0 + t or y0 < ry0 + t or x1 > rx1 - t or y1 > ry1 - t:
            return False
        if any(_overlap(box, k) for k in self.keepout(room)):  # nothing hangs in a doorway
            return False
        others = self.mounted if mounted else self.footprints
        return not any(_overlap(box, (a - margin, b - margin, c + margin, d + margin))
                       for _, a, b, c, d in others)


def _overlap(a: tuple[float, ...], b: tuple[float, ...]) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def _colour(rng: np.random.Generator, base: tuple[float, float, float]) -> tuple[float, ...]:
    return tuple(float(np.clip(c + rng.uniform(-0.08, 0.08), 0.02, 0.98)) for c in base)


# Large fixtures a room has at most one of (others: at most two).
SINGLE_PER_ROOM = frozenset({"bed", "sofa", "bathtub", "counter", "fireplace", "toilet",
                             "shower", "washing_machine", "sink", "tv_monitor"})

BASE_RGB: dict[str, tuple[float, float, float]] = {
    "chair": (0.55, 0.35, 0.2), "table": (0.45, 0.3, 0.18), "picture": (0.2, 0.35, 0.6),
    "cabinet": (0.6, 0.5, 0.38), "cushion": (0.75, 0.25, 0.3), "sofa": (0.3, 0.4, 0.55),
    "bed": (0.85, 0.85, 0.8), "chest_of_drawers": (0.5, 0.35, 0.25), "plant": (0.2, 0.55, 0.2),
    "sink": (0.92, 0.92, 0.95), "toilet": (0.96, 0.96, 0.96), "stool": (0.35, 0.3, 0.3),
    "towel": (0.3, 0.6, 0.75), "tv_monitor": (0.08, 0.08, 0.1), "shower": (0.75, 0.85, 0.9),
    "bathtub": (0.95, 0.95, 0.93), "counter": (0.7, 0.68, 0.62), "fireplace": (0.5, 0.25, 0.2),
    "gym_equipment": (0.15, 0.15, 0.18), "seating": (0.6, 0.45, 0.3), "clothes": (0.4, 0.3, 0.6),
    "washing_machine": (0.9, 0.9, 0.92),
}


def _parts(category: str, cx: float, cy: float, w: float, d: float, h: float, axis_x: bool,
           z0: float, rgb: tuple[float, ...], back: int = -1) -> tuple[Part, ...]:
    """Boxes for one object whose footprint is centred at (cx, cy), ``w`` along the wall.

    ``back`` (-1 or +1) says on which side of the depth axis a seat's back rest stands.
    """
    hx, hy = (w / 2, d / 2) if axis_x else (d / 2, w / 2)
    c = tuple(rgb)
    main = Part((cx, cy, z0 + h / 2), (hx, hy, h / 2), c)  # type: ignore[arg-type]
    if category == "table":
        top = Part((cx, cy, h - 0.02), (hx, hy, 0.02), c)  # type: ignore[arg-type]
        legs = tuple(Part((cx + sx * (hx - 0.04), cy + sy * (hy - 0.04), (h - 0.04) / 2),
                          (0.025, 0.025, (h - 0.04) / 2), c)  # type: ignore[arg-type]
                     for sx in (-1, 1) for sy in (-1, 1))
        return (top, *legs)
    if category == "plant":
        pot = Part((cx, cy, 0.15), (min(hx, hy) * 0.6, min(hx, hy) * 0.6, 0.15),
                   (0.55, 0.3, 0.2), "cylinder")
        leaves = Part((cx, cy, 0.3 + (h - 0.3) / 2), (hx, hy, (h - 0.3) / 2), c)  # type: ignore[arg-type]
        return (pot, leaves)
    if category in ("chair", "sofa", "seating", "bed", "toilet"):
        seat_h = {"chair": 0.46, "sofa": 0.45, "seating": 0.45, "bed": h, "toilet": 0.42}[category]
        seat = Part((cx, cy, seat_h / 2), (hx, hy, seat_h / 2), c)  # type: ignore[arg-type]
        if category == "bed":
            return (seat,)
        bd = (hy if axis_x else hx) * 0.25  # back rest: a quarter of the depth
        off = back * ((hy if axis_x else hx) - bd)
        bc = (cx, cy + off) if axis_x else (cx + off, cy)
        bh = (hx, bd) if axis_x else (bd, hy)
        rest = Part((bc[0], bc[1], h / 2), (bh[0], bh[1], h / 2), c)  # type: ignore[arg-type]
        return (seat, rest)
    return (main,)


def _place(p: _Placer, room: Room, spec: ObjectSpec, oid: int, on: list[ObjectInstance],
           ) -> ObjectInstance | None:
    rng = p.rng
    w, d, h = (rng.uniform(*r) for r in spec.size_m)
    rgb = _colour(rng, BASE_RGB.get(spec.category, (0.5, 0.5, 0.5)))
    x0, y0, x1, y1 = room.rect
    t = WALL_THICKNESS_M
    on_top = spec.place == "on_top" or (spec.on and rng.random() < spec.on_top_p)
    if on_top:
        hosts = [o for o in on if o.room == room.name and o.category in spec.on
                 and o.bounds[1][2] < 1.2]
        if hosts:
            k = spec.on_top_scale
            host = hosts[int(rng.integers(len(hosts)))]
            (hx0, hy0, _), (hx1, hy1, hz1) = host.bounds
            w, d, h = min(w * k, hx1 - hx0), min(d * k, hy1 - hy0), h * k
            cx = rng.uniform(hx0 + w / 2, max(hx0 + w / 2, hx1 - w / 2))
            cy = rng.uniform(hy0 + d / 2, max(hy0 + d / 2, hy1 - d / 2))
            return ObjectInstance(oid, spec.category, room.name,
                                  (Part((cx, cy, hz1 + h / 2), (w / 2, d / 2, h / 2),
                                        rgb),), blocks=False)  # type: ignore[arg-type]
        if spec.place == "on_top":
            return None
    for _ in range(40):
        if spec.place in ("wall", "wall_mounted"):
            side = int(rng.integers(4))
            axis_x = side < 2
            span = (x0 + t, x1 - t) if axis_x else (y0 + t, y1 - t)
            if span[1] - span[0] < w + 0.1:
                continue
            u = rng.uniform(span[0] + w / 2, span[1] - w / 2)
            v = (y0 + t + d / 2, y1 - t - d / 2, x0 + t + d / 2, x1 - t - d / 2)[side]
            cx, cy = (u, v) if axis_x else (v, u)
            back = (-1, 1, -1, 1)[side]  # towards the wall
        else:
            back = -1
            axis_x = bool(rng.integers(2))
            hx, hy = (w / 2, d / 2) if axis_x else (d / 2, w / 2)
            if x1 - x0 < 2 * hx + 1.2 or y1 - y0 < 2 * hy + 1.2:
                continue
            cx = rng.uniform(x0 + 0.6 + hx, x1 - 0.6 - hx)
            cy = rng.uniform(y0 + 0.6 + hy, y1 - 0.6 - hy)
        hx, hy = (w / 2, d / 2) if axis_x else (d / 2, w / 2)
        box = (cx - hx, cy - hy, cx + hx, cy + hy)
        mounted = spec.place == "wall_mounted"
        if not p.free(room, box, mounted=mounted):
            continue
        z0 = rng.uniform(*spec.mount_m) if mounted else 0.0
        (p.mounted if mounted else p.footprints).append((spec.category, *box))
        return ObjectInstance(oid, spec.category, room.name,
                              _parts(spec.category, cx, cy, w, d, h, axis_x, z0, rgb, back),
                              blocks=not mounted or z0 < 1.05)
    return None


def furnish(rng: np.random.Generator, cat: Catalog, rooms: list[Room], doors: list[Door]
             ) -> list[ObjectInstance]:
    p = _Placer(rng, rooms, doors)
    objects: list[ObjectInstance] = []
    real = [r for r in rooms if r.type in cat.rooms]
    wanted: list[tuple[Room, ObjectSpec]] = []
    for r in real:  # the categories that define each room type first
        wanted += [(r, s) for s in cat.objects.values() if r.type in s.required]
    for r in real:
        n = max(1, round(r.area_m2 / 4.5))
        names = [s for s in cat.objects.values() if s.weights[r.type] > 0]
        probs = np.array([s.weights[r.type] for s in names], float)
        for i in rng.choice(len(names), size=n, p=probs / probs.sum()):
            wanted.append((r, names[int(i)]))
    wanted.sort(key=lambda rs: rs[1].place == "on_top" or bool(rs[1].on))  # hosts first
    for room, spec in wanted:
        if len(objects) >= 40:
            break
        same = sum(o.room == room.name and o.category == spec.category for o in objects)
        if same >= (1 if spec.category in SINGLE_PER_ROOM else 2):
            continue
        o = _place(p, room, spec, len(objects) + 1, objects)
        if o is not None:
            objects.append(o)
        if spec.category == "table" and room.type in ("dining room", "kitchen") and o:
            objects += _chairs_around(p, cat, room, o, len(objects) + 1)
    return objects[:40]


def _chairs_around(p: _Placer, cat: Catalog, room: Room, table: ObjectInstance, first_id: int
                   ) -> list[ObjectInstance]:
    """2 to 4 chairs around a dining table, facing it."""
    (tx0, ty0, _), (tx1, ty1, _) = table.bounds
    spec = cat.objects["chair"]
    out: list[ObjectInstance] = []
    slots = [((tx0 + tx1) / 2, ty0 - 0.35, True), ((tx0 + tx1) / 2, ty1 + 0.35, True),
             (tx0 - 0.35, (ty0 + ty1) / 2, False), (tx1 + 0.35, (ty0 + ty1) / 2, False)]
    k = int(p.rng.integers(2, 5))
    for cx, cy, axis_x in slots[:k]:
        w, d, h = (p.rng.uniform(*r) for r in spec.size_m)
        hx, hy = (w / 2, d / 2) if axis_x else (d / 2, w / 2)
        box = (cx - hx, cy - hy, cx + hx, cy + hy)
        if not p.free(room, box, margin=0.02):
            continue
        p.footprints.append(("chair", *box))
        rgb = _colour(p.rng, BASE_RGB["chair"])
        out.append(ObjectInstance(first_id + len(out), "chair", room.name,
                                  _parts("chair", cx, cy, w, d, h, axis_x, 0.0, rgb)))
    return out


