"""Configuration of the simulated robot and its camera (paper section 4.1 defaults)."""

from __future__ import annotations

from dataclasses import dataclass

from esc.camera import CameraIntrinsics
from esc.config import param
from esc.frames import CameraMount


@dataclass(frozen=True)
class SimConfig:
    """Robot, camera and stepping of the PyBullet bridge.

    Defaults are the paper's agent: radius 0.18 m, camera at 0.88 m, 640x480 RGB-D with a 79 deg
    horizontal field of view, depth clipped at 5 m (MP3D/HM3D), 0.25 m / 30 deg per step.
    """

    house_seed: int = param(0, "Seed of the simulated house.", min=0, max=2**31 - 1)
    house_profile: str = param("small", "House generator profile of house_seed: small (4-9 "
                               "rooms, the first benchmark's) or home (arranged like real "
                               "homes, HM3D-sized; docs/sim.md). A benchmark episode brings "
                               "its own.", choices=("small", "home"))
    robot_radius_m: float = param(0.18, "Robot cylinder radius.", unit="m", min=0.05, max=1.0)
    camera_height_m: float = param(0.88, "Camera height above the floor (published on "
                                   "/tf_static).", unit="m", min=0.1, max=2.4)
    camera_forward_m: float = param(0.0, "Camera offset along the robot's forward axis "
                                    "(published on /tf_static).", unit="m", min=-1.0, max=1.0)
    camera_pitch_deg: float = param(0.0, "Downward tilt of the camera (published on "
                                    "/tf_static).", unit="deg", min=-45.0, max=45.0)
    image_width: int = param(640, "Image width.", unit="px", min=16, max=4096)
    image_height: int = param(480, "Image height.", unit="px", min=16, max=2160)
    hfov_deg: float = param(79.0, "Horizontal field of view.", unit="deg", min=10.0, max=170.0)
    depth_min_m: float = param(0.1, "Near clipping distance of the camera.", unit="m",
                               min=0.01, max=1.0)
    depth_max_m: float = param(5.0, "Depth range; farther pixels read depth_max_m.", unit="m",
                               min=0.5, max=100.0)
    max_step_m: float = param(0.25, "MOVE_FORWARD's step, and the largest translation of "
                              "one continuous control step.", unit="m", min=0.01, max=1.0)
    max_turn_deg: float = param(30.0, "TURN_LEFT / TURN_RIGHT's rotation, and the largest of "
                                "one continuous control step.", unit="deg", min=1.0,
                                max=180.0)
    look_deg: float = param(30.0, "Tilt of one LOOK_UP / LOOK_DOWN action (Habitat: 30).",
                            unit="deg", min=1.0, max=90.0)
    max_tilt_deg: float = param(60.0, "The LOOK actions tilt the camera at most this far "
                                "from its mount, up or down (two actions each way).",
                                unit="deg", min=0.0, max=90.0)
    allow_sliding: bool = param(True, "A MOVE_FORWARD that meets a wall slides along it, as "
                                "Habitat-sim's navmesh does by default; false: it stops at "
                                "the wall. Continuous /cmd_vel steps never slide.")
    step_period_s: float = param(0.1, "Simulated time of one control step.", unit="s",
                                 min=0.01, max=10.0)
    rate_hz: float = param(10.0, "Steps per wall-clock second in realtime mode (10 Hz with "
                           "0.1 s steps: simulated time runs as fast as the wall clock, when "
                           "the renderer keeps up).", unit="Hz", min=0.1, max=100.0)
    cmd_timeout_s: float = param(0.1, "Realtime: a /cmd_vel lasts until the next one, at most "
                                 "this long in simulated time (a base controller's watchdog; "
                                 "rounded up to whole steps). The default, one step, keeps the "
                                 "benchmark's one-command-one-step rule: a late command is a "
                                 "step lost, never a step repeated.", unit="s", min=0.0,
                                 max=10.0)
    mode: str = param("realtime", "realtime: step on a wall-clock timer; lockstep: step when "
                      "the planner has answered the current observation (an all-zero Twist, "
                      "a robot told to stand still, is no step).",
                      choices=("realtime", "lockstep"))
    renderer: str = param("auto", "auto: EGL plugin above 320x240 when it loads, else "
                          "TinyRenderer.",
                          choices=("auto", "egl", "tiny"))
    lockstep_repeat_s: float = param(2.0, "Lockstep: re-publish the current observation after "
                                     "this long without an answer (lost frames).", unit="s",
                                     min=0.1, max=60.0)
    publish_tf: bool = param(True, "Publish odom -> base_link on /tf and map -> odom and the "
                             "camera mount on /tf_static (needs tf2_msgs).")
    episode_split: str = param("", "Split of the episode to start with (empty: none).")
    episode_id: str = param("", "Episode to start with, from episode_split.")
    episode_goal: str = param("", "Goal of that episode instead of its own (empty: its own): "
                              "the same house and start, episode <id>:<goal>, d0 the geodesic "
                              "distance to that goal's view points.")
    max_steps: int = param(500, "Steps after which an episode ends unsuccessfully.", min=1,
                           max=100000)
    budget_from: str = param("first_action", "Realtime: when an episode's steps start to "
                             "count. first_action: at the robot's first move or turn (a "
                             "non-zero /cmd_vel or a discrete action other than STOP), as "
                             "Habitat counts actions, so a graph still starting up or a "
                             "prior still being computed spends none of the budget; start: "
                             "at the episode's first frame (the behaviour before issue 31). "
                             "Lockstep steps only on the robot's answers either way.",
                             choices=("first_action", "start"))

    def intrinsics(self) -> CameraIntrinsics:
        """Camera intrinsics from the configured size and horizontal field of view."""
        return CameraIntrinsics.from_hfov(self.image_width, self.image_height, self.hfov_deg)

    def mount(self) -> CameraMount:
        """Where the camera sits on the robot (``base_link``)."""
        return CameraMount(self.camera_height_m, self.camera_forward_m, self.camera_pitch_deg)
