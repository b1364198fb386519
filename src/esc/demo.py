"""The demo's report: what a recorded run did, printed and drawn from its bag (ROS-free)."""

from __future__ import annotations

import itertools
import math
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import numpy.typing as npt

from esc.bag import BagReader
from esc.bag.types import typestore

PANEL_H = 240


def _image(msg: Any) -> npt.NDArray[np.uint8] | None:
    h, w = int(msg.height), int(msg.width)
    data = np.frombuffer(bytes(msg.data), dtype=np.uint8)
    if msg.encoding == "rgb8":
        rgb: npt.NDArray[np.uint8] = data.reshape(h, msg.step)[:, : w * 3].reshape(h, w, 3)
        return rgb
    if msg.encoding == "32FC1":
        depth = data.reshape(h, msg.step)[:, : w * 4].copy().view(np.float32).reshape(h, w)
        d = np.nan_to_num(depth, nan=0.0, posinf=0.0)
        scaled = (255 * np.clip(d / max(float(d.max()), 1e-6), 0, 1)).astype(np.uint8)
        colour = cv2.cvtColor(cv2.applyColorMap(scaled, cv2.COLORMAP_VIRIDIS), cv2.COLOR_BGR2RGB)
        return np.asarray(colour, dtype=np.uint8)
    return None


def _fit(img: npt.NDArray[np.uint8], title: str) -> npt.NDArray[np.uint8]:
    h, w = img.shape[:2]
    size = (max(1, int(w * PANEL_H / h)), PANEL_H)
    out: npt.NDArray[np.uint8] = np.ascontiguousarray(
        cv2.resize(img, size, interpolation=cv2.INTER_AREA), dtype=np.uint8)
    cv2.putText(out, title, (8, 22), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (255, 255, 255), 2)
    return out


