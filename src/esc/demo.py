"""The demo's report: what a recorded run did, printed and drawn from its bag (ROS-free).

The picture (``demo.png``, about 1280x776 px) has a title bar (goal and, when the launcher's
summary carries them, the episode's metrics), a large map panel on the left (the last
``/esc/map``, the robot's path, the chosen frontiers and the semantic map's objects, with a
legend and a scale bar) and, stacked on the right, the first and the last camera frame and the
last depth frame.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import numpy.typing as npt

from esc import decode
from esc.bag import BagReader
from esc.bag.types import ensure_type
from esc.gridcells import GridGeometry

Image = npt.NDArray[np.uint8]
Colour = tuple[int, int, int]  # RGB (the picture is built in RGB and written as BGR)
Rect = tuple[int, int, int, int]  # x0, y0, x1, y1 in pixels, end exclusive

# Layout, pixels.
MARGIN_PX = 12
GAP_PX = 16
TITLE_H_PX = 40
MAP_PX = 720
SIDE_W_PX = 520
SLOT_GAP_PX = 6
SLOT_H_PX = (MAP_PX - 2 * SLOT_GAP_PX) // 3
CAPTION_PAD_PX = 12
WIDTH_PX = MARGIN_PX + MAP_PX + GAP_PX + SIDE_W_PX + MARGIN_PX

# Map panel.
MAP_PAD_PX = 10
MAP_MARGIN_M = 0.5  # world margin around the known map and the path
FREE_GREY = 250
OCCUPIED_GREY = 40
UNKNOWN_GREY = 170
MAX_FRONTIERS = 20
SAME_FRONTIER_M = 0.01  # a re-sent choice (same goal) is not a new frontier
FRONTIER_R_PX = 7
OBJECT_R_PX = 4
GOAL_OBJECT_R_PX = 7
ENDPOINT_R_PX = 7
HEADING_M = 0.4  # length of the end pose's heading tick
SCALE_BAR_CHOICES_M = (1.0, 2.0, 5.0, 10.0, 0.5, 0.2, 0.1)
SCALE_BAR_PX = (20, 160)  # a scale bar's acceptable length range
LEGEND_W_PX = 210
LEGEND_ROW_PX = 20
LABEL_PAD_PX = 3

# Fonts (cv2 Hershey simplex scale factors, thickness in pixels).
FONT = cv2.FONT_HERSHEY_SIMPLEX
TITLE_SCALE = 0.65
CAPTION_SCALE = 0.6
TEXT_SCALE = 0.5
LABEL_SCALE = 0.5
GOAL_LABEL_SCALE = 0.55
SMALL_SCALE = 0.45

# Colours (RGB).
WHITE: Colour = (255, 255, 255)
BLACK: Colour = (0, 0, 0)
BACKGROUND: Colour = (235, 235, 235)
TITLE_BG: Colour = (40, 44, 52)
PATH_COLOUR: Colour = (20, 70, 220)
START_COLOUR: Colour = (0, 170, 0)
END_COLOUR: Colour = (220, 30, 30)
FRONTIER_COLOUR: Colour = (255, 120, 0)
GOAL_COLOUR: Colour = (230, 0, 230)
YES_COLOUR: Colour = (90, 220, 90)
NO_COLOUR: Colour = (255, 90, 90)
OBJECT_PALETTE: tuple[Colour, ...] = (
    (140, 86, 75), (120, 80, 180), (150, 150, 0), (0, 150, 170), (0, 120, 90),
    (190, 120, 0), (70, 70, 140), (170, 60, 90), (90, 110, 40), (40, 100, 140))

TOPICS = ("/camera/color/image_raw", "/camera/depth/image_raw", "/odom", "/esc/map",
          "/esc/semantic_map", "/esc/detections/objects", "/esc/frontier")


@dataclass
class _Frame:
    """One recorded image message and when it arrived (seconds from the bag's start)."""

    msg: Any
    t_s: float


@dataclass
class _Run:
    """What the report needs from a bag."""

    start_ns: int = 0
    poses: list[tuple[float, float, float]] = field(default_factory=list)  # x m, y m, yaw rad
    frontiers: list[tuple[float, float]] = field(default_factory=list)  # chosen, in order, m
    detected: dict[str, int] = field(default_factory=dict)
    last_map: Any = None
    last_semantic: Any = None
    first_rgb: _Frame | None = None
    last_rgb: _Frame | None = None
    last_depth: _Frame | None = None


# --- reading the bag -------------------------------------------------------------------------


def _add_pose(run: _Run, msg: Any, stamps: set[int]) -> None:
    """Append an odometry pose unless it is a re-sent observation (lockstep), not a step, or
    a broken one (:func:`esc.decode.odometry_to_pose2d`'s checks, as the nodes apply them)."""
    stamp = decode.time_to_ns(msg.header.stamp)
    if stamp in stamps:
        return
    try:
        pose = decode.odometry_to_pose2d(msg)
    except decode.ConversionError:
        return
    stamps.add(stamp)
    run.poses.append(pose)


def _add_frontier(run: _Run, msg: Any) -> None:
    """Append a chosen frontier unless it repeats the previous choice."""
    xy = (float(msg.pose.position.x), float(msg.pose.position.y))
    if not run.frontiers or math.dist(run.frontiers[-1], xy) > SAME_FRONTIER_M:
        run.frontiers.append(xy)


def _add_detections(run: _Run, msg: Any) -> None:
    """Count the detections of one ``/esc/detections/objects`` message per label (each
    one's best hypothesis, as mapping_node reads them)."""
    for d in decode.detections_from_msg(msg):
        run.detected[d.label] = run.detected.get(d.label, 0) + 1


def _add(run: _Run, topic: str, msg: Any, t_s: float, stamps: set[int]) -> None:
    """File one deserialised message into ``run``."""
    if topic == "/odom":
        _add_pose(run, msg, stamps)
    elif topic == "/esc/frontier":
        _add_frontier(run, msg)
    elif topic == "/esc/map":
        run.last_map = msg
    elif topic == "/esc/semantic_map":
        run.last_semantic = msg
    elif topic == "/esc/detections/objects":
        _add_detections(run, msg)
    elif topic == "/camera/color/image_raw":
        run.last_rgb = _Frame(msg, t_s)
        run.first_rgb = run.first_rgb or run.last_rgb
    else:
        run.last_depth = _Frame(msg, t_s)


# --- images ----------------------------------------------------------------------------------


def _depth_metres(msg: Any) -> npt.NDArray[np.float32]:
    """A ``32FC1`` depth image in metres, invalid pixels 0."""
    depth = decode.image_to_array(msg, expected=("32FC1",))
    return np.asarray(np.nan_to_num(depth, nan=0.0, posinf=0.0, neginf=0.0), np.float32)


def _viridis(values: npt.NDArray[np.uint8]) -> Image:
    """Map 0..255 values to RGB viridis colours."""
    bgr = cv2.applyColorMap(values, cv2.COLORMAP_VIRIDIS)
    return np.asarray(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), dtype=np.uint8)


