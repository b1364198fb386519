"""The bar chart of a summary: SR, SPL and SoftSPL per row with their CIs (``methods.png``)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import numpy.typing as npt

from esc.eval.summary import METRIC_LABELS, METRICS

_BAR_BGR = {"sr": (180, 119, 31), "spl": (14, 127, 255), "softspl": (44, 160, 44)}
_FONT = cv2.FONT_HERSHEY_SIMPLEX


def _text(img: npt.NDArray[np.uint8], s: str, org: tuple[int, int], scale: float = 0.45,
          colour: tuple[int, int, int] = (0, 0, 0), thickness: int = 1,
          anchor: str = "left") -> None:
    """Put text with its baseline at ``org``; ``anchor`` ``center``/``right`` shift it."""
    (w, _), _ = cv2.getTextSize(s, _FONT, scale, thickness)
    x = org[0] - (w // 2 if anchor == "center" else w if anchor == "right" else 0)
    cv2.putText(img, s, (x, org[1]), _FONT, scale, colour, thickness, cv2.LINE_AA)


def render_bar_chart(summary: Mapping[str, Any], size: tuple[int, int] = (900, 500)
                     ) -> npt.NDArray[np.uint8]:
    """The chart of :func:`bar_chart` as a BGR image of ``size`` (width, height)."""
    width, height = size
    img = np.full((height, width, 3), 255, np.uint8)
    order: list[str] = list(summary.get("order", []))
    methods: Mapping[str, Any] = summary.get("methods", {})
    left, right, top, bottom = 75, 130, 45, 70
    x0, x1, y0, y1 = left, width - right, top, height - bottom  # plot area; y0 is the top

    def ypx(v: float) -> int:
        return round(y1 - max(0.0, min(1.0, v)) * (y1 - y0))

    _text(img, "SR, SPL and SoftSPL per method (bars: mean; whiskers: 95% bootstrap CI)",
          (width // 2, 28), 0.55, anchor="center")
    for t in range(0, 101, 20):
        y = ypx(t / 100)
        cv2.line(img, (x0, y), (x1, y), (225, 225, 225) if t else (0, 0, 0), 1)
        _text(img, str(t), (x0 - 8, y + 5), 0.45, anchor="right")
    cv2.line(img, (x0, y0), (x0, y1), (0, 0, 0), 1)
    label = "percent of episodes / score (%)"
    (lw, lh), _ = cv2.getTextSize(label, _FONT, 0.5, 1)
    strip = np.full((lh + 10, lw + 4, 3), 255, np.uint8)
    cv2.putText(strip, label, (2, lh + 3), _FONT, 0.5, (0, 0, 0), 1, cv2.LINE_AA)
    turned = np.ascontiguousarray(np.rot90(strip))  # reads bottom to top
    sy = max(0, (y0 + y1) // 2 - turned.shape[0] // 2)
    sh = min(turned.shape[0], height - sy)
    img[sy:sy + sh, 8:8 + turned.shape[1]] = turned[:sh]
    _text(img, "method", ((x0 + x1) // 2, height - 12), 0.5, anchor="center")

    if order:
        group = (x1 - x0) / len(order)
        bar = max(4, int(group * 0.8 / len(METRICS)))
        for gi, m in enumerate(order):
            s = methods[m]
            gx = x0 + group * gi + (group - bar * len(METRICS)) / 2
            for k, key in enumerate(METRICS):
                v = s.get(key)
                if v is None:
                    continue
                bx = int(gx + k * bar)
                cv2.rectangle(img, (bx + 1, ypx(v)), (bx + bar - 1, y1), _BAR_BGR[key], -1)
                lo, hi = s.get(f"{key}_ci", [None, None])
                top_y = ypx(v)
                if lo is not None and hi is not None:
                    cx = bx + bar // 2
                    cv2.line(img, (cx, ypx(lo)), (cx, ypx(hi)), (0, 0, 0), 1)
                    for yy in (ypx(lo), ypx(hi)):
                        cv2.line(img, (cx - bar // 4, yy), (cx + bar // 4, yy), (0, 0, 0), 1)
                    top_y = min(top_y, ypx(hi))
                if bar >= 22:
                    _text(img, f"{100 * v:.1f}", (bx + bar // 2, top_y - 4), 0.35,
                          anchor="center")
            cx = int(x0 + group * (gi + 0.5))
            _text(img, m, (cx, y1 + 20), 0.45, anchor="center")
            _text(img, f"n={s['episodes']}", (cx, y1 + 38), 0.4, (90, 90, 90), anchor="center")
    else:
        _text(img, "no episodes", ((x0 + x1) // 2, (y0 + y1) // 2), 0.6, anchor="center")

    lx, ly = x1 + 18, y0 + 10
    cv2.rectangle(img, (lx - 8, ly - 8), (width - 10, ly + 24 * len(METRICS) + 2),
                  (120, 120, 120), 1)
    for k, key in enumerate(METRICS):
        yy = ly + 24 * k
        cv2.rectangle(img, (lx, yy), (lx + 16, yy + 14), _BAR_BGR[key], -1)
        _text(img, METRIC_LABELS[key], (lx + 24, yy + 12), 0.5)
    return img


def bar_chart(summary: Mapping[str, Any], path: str | Path,
              size: tuple[int, int] = (900, 500)) -> Path:
    """Write a PNG bar chart of SR, SPL and SoftSPL per method, with CI whiskers."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(p), render_bar_chart(summary, size)):
        raise OSError(f"could not write {p}")
    return p


