"""sim_bridge_node: a PyBullet world standing in for the robot's RGB-D camera and odometry.

Publishes ``/camera/color/image_raw`` (rgb8), ``/camera/depth/image_raw`` (32FC1, m),
``/camera/camera_info``, ``/odom`` (``odom`` → ``base_link``) and ``/clock``; integrates
``/cmd_vel`` one control step at a time; serves ``/sim/reset_episode``.
"""

from __future__ import annotations

import math
from typing import Any

from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image

from esc.ros import convert
from esc.ros.node import run
from esc.ros.params import declare_config
from esc.ros.qos import pub_qos, sub_qos
from esc.ros.status import StatusReporter
from esc.sim.config import SimConfig
from esc.sim.world import World
from esc_interfaces.srv import ResetEpisode

# Commands beyond these are refused as absurd (the step clips sane ones to its limits).
ABSURD_LINEAR_MPS = 100.0
ABSURD_ANGULAR_RPS = 100.0
CAMERA_FRAME = "camera_color_optical_frame"


class SimBridgeNode(Node):
    """The simulated robot."""

    def __init__(self, **kwargs: Any) -> None:
        """Build the node; ``kwargs`` go to ``rclpy.node.Node`` (context, overrides)."""
        super().__init__("sim_bridge_node", **kwargs)
        self.config = declare_config(self, SimConfig)
        self.status = StatusReporter(self)
        self.world = World(self.config)
        self.status.ok(f"house seed {self.config.house_seed}, renderer {self.world.renderer}, "
                       f"{self.config.image_width}x{self.config.image_height} "
                       f"{self.config.hfov_deg:.0f} deg", phase="ready")
        self._step = 0
        self._cmd = Twist()
        names = ("/camera/color/image_raw", "/camera/depth/image_raw")
        self._pub_rgb = self.create_publisher(Image, names[0], pub_qos(names[0]))
        self._pub_depth = self.create_publisher(Image, names[1], pub_qos(names[1]))
        self._pub_info = self.create_publisher(CameraInfo, "/camera/camera_info",
                                               pub_qos("/camera/camera_info"))
        self._pub_odom = self.create_publisher(Odometry, "/odom", pub_qos("/odom"))
        self._pub_clock = self.create_publisher(Clock, "/clock", pub_qos("/clock"))
        self.create_subscription(Twist, "/cmd_vel", self._on_cmd, sub_qos("/cmd_vel"))
        self.create_service(ResetEpisode, "/sim/reset_episode", self._on_reset)
        self.create_timer(1.0 / self.config.rate_hz, self._tick)
        self._publish_observation(0.0, 0.0)

    def _on_cmd(self, msg: Twist) -> None:
        lin, ang = msg.linear.x, msg.angular.z
        values = (msg.linear.x, msg.linear.y, msg.linear.z,
                  msg.angular.x, msg.angular.y, msg.angular.z)
        if not all(math.isfinite(v) for v in values):
            self.status.warn("refused a /cmd_vel with NaN or inf; the robot holds still")
            self._cmd = Twist()
            return
        if abs(lin) > ABSURD_LINEAR_MPS or abs(ang) > ABSURD_ANGULAR_RPS:
            self.status.warn(f"refused an absurd /cmd_vel (linear.x={lin:g} m/s, "
                             f"angular.z={ang:g} rad/s); the robot holds still")
            self._cmd = Twist()
            return
        self._cmd = msg

    def _on_reset(self, req: ResetEpisode.Request,
                  resp: ResetEpisode.Response) -> ResetEpisode.Response:
        if req.episode_id:
            resp.success = False
            resp.message = (f"episode {req.split}/{req.episode_id}: no episode datasets are "
                            "installed yet; give house_seed and a start pose instead")
            return resp
        vals = (req.start_x, req.start_y, req.start_yaw)
        if not all(math.isfinite(v) for v in vals):
            resp.success, resp.message = False, "start pose is not finite"
            return resp
        if req.house_seed != self.world.config.house_seed:
            resp.success = False
            resp.message = "this bridge serves one house; restart it with another house_seed"
            return resp
        if self.world.collides(req.start_x, req.start_y):
            resp.success, resp.message = False, "start pose collides with the scene"
            return resp
        self.world.pose = vals
        self.world.step(0.0, 0.0)
        self._cmd = Twist()
        resp.success, resp.goal, resp.house_seed = True, req.goal, req.house_seed
        resp.message = f"episode started at ({vals[0]:.2f}, {vals[1]:.2f}, {vals[2]:.2f})"
        self.status.ok(resp.message, phase="episode")
        return resp

    def _tick(self) -> None:
        dt = self.config.step_period_s
        cmd, self._cmd = self._cmd, Twist()  # a command lasts one step
        moved = self.world.step(cmd.linear.x * dt, cmd.angular.z * dt)
        self._step += 1
        self._publish_observation(moved / dt, cmd.angular.z)

    def _publish_observation(self, vx: float, wz: float) -> None:
        ns = round(self._step * self.config.step_period_s * 1e9)
        stamp = convert.ns_to_time(ns)
        self._pub_clock.publish(Clock(clock=stamp))
        rgb, depth, _ = self.world.render()
        self._pub_rgb.publish(convert.array_to_image(rgb, "rgb8", stamp, CAMERA_FRAME))
        self._pub_depth.publish(convert.array_to_image(depth, "32FC1", stamp, CAMERA_FRAME))
        self._pub_info.publish(convert.camera_info_msg(self.world.intrinsics, stamp,
                                                       CAMERA_FRAME))
        x, y, yaw = self.world.pose
        self._pub_odom.publish(convert.odometry_msg(x, y, yaw, vx, wz, stamp))

    def destroy_node(self) -> None:
        """Close the PyBullet client with the node."""
        self.world.close()
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    """``ros2 run esc_sim_bridge sim_bridge_node``."""
    return run(SimBridgeNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