def _image(msg: Any) -> tuple[Image, float] | None:
    """An ``rgb8`` or ``32FC1`` image as RGB, with the depth range shown (m; 0 for colour);
    None for another encoding or a broken image."""
    try:
        if msg.encoding == "rgb8":
            rgb: Image = decode.image_to_array(msg, expected=("rgb8",))
            return rgb, 0.0
        if msg.encoding == "32FC1":
            d = _depth_metres(msg)
            top_m = max(float(d.max()), 1e-6)
            return _viridis((255 * np.clip(d / top_m, 0, 1)).astype(np.uint8)), top_m
    except decode.ConversionError:
        return None
    return None


def _fit(img: Image, w: int, h: int) -> Image:
    """``img`` scaled (aspect kept) to fit a ``w`` x ``h`` box."""
    scale = min(w / img.shape[1], h / img.shape[0])
    size = (max(1, round(img.shape[1] * scale)), max(1, round(img.shape[0] * scale)))
    return np.ascontiguousarray(cv2.resize(img, size, interpolation=cv2.INTER_AREA),
                                dtype=np.uint8)


def _text(img: Image, text: str, org: tuple[int, int], scale: float, colour: Colour,
          thickness: int = 1) -> int:
    """Write anti-aliased text with its baseline's left end at ``org``; return its width."""
    cv2.putText(img, text, org, FONT, scale, colour, thickness, cv2.LINE_AA)
    return int(cv2.getTextSize(text, FONT, scale, thickness)[0][0])


