"""Top-down pictures of a house: rooms, walls, furniture, episode starts and goals."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import cv2
import numpy as np
import numpy.typing as npt

from esc.sim.house import House

PX_PER_M = 50


def draw_house(house: House, starts: Sequence[tuple[float, float, float]] = (),
               goals: Sequence[str] = (), title: str = "") -> npt.NDArray[np.uint8]:
    """An RGB picture (x to the right, y up) of the house.

    :param starts: episode start poses ``(x, y, yaw)`` to mark with arrows.
    :param goals: categories whose instances get a red outline.
    """
    w, h = house.size_m
    m = 0.5
    W, H = int((w + 2 * m) * PX_PER_M), int((h + 2 * m) * PX_PER_M) + 30  # noqa: N806
    img = np.full((H, W, 3), 255, np.uint8)

    def px(x: float, y: float) -> tuple[int, int]:
        return int((x + m) * PX_PER_M), int(H - 30 - (y + m) * PX_PER_M)

    for r in house.rooms:
        x0, y0, x1, y1 = r.rect
        cv2.rectangle(img, px(x0, y1), px(x1, y0), [int(255 * c) for c in r.floor_rgb], -1)
    for wb in house.walls:
        (cx, cy, _), (hx, hy, _) = wb.center, wb.half
        cv2.rectangle(img, px(cx - hx, cy + hy), px(cx + hx, cy - hy), (40, 40, 40), -1)
    for o in house.objects:
        (x0, y0, _), (x1, y1, _) = o.bounds
        rgb = [int(255 * c) for c in o.parts[-1].rgb]
        cv2.rectangle(img, px(x0, y1), px(x1, y0), rgb, -1)
        edge = (220, 0, 0) if o.category in goals else (20, 20, 20)
        cv2.rectangle(img, px(x0, y1), px(x1, y0), edge, 2 if o.category in goals else 1)
        cx, cy = px((x0 + x1) / 2, (y0 + y1) / 2)
        cv2.putText(img, o.category[:10], (cx - 20, cy + 4), cv2.FONT_HERSHEY_PLAIN, 0.8,
                    (0, 0, 0), 1)
    for r in house.rooms:
        x0, _, x1, y1 = r.rect
        cv2.putText(img, r.name, px(x0 + 0.15, y1 - 0.35), cv2.FONT_HERSHEY_SIMPLEX, 0.45,
                    (30, 30, 120), 1)
    for x, y, yaw in starts:
        a = px(x, y)
        b = px(x + 0.5 * np.cos(yaw), y + 0.5 * np.sin(yaw))
        cv2.circle(img, a, 6, (0, 150, 0), -1)
        cv2.arrowedLine(img, a, b, (0, 110, 0), 2, tipLength=0.35)
    text = title or f"house seed {house.seed}: {len(house.rooms)} rooms, " \
                    f"{len(house.objects)} objects, {w:.1f} x {h:.1f} m"
    cv2.putText(img, text, (8, H - 10), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 1)
    return img


def save(img: npt.NDArray[np.uint8], path: Path) -> None:
    """Write an RGB picture as PNG."""
    path.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(path), cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
