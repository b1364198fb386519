"""Configuration of the mapping node."""

from __future__ import annotations

from dataclasses import dataclass

from esc.config import param
from esc.frames import FrameError, check_frame_id


@dataclass(frozen=True)
class MappingConfig:
    """Grid geometry in the ``map`` frame and the robot's size."""

    resolution_m: float = param(0.05, "Grid cell size.", unit="m", min=0.01, max=1.0)
    size_m: float = param(40.0, "Side of the square map; move origin_x_m and origin_y_m "
                          "with it (-size_m / 2 centres the map on the start).", unit="m",
                          min=2.0, max=200.0)
    origin_x_m: float = param(-20.0, "x of the map's corner cell (0, 0) in map.", unit="m")
    origin_y_m: float = param(-20.0, "y of the map's corner cell (0, 0) in map.", unit="m")
    robot_radius_m: float = param(0.18, "Robot radius for inflation.", unit="m",
                                  min=0.0, max=1.0)
    camera_height_m: float = param(0.88, "Camera height above the floor (used only when no "
                                   "TF arrives).", unit="m", min=0.1, max=2.5)
    camera_forward_m: float = param(0.0, "Camera offset along the robot's forward axis (used "
                                    "only when no TF arrives).", unit="m", min=-2.0, max=2.0)
    depth_max_m: float = param(5.0, "Depth range; farther readings are not mapped.",
                               unit="m", min=0.5, max=100.0)
    camera_pitch_deg: float = param(0.0, "Downward tilt of the camera (used only when no TF "
                                    "arrives).", unit="deg", min=-45.0, max=45.0)
    floor_band_m: float = param(0.1, "Points lower than this are floor (free).", unit="m",
                                min=0.01, max=0.5)
    robot_top_m: float = param(1.05, "Points between floor_band_m and this are obstacles.",
                               unit="m", min=0.2, max=3.0)
    min_obstacle_hits: int = param(2, "Obstacle points a cell needs to be occupied.", min=1,
                                   max=100)
    sight_top_m: float = param(1.8, "Points higher than the camera and at most this high mark "
                               "their cell as hiding what lies behind it (walls, tall "
                               "furniture; a sofa or a table lower than the camera does not): "
                               "the line of sight of the planner's view points. Below a door's "
                               "lintel (about 2.0 m), so that a doorway stays open; 0: no such "
                               "layer.", unit="m", min=0.0, max=5.0)
    carve_free_rays: bool = param(True, "Also mark free the floor each image column sees "
                                  "before its first obstacle (fills the blind ring below the "
                                  "camera's view).")
    min_frontier_cells: int = param(5, "Smallest frontier cluster kept.", min=1, max=10000)
    distance_stride: int = param(1, "Frontier path distances on a grid this many times "
                                 "coarser than the map (a coarse cell is navigable when any "
                                 "of its cells is): faster, but near-equal frontiers may swap "
                                 "(2: 8% of recorded decisions changed); 1 is exact.",
                                 min=1, max=8)
    pixel_stride: int = param(1, "Use every n-th depth pixel in each direction.", min=1,
                              max=16)
    sync_tolerance_s: float = param(0.05, "A depth frame takes the odometry within this of "
                                    "its stamp as it is (and the newest pose this long past "
                                    "it); otherwise its pose is interpolated.", unit="s",
                                    min=0.0, max=1.0)
    lockstep: bool = param(False, "Map every depth frame and publish its maps once its object "
                           "and room detections are fused (with the simulator's lockstep "
                           "mode: the planner sees the semantic map of the current frame). "
                           "False: live: map the newest depth frame, drop stale ones, fuse "
                           "detections as they come, publish at most every "
                           "publish_period_s.")
    detection_timeout_s: float = param(5.0, "Lockstep: publish without detections after "
                                       "waiting this long (wall time) for them.", unit="s",
                                       min=0.0, max=600.0)
    publish_period_s: float = param(0.2, "Live: least wall time between two map "
                                    "publications (frontier extraction is the costly part).",
                                    unit="s", min=0.0, max=60.0)
    pose_gap_s: float = param(0.5, "Interpolate the pose of a depth frame only between "
                              "odometry messages at most this far apart.", unit="s",
                              min=0.01, max=10.0)
    depth_timeout_s: float = param(2.0, "Live: say on /esc/status that the depth stream is "
                                   "stale after this long without a frame.", unit="s",
                                   min=0.1, max=600.0)
    max_jump_m: float = param(1.0, "A pose jump larger than this between two odometry or TF "
                              "messages clears the map (teleport or odometry reset).", unit="m",
                              min=0.1, max=100.0)
    pose_source: str = param("auto", "Where the camera pose of a depth frame comes from. tf: "
                             "tf2, map -> camera frame at the frame's stamp; odom: /odom and "
                             "the camera_* parameters; auto: tf, or odom while no TF has "
                             "arrived at all (said on /esc/status).",
                             choices=("auto", "tf", "odom"))
    map_frame: str = param("map", "Fixed frame of the maps (REP-105 map); TF from it to the "
                           "camera and robot frames.")
    robot_frame: str = param("base_link", "The robot's base frame (REP-105 base_link).")
    camera_frame: str = param("", "Optical frame of the depth camera; empty: the depth "
                              "image's header frame_id.")
    tf_timeout_s: float = param(0.5, "How long (wall time) a depth frame waits for its "
                                "transform before it is dropped; auto: with no TF at all after "
                                "this long, the pose comes from /odom.", unit="s", min=0.0,
                                max=60.0)

    def __post_init__(self) -> None:
        check_frame_id(self.map_frame, "map_frame")
        check_frame_id(self.robot_frame, "robot_frame")
        if self.camera_frame:
            check_frame_id(self.camera_frame, "camera_frame")
        if self.map_frame == self.robot_frame:
            raise FrameError(f"map_frame and robot_frame are both {self.map_frame!r}")

    @property
    def cells(self) -> int:
        """Cells along each side."""
        return round(self.size_m / self.resolution_m)
