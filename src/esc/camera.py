"""Pinhole camera model shared by the simulator, the mapper and the detectors.

Pixel convention (as ROS ``sensor_msgs/CameraInfo``): ``u`` to the right, ``v`` down, the centre
of the top-left pixel at (0, 0). Optical frame (REP-103 ``*_optical_frame``): z forward, x right,
y down, metres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt


@dataclass(frozen=True)
class CameraIntrinsics:
    """Intrinsics of an undistorted pinhole camera.

    :param width: image width, px.
    :param height: image height, px.
    :param fx: focal length along u, px.
    :param fy: focal length along v, px.
    :param cx: principal point u, px.
    :param cy: principal point v, px.
    """

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    def __post_init__(self) -> None:
        if self.width < 1 or self.height < 1:
            raise ValueError(f"image size must be positive, got {self.width}x{self.height}")
        if not (self.fx > 0 and self.fy > 0):
            raise ValueError(f"focal lengths must be positive, got fx={self.fx} fy={self.fy}")

    @classmethod
    def from_hfov(cls, width: int, height: int, hfov_deg: float) -> CameraIntrinsics:
        """Square pixels, principal point at the image centre, from a horizontal field of view.

        >>> k = CameraIntrinsics.from_hfov(640, 480, 79.0)
        >>> round(k.fx, 2), k.cx, k.cy
        (388.19, 319.5, 239.5)
        """
        if not 0.0 < hfov_deg < 180.0:
            raise ValueError(f"horizontal field of view must be in (0, 180) deg, got {hfov_deg}")
        fx = (width / 2.0) / math.tan(math.radians(hfov_deg) / 2.0)
        return cls(width, height, fx, fx, (width - 1) / 2.0, (height - 1) / 2.0)

    @property
    def hfov_deg(self) -> float:
        """Horizontal field of view, degrees."""
        return math.degrees(2.0 * math.atan(self.width / (2.0 * self.fx)))

    @property
    def vfov_deg(self) -> float:
        """Vertical field of view, degrees (what PyBullet's projection matrix takes)."""
        return math.degrees(2.0 * math.atan(self.height / (2.0 * self.fy)))

    def matrix(self) -> npt.NDArray[np.float64]:
        """The 3x3 matrix K."""
        return np.array(
            [[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]], dtype=np.float64
        )
