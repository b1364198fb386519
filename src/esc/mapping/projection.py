"""Depth back-projection into the map frame.

Frames: camera optical frame (z forward, x right, y down, metres; REP-103 ``*_optical_frame``);
``map`` (x, y on the floor, z up, metres, the floor at z = 0). ``map_T_camera`` is the 4x4
homogeneous transform taking optical-frame points to ``map``.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from esc.camera import CameraIntrinsics
from esc.frames import CameraMount, planar_T


def map_T_camera(x: float, y: float, yaw: float, camera_height_m: float,
                 pitch: float = 0.0, forward_m: float = 0.0) -> npt.NDArray[np.float64]:
    """Pose of a forward-looking camera on a planar robot at ``(x, y, yaw)`` (m, rad).

    The fallback when no TF arrives: the mount comes from parameters (:class:`CameraMount`).

    :param camera_height_m: height of the optical centre above the floor.
    :param pitch: downward tilt of the camera, radians (positive looks down).
    :param forward_m: offset of the optical centre along the robot's forward axis.
    :return: 4x4 ``map_T_camera``.

    >>> T = map_T_camera(1.0, 2.0, 0.0, 0.88)
    >>> T[:3, :3] @ [0.0, 0.0, 1.0]  # the optical axis points along map +x
    array([1., 0., 0.])
    """
    mount = CameraMount(camera_height_m, forward_m, math.degrees(pitch))
    return planar_T(x, y, yaw) @ mount.base_T_optical()


def back_project(depth_m: npt.NDArray[np.floating], k: CameraIntrinsics,
                 map_T_camera: npt.NDArray[np.float64], max_depth_m: float,
                 stride: int = 1, window: tuple[int, int, int, int] | None = None
                 ) -> npt.NDArray[np.float32]:
    """Points of the valid depth pixels in the ``map`` frame.

    Valid: finite, > 0 and below ``max_depth_m`` (a reading at the range limit means "nothing
    within range", not a surface). Explicit multiply-adds rather than an (N, 3) @ (3, 3)
    product: many times faster on this project's machines (FEASIBILITY.md).

    :param depth_m: (H, W) z-depth along the optical axis, metres.
    :param stride: use every ``stride``-th pixel in both directions.
    :param window: only the pixels of ``(u0, u1, v0, v1)`` (columns u0..u1-1, rows v0..v1-1;
        with ``stride`` 1): the same points, in the same order, as masking every other pixel
        out, from the same arithmetic.
    :return: (N, 3) float32 points, metres.
    :raises ValueError: when the image does not match the intrinsics.
    """
    if depth_m.shape != (k.height, k.width):
        raise ValueError(f"depth is {depth_m.shape[1]}x{depth_m.shape[0]}, camera_info says "
                         f"{k.width}x{k.height}")
    vs = np.arange(0, k.height, stride, dtype=np.float32)
    us = np.arange(0, k.width, stride, dtype=np.float32)
    if window is not None:
        if stride != 1:
            raise ValueError("window needs stride 1")
        u0, u1, v0, v1 = window
        d = depth_m[v0:v1, u0:u1].astype(np.float32, copy=False)
    else:
        u0 = v0 = 0
        d = depth_m[::stride, ::stride].astype(np.float32, copy=False)
    valid = np.isfinite(d) & (d > 0.0) & (d < max_depth_m - 1e-3)
    z = d[valid]
    vi, ui = np.nonzero(valid)
    if window is not None:
        vi, ui = vi + v0, ui + u0
    xo = (us[ui] - np.float32(k.cx)) * (z / np.float32(k.fx))
    yo = (vs[vi] - np.float32(k.cy)) * (z / np.float32(k.fy))
    r = map_T_camera[:3, :3].astype(np.float32)
    t = map_T_camera[:3, 3].astype(np.float32)
    out = np.empty((z.size, 3), np.float32)
    for row in range(3):
        out[:, row] = r[row, 0] * xo + r[row, 1] * yo + r[row, 2] * z + t[row]
    return out


def depth_cells(depth_m: npt.NDArray[np.floating], k: CameraIntrinsics,
                map_T_camera: npt.NDArray[np.float64], max_depth_m: float, floor_band_m: float,
                robot_top_m: float, resolution_m: float, origin: tuple[float, float],
                cells: tuple[int, int], stride: int = 1, sight_top_m: float = 0.0
                ) -> tuple[npt.NDArray[np.int32], npt.NDArray[np.int32],
                           npt.NDArray[np.int32], int]:
    """The grid cells of a depth frame's points, by class, without building the points.

    A pixel's ray in ``map`` is separable, ``R @ [rx(u), ry(v), 1]`` = ``a(u) + b(v)``, so
    each map coordinate of every pixel is ``depth * (a[u] + b[v]) + t``: three whole-image
    operations, no gather. Points are classified as :meth:`NavigationMap.integrate` does
    (floor below ``floor_band_m``; obstacle up to ``robot_top_m``). Sight points: those higher
    than the camera itself and at most ``sight_top_m`` (0: none are kept), on structure that
    hides what lies behind it from the camera (walls, tall furniture; see
    :attr:`NavigationMap.sight_hits`).

    :return: flat cell indices (``i * cols + j``) of the floor points, of the obstacle points
        and of the sight points that fall on the grid, and how many valid points fell on it.
    :raises ValueError: when the image does not match the intrinsics.
    """
    if depth_m.shape != (k.height, k.width):
        raise ValueError(f"depth is {depth_m.shape[1]}x{depth_m.shape[0]}, camera_info says "
                         f"{k.width}x{k.height}")
    d = depth_m[::stride, ::stride].astype(np.float32, copy=False)
    rows, cols = cells
    rx = (np.arange(0, k.width, stride, dtype=np.float32) - np.float32(k.cx)) / np.float32(k.fx)
    ry = (np.arange(0, k.height, stride, dtype=np.float32) - np.float32(k.cy)) / np.float32(k.fy)
    r = map_T_camera[:3, :3].astype(np.float32)
    t = map_T_camera[:3, 3].astype(np.float32)
    inv = np.float32(1.0 / resolution_m)
    # Column and row parts of each coordinate, scaled to cells (x, y) or kept in metres (z).
    ax = (r[0, 0] * rx + r[0, 2]) * inv
    bx = (r[0, 1] * ry) * inv
    ay = (r[1, 0] * rx + r[1, 2]) * inv
    by = (r[1, 1] * ry) * inv
    az = r[2, 0] * rx + r[2, 2]
    bz = r[2, 1] * ry
    # NaN and inf depths cast to meaningless indices; the mask below drops those pixels.
    with np.errstate(invalid="ignore"):
        j = np.floor(d * (ax[None, :] + bx[:, None])
                     + np.float32((t[0] - origin[0]) * inv)).astype(np.int32)
        i = np.floor(d * (ay[None, :] + by[:, None])
                     + np.float32((t[1] - origin[1]) * inv)).astype(np.int32)
        z = d * (az[None, :] + bz[:, None]) + t[2]
    # Valid (finite, > 0, below the range limit: NaN fails every comparison) and on the grid
    # (unsigned: a negative index wraps above the bound).
    ok = (d > 0.0) & (d < np.float32(max_depth_m - 1e-3)) & \
        (i.view(np.uint32) < rows) & (j.view(np.uint32) < cols)
    flat = i * np.int32(cols) + j
    floor = z < np.float32(floor_band_m)
    obstacle = ~floor & (z <= np.float32(robot_top_m))
    if sight_top_m > t[2]:
        sight = flat[ok & (z > t[2]) & (z <= np.float32(sight_top_m))]
    else:
        sight = np.zeros(0, np.int32)
    return flat[ok & floor], flat[ok & obstacle], sight, int(np.count_nonzero(ok))


def visible_free_rays(depth_m: npt.NDArray[np.floating], k: CameraIntrinsics,
                      map_T_camera: npt.NDArray[np.float64], max_depth_m: float,
                      floor_band_m: float, robot_top_m: float, resolution_m: float
                      ) -> npt.NDArray[np.float32]:
    """Floor points along each image column's ray, up to the first obstacle it sees.

    The floor closer than ``h / tan(vfov / 2)`` (1.4 m for the paper's camera) is below the
    image, so floor points alone leave a blind ring around the robot. Along each column's
    horizontal ray, everything before the nearest obstacle point (or, with none, the farthest
    floor point) of that column is visible free floor: these samples mark it, spaced half a
    cell apart, at z = 0. Vectorised over columns and samples.

    :return: (N, 3) float32 map-frame points on the floor.
    """
    # Every stride-th column: neighbouring rays at most one cell apart at the range limit.
    stride = max(1, int(resolution_m * k.fx / max_depth_m))
    d = depth_m[:, ::stride].astype(np.float32, copy=False)
    valid = np.isfinite(d) & (d > 0.0) & (d < max_depth_m - 1e-3)
    z = np.where(valid, d, np.nan)
    us = np.arange(0, k.width, stride, dtype=np.float32)
    vs = np.arange(k.height, dtype=np.float32)[:, None]
    xo = (us[None, :] - np.float32(k.cx)) * (z / np.float32(k.fx))
    yo = (vs - np.float32(k.cy)) * (z / np.float32(k.fy))
    r = map_T_camera[:3, :3].astype(np.float32)
    t = map_T_camera[:3, 3].astype(np.float32)
    px = r[0, 0] * xo + r[0, 1] * yo + r[0, 2] * z
    py = r[1, 0] * xo + r[1, 1] * yo + r[1, 2] * z
    pz = r[2, 0] * xo + r[2, 1] * yo + r[2, 2] * z + t[2]
    horiz = np.hypot(px, py)
    with np.errstate(invalid="ignore"):
        floor = valid & (pz < floor_band_m)
        obstacle = valid & (pz >= floor_band_m) & (pz <= robot_top_m)
    reach = np.where(floor, horiz, 0.0).max(axis=0)
    block = np.where(obstacle, horiz, np.inf).min(axis=0)
    reach = np.where(np.isfinite(block), block - resolution_m, reach).astype(np.float32)
    n = us.size
    dirs = r @ np.stack([(us - k.cx) / k.fx, np.zeros(n, np.float32), np.ones(n, np.float32)])
    dxy = dirs[:2] / np.maximum(np.hypot(dirs[0], dirs[1]), 1e-9)
    step = resolution_m / 2
    steps = np.arange(0.0, float(max(reach.max(), 0.0)) + step, step, dtype=np.float32)
    keep = steps[None, :] < reach[:, None]
    ci, si = np.nonzero(keep)
    ts = steps[si]
    out = np.zeros((ts.size, 3), np.float32)
    out[:, 0] = t[0] + dxy[0, ci] * ts
    out[:, 1] = t[1] + dxy[1, ci] * ts
    return out