def _trajectory(poses: list[tuple[float, float, float]], grid_msg: Any = None,
                semantic_msg: Any = None) -> npt.NDArray[np.uint8]:
    """The last navigation map (free light, occupied dark, unknown grey) with the path and
    the semantic map's object instances."""
    size = PANEL_H
    img = np.full((size, size, 3), 255, np.uint8)
    if not poses:
        return img
    xy = np.array([(p[0], p[1]) for p in poses])
    lo, hi = xy.min(axis=0) - 1.0, xy.max(axis=0) + 1.0
    grid = None
    if grid_msg is not None:
        res = float(grid_msg.info.resolution)
        ox, oy = grid_msg.info.origin.position.x, grid_msg.info.origin.position.y
        grid = np.asarray(grid_msg.data, np.int8).reshape(grid_msg.info.height,
                                                          grid_msg.info.width)
        known = np.argwhere(grid >= 0)
        if known.size:
            lo = np.minimum(lo, [ox + known[:, 1].min() * res, oy + known[:, 0].min() * res])
            hi = np.maximum(hi, [ox + (known[:, 1].max() + 1) * res,
                                 oy + (known[:, 0].max() + 1) * res])
    scale = (size - 20) / max(float((hi - lo).max()), 1e-6)

    def px(x: float, y: float) -> tuple[int, int]:
        return int(10 + (x - lo[0]) * scale), int(size - 10 - (y - lo[1]) * scale)

    if grid is not None:
        # Paint every panel pixel from the cell under it (nearest cell: no gaps).
        vv, uu = np.mgrid[0:size, 0:size]
        xs = lo[0] + (uu - 10) / scale
        ys = lo[1] + (size - 10 - vv) / scale
        jj = np.floor((xs - ox) / res).astype(int)
        ii = np.floor((ys - oy) / res).astype(int)
        ok = (ii >= 0) & (ii < grid.shape[0]) & (jj >= 0) & (jj < grid.shape[1])
        cell = np.full((size, size), -1, np.int8)
        cell[ok] = grid[ii[ok], jj[ok]]
        img[:] = 170
        img[cell == 0] = 250
        img[cell == 100] = 40
    pts = np.array([px(x, y) for x, y in xy], np.int32)
    cv2.polylines(img, [pts], False, (30, 90, 200), 2)
    for obj in (semantic_msg.objects if semantic_msg is not None else []):
        c = px(float(obj.position.x), float(obj.position.y))
        if not (0 <= c[0] < size and 0 <= c[1] < size):
            continue
        cv2.circle(img, c, 4, (220, 120, 0), -1)
        cv2.putText(img, f"{obj.label} {obj.score:.2f}", (c[0] + 5, c[1] - 3),
                    cv2.FONT_HERSHEY_SIMPLEX, 0.35, (140, 70, 0), 1)
    for i, (x, y, yaw) in enumerate(poses[:: max(1, len(poses) // 12)]):
        a = px(x, y)
        b = px(x + 0.3 * math.cos(yaw), y + 0.3 * math.sin(yaw))
        cv2.arrowedLine(img, a, b, (200, 60, 30) if i else (0, 150, 0), 1, tipLength=0.4)
    cv2.putText(img, "map, path, objects (x right, y up)", (8, 22), cv2.FONT_HERSHEY_SIMPLEX, 0.5,
                (0, 0, 0), 1)
    return img


def report(bag: Path, out: Path, summary: dict[str, Any]) -> dict[str, Any]:
    """Print what the run did and write ``out/demo.png``.

    :param bag: the run's bag folder.
    :param out: output folder.
    :param summary: what ``esc launch`` returned (node exit codes, last status lines).
    :return: the printed figures as a dict (for ``--json``).
    """
    store = typestore()
    last_map: Any = None
    last_semantic: Any = None
    detected: dict[str, int] = {}
    first_rgb: Any = None
    last_rgb: Any = None
    last_depth: Any = None
    poses: list[tuple[float, float, float]] = []
    stamps: set[int] = set()
    with BagReader(bag) as reader:
        info = reader.info()
        wanted = ["/camera/color/image_raw", "/camera/depth/image_raw", "/odom", "/esc/map",
                  "/esc/semantic_map", "/esc/detections/objects"]
        for m in reader.messages([t for t in wanted if t in reader.topics]):
            msg: Any = store.deserialize_cdr(m.data, m.msgtype)
            if m.topic == "/odom":
                stamp = int(msg.header.stamp.sec) * 10**9 + int(msg.header.stamp.nanosec)
                if stamp in stamps:
                    continue  # a re-sent observation (lockstep), not a step
                stamps.add(stamp)
                p, q = msg.pose.pose.position, msg.pose.pose.orientation
                yaw = math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y**2 + q.z**2))
                poses.append((p.x, p.y, yaw))
            elif m.topic == "/esc/map":
                last_map = msg
            elif m.topic == "/esc/semantic_map":
                last_semantic = msg
            elif m.topic == "/esc/detections/objects":
                for d in msg.detections:
                    label = d.results[0].hypothesis.class_id if d.results else ""
                    detected[label] = detected.get(label, 0) + 1
            elif m.topic == "/camera/color/image_raw":
                last_rgb = msg
                first_rgb = first_rgb or msg
            else:
                last_depth = msg
    path_m = float(sum(math.dist(a[:2], b[:2]) for a, b in itertools.pairwise(poses)))
    turned = float(sum(abs(math.remainder(b[2] - a[2], math.tau))
                       for a, b in itertools.pairwise(poses)))
    panels = []
    for msg, title in ((first_rgb, "first frame"), (last_rgb, "last frame"),
                       (last_depth, "last depth (m)")):
        img = _image(msg) if msg is not None else None
        if img is not None:
            panels.append(_fit(img, title))
    panels.append(_trajectory(poses, last_map, last_semantic))
    picture = out / "demo.png"
    cv2.imwrite(str(picture), cv2.cvtColor(np.hstack(panels), cv2.COLOR_RGB2BGR))

    counts = {t.name: t.count for t in info.topics}
    result = {
        "goal": summary.get("goal"),
        "stopped_by": summary.get("stopped_by"),
        "node_exit_codes": summary.get("nodes", {}),
        "steps": max(0, len(poses) - 1),
        "path_length_m": round(path_m, 3),
        "turned_deg": round(math.degrees(turned), 1),
        "messages": info.messages,
        "detections": dict(sorted(detected.items())),
        "mapped_objects": sorted({o.label for o in last_semantic.objects}
                                 if last_semantic is not None else []),
        "topic_counts": counts,
        "bag": str(bag),
        "picture": str(picture),
        "status": summary.get("status", {}),
    }
    print("\n=== esc demo result ===")
    print(f"goal:            {result['goal']}")
    print(f"stopped by:      {result['stopped_by']}; node exits: "
          + ", ".join(f"{k}={v}" for k, v in result["node_exit_codes"].items()))
    print(f"steps:           {result['steps']}, path {path_m:.2f} m, "
          f"turned {result['turned_deg']:.0f} deg")
    print("detections:      " + (", ".join(f"{k} x{v}" for k, v in result["detections"].items())
                                 or "none"))
    print("semantic map:    " + (", ".join(result["mapped_objects"]) or "no objects"))
    print(f"bag:             {bag} ({info.messages} messages, "
          f"{info.size_bytes / 2**20:.1f} MiB)")
    for name, n in sorted(counts.items()):
        print(f"  {name:<28} {n}")
    print("last status per node:")
    for node, s in sorted(result["status"].items()):
        level = {0: "OK", 1: "WARN", 2: "ERROR"}.get(s["level"], "?")
        print(f"  {node:<18} {level:<5} [{s['phase']}] {s['message']}")
    print(f"picture:         {picture}")
    return result
