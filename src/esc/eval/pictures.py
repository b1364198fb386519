"""Top-down pictures of episodes: the house, the path, the chosen frontiers and the outcome."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import cv2
import numpy as np
import numpy.typing as npt

from esc.eval.summary import Record
from esc.sim.house import House
from esc.sim.topdown import PX_PER_M, draw_house, save

# draw_house's layout (src/esc/sim/topdown.py): a 0.5 m margin round the house and a 30 px
# caption band under it; x to the right, y up.
_TOPDOWN_MARGIN_M = 0.5
_TOPDOWN_CAPTION_PX = 30
_FONT = cv2.FONT_HERSHEY_SIMPLEX


def topdown_transform(house: House) -> Callable[[float, float], tuple[int, int]]:
    """World ``(x, y)`` (m) to pixel ``(column, row)`` of :func:`esc.sim.topdown.draw_house`'s
    picture of ``house`` (the same margin, scale and caption band as its own mapping)."""
    _, h = house.size_m
    m = _TOPDOWN_MARGIN_M
    height = int((h + 2 * m) * PX_PER_M) + _TOPDOWN_CAPTION_PX

    def px(x: float, y: float) -> tuple[int, int]:
        return (int((x + m) * PX_PER_M),
                int(height - _TOPDOWN_CAPTION_PX - (y + m) * PX_PER_M))

    return px


def _outcome(record: Record) -> str:
    if record.get("success"):
        return "success"
    return f"failure: {record.get('failure', 'unknown')}"


def render_episode(record: Record, house: House) -> npt.NDArray[np.uint8]:
    """The picture of :func:`episode_picture` as an RGB image."""
    goal = str(record.get("goal", ""))
    traj = [tuple(float(v) for v in p) for p in record.get("trajectory") or ()]
    starts = [(traj[0][0], traj[0][1], traj[0][2] if len(traj[0]) > 2 else 0.0)] \
        if traj else []
    img = draw_house(house, starts=starts, goals=[goal], title=" ")
    px = topdown_transform(house)

    for o in house.instances_of(goal):  # goal instances: a magenta ring and a label
        (ox0, oy0, _), (ox1, oy1, _) = o.bounds
        c = px((ox0 + ox1) / 2, (oy0 + oy1) / 2)
        r = int(max(ox1 - ox0, oy1 - oy0) / 2 * PX_PER_M) + 8
        cv2.circle(img, c, r, (220, 0, 200), 2, cv2.LINE_AA)
        for colour, thick in (((255, 255, 255), 3), ((200, 0, 180), 1)):
            cv2.putText(img, "GOAL", (c[0] - 16, c[1] - r - 4), _FONT, 0.4, colour, thick,
                        cv2.LINE_AA)
    if len(traj) >= 2:
        pts = np.array([px(p[0], p[1]) for p in traj], np.int32).reshape(-1, 1, 2)
        cv2.polylines(img, [pts], False, (0, 90, 255), 2, cv2.LINE_AA)
    if traj:
        end = px(traj[-1][0], traj[-1][1])
        colour = (0, 170, 0) if record.get("success") else (230, 0, 0)
        cv2.rectangle(img, (end[0] - 6, end[1] - 6), (end[0] + 6, end[1] + 6), colour, -1)
        cv2.rectangle(img, (end[0] - 6, end[1] - 6), (end[0] + 6, end[1] + 6), (0, 0, 0), 1)
    for i, f in enumerate(record.get("chosen_frontiers") or (), start=1):
        c = px(float(f["x"]), float(f["y"]))
        cv2.circle(img, c, 9, (255, 150, 0), -1, cv2.LINE_AA)
        cv2.circle(img, c, 9, (0, 0, 0), 1, cv2.LINE_AA)
        (tw, _), _ = cv2.getTextSize(str(i), _FONT, 0.4, 1)
        cv2.putText(img, str(i), (c[0] - tw // 2, c[1] + 4), _FONT, 0.4, (0, 0, 0), 1,
                    cv2.LINE_AA)
        loss = f.get("loss")
        if loss is not None:
            for colour, thick in (((255, 255, 255), 3), ((120, 60, 0), 1)):  # with a halo
                cv2.putText(img, f"{float(loss):.2f}", (c[0] + 11, c[1] + 4), _FONT, 0.38,
                            colour, thick, cv2.LINE_AA)
    target = record.get("goal_target_xy")
    if target is not None:
        c = px(float(target[0]), float(target[1]))
        cv2.drawMarker(img, c, (200, 0, 200), cv2.MARKER_TILTED_CROSS, 16, 3)

    spl = record.get("spl")
    spl_text = f"SPL {float(spl):.3f}" if spl is not None else "SPL -"
    header = [f"{record.get('method', '?')} | episode {record.get('episode_id', '?')}",
              f"goal: {goal} | {_outcome(record)} | {spl_text}",
              "blue: trajectory, green dot: start, square: end, orange n: frontier n (loss), "
              "magenta x: believed goal"]
    scales = (0.55, 0.55, 0.38)
    widths = [cv2.getTextSize(t, _FONT, s, 1)[0][0] for t, s in zip(header, scales, strict=True)]
    band_h = 72
    width = max(img.shape[1], max(widths) + 16)
    band = np.full((band_h, width, 3), 255, np.uint8)
    for k, (t, s) in enumerate(zip(header, scales, strict=True)):
        cv2.putText(band, t, (8, 20 + 22 * k), _FONT, s, (0, 0, 0), 1, cv2.LINE_AA)
    body = np.full((img.shape[0], width, 3), 255, np.uint8)
    body[:, :img.shape[1]] = img
    return np.vstack([band, body[: img.shape[0] - _TOPDOWN_CAPTION_PX + 4]])


def episode_picture(record: Record, house: House, path: str | Path) -> Path:
    """Write a top-down PNG of one episode: the house (:func:`esc.sim.topdown.draw_house`), the
    trajectory with start and end markers, the chosen frontiers numbered in order with their
    loss, the goal instances, the believed goal position, and a header with the method,
    episode id, goal, outcome (success or the failure type) and SPL."""
    p = Path(path)
    save(render_episode(record, house), p)
    return p