def _colour_bar(img: Image, x: int, y: int, h: int, top_m: float) -> None:
    """A vertical viridis bar (``top_m`` at the top, 0 m at the bottom) with its two ends."""
    ramp = np.linspace(255, 0, h).astype(np.uint8).reshape(h, 1)
    img[y: y + h, x: x + 16] = _viridis(np.repeat(ramp, 16, axis=1))
    cv2.rectangle(img, (x, y), (x + 15, y + h - 1), BLACK, 1)
    _text(img, f"{top_m:.1f} m", (x + 22, y + 12), SMALL_SCALE, BLACK)
    _text(img, "0 m", (x + 22, y + h - 2), SMALL_SCALE, BLACK)


def _slot(frame: _Frame | None, title: str) -> Image:
    """One right-column slot: the image on the left, its title and time on the right."""
    slot = np.full((SLOT_H_PX, SIDE_W_PX, 3), WHITE, np.uint8)
    decoded = _image(frame.msg) if frame is not None else None
    x = CAPTION_PAD_PX
    if frame is not None and decoded is not None:
        img = _fit(decoded[0], SIDE_W_PX - 180, SLOT_H_PX)
        slot[: img.shape[0], : img.shape[1]] = img
        x += img.shape[1]
        _text(slot, f"t = {frame.t_s:.1f} s", (x, 56), TEXT_SCALE, BLACK)
        if decoded[1] > 0:
            _colour_bar(slot, x, 80, SLOT_H_PX - 100, decoded[1])
    else:
        _text(slot, "(not recorded)", (x, 56), TEXT_SCALE, BLACK)
    _text(slot, title, (x, 28), CAPTION_SCALE, BLACK, 2)
    return slot


# --- world to map-panel pixels ---------------------------------------------------------------


