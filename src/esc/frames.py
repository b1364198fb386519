"""Coordinate frames of the graph (REP-105, REP-103), without ROS.

The frame tree the simulator publishes, and a robot is expected to have::

    map ──(SLAM / localisation; identity in the simulator)──> odom
    odom ──(odometry, /tf)──> base_link
    base_link ──(camera mount, /tf_static)──> camera_link
    camera_link ──(REP-103 optical rotation, /tf_static)──> camera_color_optical_frame

``base_link``: x forward, y left, z up, on the floor under the robot's centre. ``camera_link``:
the camera body, x along its optical axis, z up. The optical frame: z forward (the optical
axis), x right, y down, metres. Transforms are 4x4 homogeneous matrices ``a_T_b`` that take
points in frame ``b`` to frame ``a``.

>>> mount = CameraMount(height_m=0.88)
>>> t = mount.base_T_optical()
>>> [round(float(v), 6) + 0.0 for v in t[:3, :3] @ [0.0, 0.0, 1.0]]  # optical axis: base +x
[1.0, 0.0, 0.0]
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

MAP_FRAME = "map"
ODOM_FRAME = "odom"
BASE_FRAME = "base_link"
CAMERA_LINK = "camera_link"
OPTICAL_FRAME = "camera_color_optical_frame"

# camera_link → optical frame (REP-103): x_link = z_opt, y_link = -x_opt, z_link = -y_opt.
LINK_R_OPTICAL = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
# The same rotation as a quaternion (x, y, z, w), as tf2 publishers write it.
LINK_Q_OPTICAL = (-0.5, 0.5, -0.5, 0.5)

# tf2's rules for frame ids: no leading slash, no whitespace; we also require a name that
# starts with a letter or underscore, as every ROS name does.
_FRAME_ID = re.compile(r"[A-Za-z_][A-Za-z0-9_/]*\Z")

Matrix = npt.NDArray[np.float64]


class FrameError(ValueError):
    """A frame name or transform that cannot be used, with a one-line reason."""


def check_frame_id(name: str, what: str = "frame") -> str:
    """``name`` when it is a valid tf2 frame id, else :class:`FrameError`.

    >>> check_frame_id("base_link")
    'base_link'
    >>> try:
    ...     check_frame_id("/map", "map_frame")
    ... except FrameError as exc:
    ...     print(str(exc)[:40])
    map_frame '/map' is not a tf2 frame id (
    """
    if not _FRAME_ID.match(name) or name.endswith("/") or "//" in name:
        raise FrameError(f"{what} {name!r} is not a tf2 frame id (letters, digits, _ and /, "
                         "no leading slash)")
    return name


@dataclass(frozen=True)
class CameraMount:
    """Where the camera sits on the robot, in ``base_link``.

    :param height_m: height of the optical centre above the floor.
    :param forward_m: offset of the optical centre along the robot's forward axis.
    :param pitch_deg: downward tilt of the optical axis (positive looks down).
    """

    height_m: float = 0.88
    forward_m: float = 0.0
    pitch_deg: float = 0.0

    def base_T_link(self) -> Matrix:
        """``base_link ← camera_link``: the mount (translation, then the tilt about y)."""
        p = math.radians(self.pitch_deg)
        cp, sp = math.cos(p), math.sin(p)
        t = np.eye(4)
        t[:3, :3] = [[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]]
        t[:3, 3] = (self.forward_m, 0.0, self.height_m)
        return t

    def base_T_optical(self) -> Matrix:
        """``base_link ← camera_color_optical_frame``."""
        link_t_opt = np.eye(4)
        link_t_opt[:3, :3] = LINK_R_OPTICAL
        return self.base_T_link() @ link_t_opt


def planar_T(x: float, y: float, yaw: float) -> Matrix:
    """A planar pose ``(x, y, yaw)`` (m, rad) as a 4x4 transform (z = 0)."""
    c, s = math.cos(yaw), math.sin(yaw)
    t = np.eye(4)
    t[:2, :2] = [[c, -s], [s, c]]
    t[:2, 3] = (x, y)
    return t


def pose2d(t: Matrix) -> tuple[float, float, float]:
    """``(x, y, yaw)`` of a transform: its translation and its heading (the x axis projected
    on the floor)."""
    return float(t[0, 3]), float(t[1, 3]), math.atan2(float(t[1, 0]), float(t[0, 0]))


def quaternion_matrix(x: float, y: float, z: float, w: float) -> npt.NDArray[np.float64]:
    """The 3x3 rotation of a quaternion; it must be finite and of norm 1 (±1e-3).

    :raises FrameError: otherwise.
    """
    vals = (x, y, z, w)
    if not all(math.isfinite(v) and abs(v) <= 2.0 for v in vals):
        raise FrameError("quaternion is not finite")
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if abs(n - 1.0) > 1e-3:
        raise FrameError(f"quaternion norm {n:.4f} is not 1")
    x, y, z, w = (v / n for v in vals)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def matrix_quaternion(r: npt.NDArray[np.float64]) -> tuple[float, float, float, float]:
    """The quaternion ``(x, y, z, w)`` (w >= 0) of a 3x3 rotation matrix."""
    m = np.asarray(r, dtype=np.float64)
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > 0:
        s = 2.0 * math.sqrt(tr + 1.0)
        q = ((m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, s / 4)
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = (s / 4, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s)
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = ((m[0, 1] + m[1, 0]) / s, s / 4, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s)
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = ((m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, s / 4, (m[1, 0] - m[0, 1]) / s)
    if q[3] < 0:
        q = tuple(-v for v in q)  # type: ignore[assignment]
    return float(q[0]), float(q[1]), float(q[2]), float(q[3])
