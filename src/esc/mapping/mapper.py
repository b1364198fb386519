"""The mapping pipeline of one robot: depth + pose in, navigation map and frontiers out."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from esc.camera import CameraIntrinsics
from esc.mapping.config import MappingConfig
from esc.mapping.frontiers import Frontier, extract_frontiers
from esc.mapping.grid import NavigationMap
from esc.mapping.projection import (
    back_project,
    depth_cells,
    map_T_camera,
    visible_free_rays,
)


@dataclass
class UpdateResult:
    """What one depth frame did to the map."""

    points: int
    cleared: bool


class Mapper:
    """Builds the navigation map from depth frames and robot poses.

    :param config: grid geometry and thresholds.
    """

    def __init__(self, config: MappingConfig) -> None:
        self.config = config
        self.last_pose: tuple[float, float, float] | None = None
        self.map = self._new_map()

    def _new_map(self) -> NavigationMap:
        c = self.config
        n = c.cells
        return NavigationMap((n, n), c.resolution_m, (c.origin_x_m, c.origin_y_m),
                             c.floor_band_m, c.robot_top_m, c.min_obstacle_hits)

    def reset(self) -> None:
        """Forget everything (new episode)."""
        self.map = self._new_map()
        self.last_pose = None

    def update(self, depth_m: npt.NDArray[np.floating], k: CameraIntrinsics,
               pose: tuple[float, float, float], check_jump: bool = True,
               map_T_camera: npt.NDArray[np.float64] | None = None) -> UpdateResult:
        """Integrate one depth frame taken at robot pose ``(x, y, yaw)`` (map frame).

        ``map_T_camera``: the optical frame's pose in ``map`` at the frame's stamp (from TF);
        None: from ``pose`` and the ``camera_*`` parameters.

        With ``check_jump``, a pose more than ``max_jump_m`` from the previous frame's clears
        the map first: the old map would be in another frame (teleport, odometry reset). A
        caller that skips frames (live mapping) checks consecutive odometry instead.

        :raises ValueError: when the frame does not match the intrinsics or the pose is not
            finite.
        """
        if not all(math.isfinite(v) for v in pose):
            raise ValueError(f"pose {pose} is not finite")
        cleared = False
        if check_jump and self.last_pose is not None and \
                math.dist(pose[:2], self.last_pose[:2]) > self.config.max_jump_m:
            self.map = self._new_map()
            cleared = True
        c = self.config
        t = camera_pose(c, pose) if map_T_camera is None else map_T_camera
        if not np.isfinite(t).all():
            raise ValueError("camera pose is not finite")
        floor, obstacle, sight, n = depth_cells(depth_m, k, t, c.depth_max_m, c.floor_band_m,
                                                c.robot_top_m, c.resolution_m,
                                                (c.origin_x_m, c.origin_y_m), self.map.cells,
                                                c.pixel_stride, c.sight_top_m)
        self.map.add_hits(floor, obstacle, sight)
        if c.carve_free_rays:
            rays = visible_free_rays(depth_m, k, t, c.depth_max_m, c.floor_band_m,
                                     c.robot_top_m, c.resolution_m)
            self.map.integrate_xyz(rays[:, 0], rays[:, 1], rays[:, 2])
        self.map.mark_free_disk(pose[0], pose[1], c.robot_radius_m)  # where the robot stands
        self.last_pose = pose
        return UpdateResult(n, cleared)

    def update_reference(self, depth_m: npt.NDArray[np.floating], k: CameraIntrinsics,
                         pose: tuple[float, float, float]) -> int:
        """:meth:`update` as first written ((N, 3) points, 64-bit indices; no jump check):
        the reference of ``esc bench mapping`` and of the tests."""
        c = self.config
        t = camera_pose(c, pose)
        n = self.map.integrate(back_project(depth_m, k, t, c.depth_max_m, c.pixel_stride))
        if c.carve_free_rays:
            self.map.integrate(visible_free_rays(depth_m, k, t, c.depth_max_m, c.floor_band_m,
                                                 c.robot_top_m, c.resolution_m))
        self.map.mark_free_disk(pose[0], pose[1], c.robot_radius_m)
        self.last_pose = pose
        return n

    def grid(self) -> npt.NDArray[np.int8]:
        """The current occupancy grid (0 free, 100 occupied, -1 unknown)."""
        return self.map.grid()

    def sight_blocked(self) -> npt.NDArray[np.bool_]:
        """The cells a line of sight over the map may not cross
        (:meth:`NavigationMap.sight_blocked`)."""
        return self.map.sight_blocked()

    def frontiers(self, robot_xy: tuple[float, float]) -> list[Frontier]:
        """Frontier clusters with path distances from ``robot_xy``."""
        c = self.config
        return extract_frontiers(self.grid(), c.resolution_m, (c.origin_x_m, c.origin_y_m),
                                 robot_xy, c.robot_radius_m, c.min_frontier_cells,
                                 c.distance_stride)


def camera_pose(c: MappingConfig, pose: tuple[float, float, float]
                ) -> npt.NDArray[np.float64]:
    """``map_T_camera`` of a robot at ``pose`` with the camera mount of the parameters."""
    return map_T_camera(pose[0], pose[1], pose[2], c.camera_height_m,
                        math.radians(c.camera_pitch_deg), c.camera_forward_m)


def depth_from_16uc1(raw: npt.NDArray[np.uint16]) -> npt.NDArray[np.float32]:
    """Millimetre depth (16UC1, 0 = no reading) in metres (NaN = no reading)."""
    out = raw.astype(np.float32) / 1000.0
    out[raw == 0] = np.nan
    return out