@dataclass(frozen=True)
class _View:
    """World (x right, y up, m) to panel pixels (u right, v down), aspect kept, centred."""

    x0: float
    y0: float
    px_per_m: float
    u0: float
    v0: float

    @classmethod
    def fit(cls, lo: npt.NDArray[np.float64], hi: npt.NDArray[np.float64]) -> _View:
        """The view that fits the world box ``lo``..``hi`` into the panel."""
        span = np.maximum(hi - lo, 1e-6)
        px_per_m = (MAP_PX - 2 * MAP_PAD_PX) / float(span.max())
        u0 = (MAP_PX - span[0] * px_per_m) / 2
        v0 = (MAP_PX + span[1] * px_per_m) / 2
        return cls(float(lo[0]), float(lo[1]), px_per_m, float(u0), float(v0))

    def px(self, x: float, y: float) -> tuple[int, int]:
        """The pixel of world point ``(x, y)``."""
        return (round(self.u0 + (x - self.x0) * self.px_per_m),
                round(self.v0 - (y - self.y0) * self.px_per_m))

    def world(self, u: npt.NDArray[np.float64], v: npt.NDArray[np.float64]
              ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """The world points at pixel centres ``(u, v)``."""
        return (self.x0 + (u + 0.5 - self.u0) / self.px_per_m,
                self.y0 + (self.v0 - v - 0.5) / self.px_per_m)


def _grid(grid_msg: Any) -> npt.NDArray[np.int8]:
    """An OccupancyGrid's cells, row 0 at the origin's y."""
    return decode.msg_to_grid(grid_msg)


def _bounds(run: _Run) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """The world box of the known map and the path, with a margin."""
    points = [np.array(p[:2]) for p in run.poses]
    if run.last_map is not None:
        info = run.last_map.info
        res, o = float(info.resolution), info.origin.position
        known = np.argwhere(_grid(run.last_map) >= 0)
        if known.size:
            points.append(np.array([o.x + known[:, 1].min() * res, o.y + known[:, 0].min() * res]))
            points.append(np.array([o.x + (known[:, 1].max() + 1) * res,
                                    o.y + (known[:, 0].max() + 1) * res]))
    if not points:
        points = [np.zeros(2)]
    xy = np.stack(points)
    return xy.min(axis=0) - MAP_MARGIN_M, xy.max(axis=0) + MAP_MARGIN_M


def _paint_grid(img: Image, view: _View, grid_msg: Any) -> None:
    """Paint every panel pixel from the map cell under it (nearest cell: no gaps)."""
    info = grid_msg.info
    res, o = float(info.resolution), info.origin.position
    grid = _grid(grid_msg)
    vv, uu = np.mgrid[0:MAP_PX, 0:MAP_PX].astype(np.float64)
    xs, ys = view.world(uu, vv)
    geometry = GridGeometry((o.x, o.y), res, grid.shape[:2])
    ii, jj = geometry.cells(xs, ys)
    ok = geometry.contains(ii, jj)
    cell = np.full((MAP_PX, MAP_PX), -1, np.int8)
    cell[ok] = grid[ii[ok], jj[ok]]
    img[cell == 0] = FREE_GREY
    img[cell == 100] = OCCUPIED_GREY


# --- labels that do not overlap --------------------------------------------------------------


def _overlaps(a: Rect, b: Rect) -> bool:
    """Whether two rectangles share a pixel."""
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def _label(img: Image, text: str, at: tuple[int, int], occupied: list[Rect], colour: Colour,
           scale: float = LABEL_SCALE, thickness: int = 1, offset_px: int = 6) -> bool:
    """Write ``text`` on a light box next to ``at`` (right, left, above, below or diagonally
    off it) where it overlaps no rectangle in ``occupied`` and stays in the panel; record its box.

    :return: whether it was written (False: no free place, skipped).
    """
    (tw, th), base = cv2.getTextSize(text, FONT, scale, thickness)
    h, w = img.shape[:2]
    bw, bh = tw + 2 * LABEL_PAD_PX, th + base + 2 * LABEL_PAD_PX
    u, v = at
    diag = round(offset_px * 0.7)
    for x0, y0 in ((u + offset_px, v - bh // 2), (u - offset_px - bw, v - bh // 2),
                   (u - bw // 2, v - offset_px - bh), (u - bw // 2, v + offset_px),
                   (u + diag, v - diag - bh), (u - diag - bw, v - diag - bh),
                   (u + diag, v + diag), (u - diag - bw, v + diag)):
        box = (x0, y0, x0 + bw, y0 + bh)
        if x0 < 0 or y0 < 0 or box[2] > w or box[3] > h:
            continue
        if any(_overlaps(box, r) for r in occupied):
            continue
        roi = img[y0: box[3], x0: box[2]]
        roi[:] = (0.25 * roi + 0.75 * np.array(WHITE)).astype(np.uint8)
        _text(img, text, (x0 + LABEL_PAD_PX, box[3] - LABEL_PAD_PX - base), scale, colour,
              thickness)
        occupied.append(box)
        return True
    return False


# --- map panel layers ------------------------------------------------------------------------


def _draw_path(img: Image, view: _View, poses: list[tuple[float, float, float]]) -> None:
    """The path as a polyline with a green start and a red end (with its heading)."""
    if not poses:
        return
    pts = np.array([view.px(x, y) for x, y, _ in poses], np.int32)
    cv2.polylines(img, [pts], False, PATH_COLOUR, 2, cv2.LINE_AA)
    x, y, yaw = poses[-1]
    tip = view.px(x + HEADING_M * math.cos(yaw), y + HEADING_M * math.sin(yaw))
    cv2.line(img, tuple(pts[-1]), tip, END_COLOUR, 2, cv2.LINE_AA)
    for centre, colour in ((pts[0], START_COLOUR), (pts[-1], END_COLOUR)):
        cv2.circle(img, tuple(centre), ENDPOINT_R_PX, colour, -1, cv2.LINE_AA)
        cv2.circle(img, tuple(centre), ENDPOINT_R_PX, WHITE, 1, cv2.LINE_AA)


def _draw_frontiers(img: Image, view: _View, frontiers: list[tuple[float, float]],
                    occupied: list[Rect]) -> list[tuple[int, tuple[int, int]]]:
    """The last chosen frontiers as hollow circles (their boxes marked occupied).

    :return: each drawn frontier's number (order chosen, from 1) and pixel, for its label.
    """
    first = max(0, len(frontiers) - MAX_FRONTIERS)
    drawn = [(n, view.px(x, y)) for n, (x, y) in enumerate(frontiers[first:], start=first + 1)]
    for _, c in drawn:
        cv2.circle(img, c, FRONTIER_R_PX, FRONTIER_COLOUR, 2, cv2.LINE_AA)
        occupied.append(_square(c, FRONTIER_R_PX))
    return drawn


def _square(c: tuple[int, int], r: int) -> Rect:
    """The box of a circle of radius ``r`` px around ``c``."""
    return c[0] - r, c[1] - r, c[0] + r + 1, c[1] + r + 1


def _label_colours(objects: Iterable[Any]) -> dict[str, Colour]:
    """A palette colour per label (sorted labels, so the same run draws the same colours)."""
    labels = sorted({str(o.label) for o in objects})
    return {lab: OBJECT_PALETTE[i % len(OBJECT_PALETTE)] for i, lab in enumerate(labels)}


def _draw_objects(img: Image, view: _View, objects: list[Any], goal: str,
                  occupied: list[Rect]) -> list[Any]:
    """A dot per object (boxes marked occupied), goal objects larger and magenta.

    :return: the objects ranked for labelling: goal objects first, then by score.
    """
    colours = _label_colours(objects)
    ranked = sorted(objects, key=lambda o: (o.label != goal, -float(o.score)))
    for obj in reversed(ranked):  # best last, so on top
        r = GOAL_OBJECT_R_PX if obj.label == goal else OBJECT_R_PX
        c = view.px(float(obj.position.x), float(obj.position.y))
        cv2.circle(img, c, r, GOAL_COLOUR if obj.label == goal else colours[obj.label], -1,
                   cv2.LINE_AA)
        occupied.append(_square(c, r))
    return ranked


def _label_objects(img: Image, view: _View, ranked: list[Any], goal: str,
                   occupied: list[Rect]) -> None:
    """Label each label's best-scoring instance where the text fits (goal objects bold)."""
    colours = _label_colours(ranked)
    written: set[str] = set()
    for obj in ranked:
        if obj.label in written:
            continue
        written.add(obj.label)
        is_goal = obj.label == goal
        _label(img, f"{obj.label} {float(obj.score):.2f}",
               view.px(float(obj.position.x), float(obj.position.y)), occupied,
               GOAL_COLOUR if is_goal else colours[obj.label],
               GOAL_LABEL_SCALE if is_goal else LABEL_SCALE, 2 if is_goal else 1,
               (GOAL_OBJECT_R_PX if is_goal else OBJECT_R_PX) + 3)


def _scale_bar_m(px_per_m: float) -> float:
    """The scale bar's length: 1 m unless that is too short or too long to read."""
    for metres in SCALE_BAR_CHOICES_M:
        if SCALE_BAR_PX[0] <= metres * px_per_m <= SCALE_BAR_PX[1]:
            return metres
    return 1.0


def _legend_rows(img: Image, x: int, y: int) -> int:
    """Draw the legend's symbol rows from ``(x, y)``; return the y below them."""
    mid = LEGEND_ROW_PX // 2
    rows: list[tuple[str, Any]] = [
        ("path", lambda c: cv2.line(img, (c[0] - 9, c[1]), (c[0] + 9, c[1]), PATH_COLOUR, 2,
                                    cv2.LINE_AA)),
        ("start / end", lambda c: (
            cv2.circle(img, (c[0] - 5, c[1]), 5, START_COLOUR, -1, cv2.LINE_AA),
            cv2.circle(img, (c[0] + 7, c[1]), 5, END_COLOUR, -1, cv2.LINE_AA))),
        ("chosen frontier (n-th)", lambda c: cv2.circle(img, c, 6, FRONTIER_COLOUR, 2,
                                                        cv2.LINE_AA)),
        ("object (1 label/class)", lambda c: cv2.circle(img, c, OBJECT_R_PX,
                                                        OBJECT_PALETTE[0], -1, cv2.LINE_AA)),
        ("goal object", lambda c: cv2.circle(img, c, GOAL_OBJECT_R_PX, GOAL_COLOUR, -1,
                                             cv2.LINE_AA)),
    ]
    for text, symbol in rows:
        symbol((x + 12, y + mid))
        _text(img, text, (x + 30, y + mid + 5), SMALL_SCALE, BLACK)
        y += LEGEND_ROW_PX
    for i, (grey, name) in enumerate(((FREE_GREY, "free"), (OCCUPIED_GREY, "occ."),
                                      (UNKNOWN_GREY, "unknown"))):
        u = x + 4 + 58 * i
        cv2.rectangle(img, (u, y + 4), (u + 12, y + 16), (grey,) * 3, -1)
        cv2.rectangle(img, (u, y + 4), (u + 12, y + 16), BLACK, 1)
        _text(img, name, (u + 16, y + 15), SMALL_SCALE, BLACK)
    return y + LEGEND_ROW_PX


def _legend_corner(img: Image, w: int, h: int) -> tuple[int, int]:
    """The panel corner whose ``w`` x ``h`` box covers the fewest known or drawn pixels."""
    inset = 6
    corners = [(inset, inset), (MAP_PX - w - inset, inset), (inset, MAP_PX - h - inset),
               (MAP_PX - w - inset, MAP_PX - h - inset)]
    unknown = np.all(img == UNKNOWN_GREY, axis=2)
    return min(corners, key=lambda c: int((~unknown[c[1]: c[1] + h, c[0]: c[0] + w]).sum()))


def _draw_legend(img: Image, view: _View, occupied: list[Rect]) -> None:
    """A legend box (symbols, map greys and a scale bar) in the emptiest corner."""
    h = 28 + 6 * LEGEND_ROW_PX + 34
    x, y = _legend_corner(img, LEGEND_W_PX, h)
    roi = img[y: y + h, x: x + LEGEND_W_PX]
    roi[:] = (0.15 * roi + 0.85 * np.array(WHITE)).astype(np.uint8)
    cv2.rectangle(img, (x, y), (x + LEGEND_W_PX - 1, y + h - 1), BLACK, 1)
    _text(img, "map (x right, y up)", (x + 8, y + 20), TEXT_SCALE, BLACK, 1)
    yb = _legend_rows(img, x + 4, y + 28) + 14
    metres = _scale_bar_m(view.px_per_m)
    length = round(metres * view.px_per_m)
    cv2.line(img, (x + 10, yb), (x + 10 + length, yb), BLACK, 3)
    for u in (x + 10, x + 10 + length):
        cv2.line(img, (u, yb - 5), (u, yb + 5), BLACK, 2)
    _text(img, f"{metres:g} m", (x + 18 + length, yb + 5), SMALL_SCALE, BLACK)
    occupied.append((x, y, x + LEGEND_W_PX, y + h))


def _map_panel(run: _Run, goal: str) -> Image:
    """The last map with the path, the chosen frontiers, the objects and a legend."""
    img = np.full((MAP_PX, MAP_PX, 3), UNKNOWN_GREY, np.uint8)
    view = _View.fit(*_bounds(run))
    if run.last_map is not None:
        _paint_grid(img, view, run.last_map)
    occupied: list[Rect] = []
    _draw_legend(img, view, occupied)
    _draw_path(img, view, run.poses)
    objects = list(run.last_semantic.objects) if run.last_semantic is not None else []
    frontiers = _draw_frontiers(img, view, run.frontiers, occupied)
    ranked = _draw_objects(img, view, objects, goal, occupied)
    for n, c in frontiers:  # the numbers first: small, and the order matters
        _label(img, str(n), c, occupied, FRONTIER_COLOUR, SMALL_SCALE, 1, FRONTIER_R_PX + 2)
    _label_objects(img, view, ranked, goal, occupied)
    return img


# --- title bar and the whole picture ---------------------------------------------------------


def _yes_no(value: Any) -> str:
    """``yes`` / ``no`` for a truth value."""
    return "yes" if value else "no"


def _num(value: Any, fmt: str) -> str:
    """``value`` formatted with ``fmt`` or ``?`` where it is missing or not a number."""
    try:
        return format(float(value), fmt)
    except (TypeError, ValueError):
        return "?"


def _title_parts(summary: dict[str, Any]) -> list[tuple[str, Colour]]:
    """The title bar's text pieces and their colours."""
    ep = summary.get("episode")
    goal = summary.get("goal") or (ep or {}).get("goal") or "?"
    parts: list[tuple[str, Colour]] = [(f"goal: {goal}", WHITE)]
    if not isinstance(ep, dict):
        return [*parts, (f"   stopped by: {summary.get('stopped_by')}", WHITE)]
    return [*parts, (f"   episode {ep.get('episode_id', '?')}   success: ", WHITE),
            (_yes_no(ep.get("success")), YES_COLOUR if ep.get("success") else NO_COLOUR),
            (f"   SPL {_num(ep.get('spl'), '.3f')}   steps {_num(ep.get('steps'), '.0f')}"
             f"   path {_num(ep.get('path_length_m'), '.2f')} m   end: {ep.get('reason', '?')}",
             WHITE)]


def _title_bar(summary: dict[str, Any]) -> Image:
    """The title bar: one line, shrunk to the picture's width where it is too long."""
    bar = np.full((TITLE_H_PX, WIDTH_PX, 3), TITLE_BG, np.uint8)
    parts = _title_parts(summary)
    full = cv2.getTextSize("".join(t for t, _ in parts), FONT, TITLE_SCALE, 2)[0][0]
    scale = TITLE_SCALE * min(1.0, (WIDTH_PX - 2 * MARGIN_PX) / max(1, full))
    x = MARGIN_PX
    for text, colour in parts:
        x += _text(bar, text, (x, TITLE_H_PX // 2 + 8), scale, colour, 2)
    return bar


def _picture(run: _Run, summary: dict[str, Any]) -> Image:
    """The whole picture, RGB."""
    height = TITLE_H_PX + MARGIN_PX + MAP_PX + MARGIN_PX
    canvas = np.full((height, WIDTH_PX, 3), BACKGROUND, np.uint8)
    canvas[:TITLE_H_PX] = _title_bar(summary)
    top = TITLE_H_PX + MARGIN_PX
    goal = str(summary.get("goal") or (summary.get("episode") or {}).get("goal") or "")
    canvas[top: top + MAP_PX, MARGIN_PX: MARGIN_PX + MAP_PX] = _map_panel(run, goal)
    x = MARGIN_PX + MAP_PX + GAP_PX
    for i, (frame, title) in enumerate(((run.first_rgb, "first frame"),
                                        (run.last_rgb, "last frame"),
                                        (run.last_depth, "last depth"))):
        y = top + i * (SLOT_H_PX + SLOT_GAP_PX)
        canvas[y: y + SLOT_H_PX, x: x + SIDE_W_PX] = _slot(frame, title)
    return canvas


# --- the report ------------------------------------------------------------------------------


def _episode_line(ep: dict[str, Any]) -> str:
    """The printed one-line episode summary."""
    return (f"episode:  {ep.get('episode_id', '?')} success={_yes_no(ep.get('success'))} "
            f"SPL={_num(ep.get('spl'), '.3f')} steps={_num(ep.get('steps'), '.0f')} "
            f"path={_num(ep.get('path_length_m'), '.2f')} m d0={_num(ep.get('d0_m'), '.2f')} m "
            f"({ep.get('reason', '?')})")


def _print(result: dict[str, Any], info: Any) -> None:
    """Print the report's text."""
    print("\n=== esc demo result ===")
    print(f"goal:            {result['goal']}")
    if result.get("episode") is not None:
        print(_episode_line(result["episode"]))
    print(f"stopped by:      {result['stopped_by']}; node exits: "
          + ", ".join(f"{k}={v}" for k, v in result["node_exit_codes"].items()))
    print(f"steps:           {result['steps']}, path {result['path_length_m']:.2f} m, "
          f"turned {result['turned_deg']:.0f} deg, {result['frontiers_chosen']} frontiers chosen")
    print("detections:      " + (", ".join(f"{k} x{v}" for k, v in result["detections"].items())
                                 or "none"))
    print("semantic map:    " + (", ".join(result["mapped_objects"]) or "no objects"))
    print(f"bag:             {result['bag']} ({info.messages} messages, "
          f"{info.size_bytes / 2**20:.1f} MiB)")
    for name, n in sorted(result["topic_counts"].items()):
        print(f"  {name:<28} {n}")
    print("last status per node:")
    for node, s in sorted(result["status"].items()):
        level = {0: "OK", 1: "WARN", 2: "ERROR"}.get(s["level"], "?")
        print(f"  {node:<18} {level:<5} [{s['phase']}] {s['message']}")
    print(f"picture:         {result['picture']}")


def report(bag: Path, out: Path, summary: dict[str, Any]) -> dict[str, Any]:
    """Print what the run did and write ``out/demo.png``.

    :param bag: the run's bag folder.
    :param out: output folder.
    :param summary: what ``esc launch`` returned (node exit codes, last status lines) and,
        optionally, ``episode``: the episode's metrics (``episode_id, goal, success, spl,
        softspl, steps, path_length_m, d0_m, distance_to_goal_m, reason``).
    :return: the printed figures as a dict (for ``--json``).
    """
    run = _Run()
    stamps: set[int] = set()
    with BagReader(bag) as reader:
        store = reader.typestore()  # the definitions it was recorded with
        info = reader.info()
        run.start_ns = info.start_ns
        wanted = [t for t in TOPICS if t in reader.topics]
        for t in wanted:  # vision_msgs and any other installed package's types
            ensure_type(store, reader.topics[t])
        for m in reader.messages(wanted):
            msg: Any = store.deserialize_cdr(m.data, m.msgtype)
            _add(run, m.topic, msg, (m.timestamp_ns - run.start_ns) / 1e9, stamps)
    poses = run.poses
    path_m = float(sum(math.dist(a[:2], b[:2]) for a, b in itertools.pairwise(poses)))
    turned = float(sum(abs(math.remainder(b[2] - a[2], math.tau))
                       for a, b in itertools.pairwise(poses)))
    picture = out / "demo.png"
    cv2.imwrite(str(picture), cv2.cvtColor(_picture(run, summary), cv2.COLOR_RGB2BGR))
    episode = summary.get("episode")
    result = {
        "goal": summary.get("goal"),
        "stopped_by": summary.get("stopped_by"),
        "node_exit_codes": summary.get("nodes", {}),
        "steps": max(0, len(poses) - 1),
        "path_length_m": round(path_m, 3),
        "turned_deg": round(math.degrees(turned), 1),
        "frontiers_chosen": len(run.frontiers),
        "messages": info.messages,
        "detections": dict(sorted(run.detected.items())),
        "mapped_objects": sorted({o.label for o in run.last_semantic.objects}
                                 if run.last_semantic is not None else []),
        "topic_counts": {t.name: t.count for t in info.topics},
        "bag": str(bag),
        "picture": str(picture),
        "status": summary.get("status", {}),
        "episode": dict(episode) if isinstance(episode, dict) else None,
    }
    _print(result, info)
    return result
