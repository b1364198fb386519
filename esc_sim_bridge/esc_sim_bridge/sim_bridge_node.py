"""sim_bridge_node: a PyBullet house standing in for the robot's RGB-D camera and odometry.

Publishes ``/camera/color/image_raw`` (rgb8), ``/camera/depth/image_raw`` (32FC1, m),
``/camera/camera_info`` (all in ``camera_color_optical_frame``), ``/odom`` (``odom`` →
``base_link``), TF (REP-105: ``odom`` → ``base_link`` on ``/tf`` at every step; ``map`` →
``odom`` (identity: the simulator's odometry is perfect) and ``camera_link`` →
``camera_color_optical_frame`` (REP-103) on ``/tf_static``; ``base_link`` → ``camera_link`` (the
``camera_*`` mount, tilted by LOOK_UP/DOWN: a joint) on ``/tf`` with every step; needs
tf2_msgs), ``/clock``, the semantic sensor (``/sim/semantic/instances`` +
``/sim/semantic/instance_table``, for the simulated detector only) and, when an episode ends,
``/sim/episode_metrics``. Executes the benchmark's discrete actions from ``/esc/action``
(``esc_interfaces/NavAction``: MOVE_FORWARD, TURN_LEFT/RIGHT, LOOK_UP/DOWN;
:meth:`esc.sim.world.World.act`), one message one step, and integrates ``/cmd_vel`` one control
step at a time (a robot's continuous commands): in ``realtime`` mode on a wall-clock timer at
``rate_hz`` (a command lasts until the next one, at most ``cmd_timeout_s``), in ``lockstep``
mode exactly one step per command answering the current observation, so a run is reproducible
on any machine. Each step advances the simulated clock by ``step_period_s``; the other nodes
run on it with ``use_sim_time``.
Serves ``/sim/reset_episode`` and ``/sim/stop`` (the agent's STOP action).

A thin adapter: the referee (the world per house, episodes, the manual reset's checks, the
metrics of each step) and the ``/cmd_vel`` checks are :mod:`esc.sim.referee` (ROS-free,
tested in ``test/test_referee.py``); every message is built in :mod:`esc.ros.convert`.
"""

from __future__ import annotations

import math
from typing import Any

from geometry_msgs.msg import PoseStamped, Twist
from nav_msgs.msg import Odometry
from rclpy.clock import Clock as RclClock
from rclpy.clock import ClockType
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image
from std_srvs.srv import Trigger

from esc.frames import BASE_FRAME, CAMERA_LINK, MAP_FRAME, ODOM_FRAME, OPTICAL_FRAME
from esc.ros import convert
from esc.ros.guard import GuardedNode
from esc.ros.node import run
from esc.ros.params import declare_config
from esc.ros.qos import pub_qos, sub_qos
from esc.ros.status import StatusReporter
from esc.sim.config import SimConfig
from esc.sim.metrics import EpisodeEnd, EpisodeResult
from esc.sim.referee import Referee, cmd_vel_refusal, command_hold_steps, is_standstill
from esc.sim.world import World
from esc_interfaces import msg as esc_msg
from esc_interfaces.srv import ResetEpisode

CAMERA_FRAME = OPTICAL_FRAME


class SimBridgeNode(GuardedNode):
    """The simulated robot and the benchmark's referee (:class:`esc.sim.referee.Referee`)."""

    def __init__(self, **kwargs: Any) -> None:
        """Build the node; ``kwargs`` go to ``rclpy.node.Node`` (context, overrides)."""
        super().__init__("sim_bridge_node", **kwargs)
        self.config = declare_config(self, SimConfig)
        self.status = StatusReporter(self)
        self.referee = Referee(self.config, on_new_house=self._publish_table)
        self._step = 0
        self._cmd = Twist()
        names = ("/camera/color/image_raw", "/camera/depth/image_raw")
        self._pub_rgb = self.create_publisher(Image, names[0], pub_qos(names[0]))
        self._pub_depth = self.create_publisher(Image, names[1], pub_qos(names[1]))
        self._pub_info = self.create_publisher(CameraInfo, "/camera/camera_info",
                                               pub_qos("/camera/camera_info"))
        self._pub_odom = self.create_publisher(Odometry, "/odom", pub_qos("/odom"))
        self._pub_clock = self.create_publisher(Clock, "/clock", pub_qos("/clock"))
        self._pub_sem = self.create_publisher(Image, "/sim/semantic/instances",
                                              pub_qos("/sim/semantic/instances"))
        self._pub_table = self.create_publisher(esc_msg.InstanceTable,
                                                "/sim/semantic/instance_table",
                                                pub_qos("/sim/semantic/instance_table"))
        self._pub_metrics = self.create_publisher(esc_msg.EpisodeMetrics, "/sim/episode_metrics",
                                                  pub_qos("/sim/episode_metrics"))
        self._pub_tf: Any = None
        tf_line = "no TF (publish_tf false)"
        if self.config.publish_tf:
            try:
                from tf2_msgs.msg import TFMessage
            except ImportError:
                tf_line = ("no TF: tf2_msgs is not installed (no ROS 2 install and no "
                           "../shared/vendor build)")
            else:
                self._pub_tf = self.create_publisher(TFMessage, "/tf", pub_qos("/tf"))
                # The fixed part of the tree, once (latched); the mount, which LOOK_UP/DOWN
                # tilt, goes on /tf with every step.
                self._pub_tf_static = self.create_publisher(TFMessage, "/tf_static",
                                                            pub_qos("/tf_static"))
                self._pub_tf_static.publish(convert.static_tf_msg(self._stamp()))
                m = self.config.mount()
                tf_line = (f"TF {MAP_FRAME} -> {ODOM_FRAME} -> {BASE_FRAME} -> {CAMERA_LINK} "
                           f"(camera {m.height_m:g} m up, {m.forward_m:g} m forward, tilted "
                           f"{m.pitch_deg:g} deg) -> {OPTICAL_FRAME}")
        self.create_subscription(Twist, "/cmd_vel", self._on_cmd, sub_qos("/cmd_vel"))
        self.create_subscription(esc_msg.NavAction, "/esc/action", self._on_action,
                                 sub_qos("/esc/action"))
        self._action: int | None = None  # realtime: the discrete action of the next tick
        self.create_subscription(PoseStamped, "/esc/frontier", self._on_frontier,
                                 sub_qos("/esc/frontier"))
        self.create_service(ResetEpisode, "/sim/reset_episode", self._on_reset)
        self.create_service(Trigger, "/sim/stop", self._on_stop)
        # Steady timers: this node is the clock of the graph (it never uses simulated time).
        steady = RclClock(clock_type=ClockType.STEADY_TIME)
        self._repeat_timer: Any = None  # lockstep: restarted by every observation
        if self.config.mode == "realtime":
            self.create_timer(1.0 / self.config.rate_hz, self._tick, clock=steady)
        else:
            self._repeat_timer = self.create_timer(self.config.lockstep_repeat_s, self._repeat,
                                                   clock=steady)
        self._cmd_steps = 0  # realtime: steps the current command has lasted
        self._awaiting_action = False  # realtime: no step counts before the robot's first action
        self._hold_steps = command_hold_steps(self.config.cmd_timeout_s,
                                              self.config.step_period_s)
        self._publish_table()
        if self.config.episode_id:
            ok, msg = self.referee.start_episode(self.config.episode_split,
                                                 self.config.episode_id,
                                                 self.config.episode_goal)
            if not ok:
                raise ValueError(msg)
        self.status.ok(f"house seed {self.world.house.seed} ({len(self.world.house.rooms)} rooms, "
                       f"{len(self.world.house.objects)} objects), renderer "
                       f"{self.world.renderer}, {self.config.image_width}x"
                       f"{self.config.image_height} {self.config.hfov_deg:.0f} deg, "
                       f"{self.config.mode}; {tf_line}", phase="ready")
        if self.config.episode_id:
            self._await_first_action()
        self._publish_observation(0.0, 0.0)

    @property
    def world(self) -> World:
        """The simulated world now (the referee's; rebuilt for another house)."""
        return self.referee.world

    # -- inputs ----------------------------------------------------------------------------
    def _on_cmd(self, msg: Twist) -> None:
        linear, angular = convert.twist_values(msg)
        refusal = cmd_vel_refusal(linear, angular)
        if refusal is not None:
            self.status.warn(f"refused {refusal}; the robot holds still")
        cmd = msg if refusal is None else Twist()
        if refusal is None and not is_standstill(linear, angular):
            self._first_action()
        if self.config.mode == "lockstep":
            if refusal is None and is_standstill(linear, angular):
                return  # an all-zero Twist is a robot told to stand still (STOP): no step
            self._advance(cmd)  # the answer to the current observation: one step
        else:
            self._cmd, self._cmd_steps = cmd, 0

    def _on_action(self, msg: Any) -> None:
        if msg.action == esc_msg.NavAction.STOP:
            return  # STOP ends the episode through /sim/stop (the referee's call)
        if msg.action > esc_msg.NavAction.LOOK_DOWN:
            self.status.warn(f"refused an unknown /esc/action {msg.action} (0 STOP .. 5 "
                             "LOOK_DOWN); the robot holds still")
            return
        self._first_action()
        if self.config.mode == "lockstep":
            self._advance(Twist(), action=int(msg.action))
        else:
            self._action, self._cmd = int(msg.action), Twist()

    def _on_frontier(self, msg: PoseStamped) -> None:
        p = msg.pose.position
        if not self.referee.choose_frontier(p.x, p.y):
            self.status.warn("ignored a /esc/frontier that is not finite or beyond "
                             f"{convert.MAX_COORD_M:g} m")

    # -- episodes --------------------------------------------------------------------------
    def _on_reset(self, req: ResetEpisode.Request,
                  resp: ResetEpisode.Response) -> ResetEpisode.Response:
        if req.episode_id:
            ok, message = self.referee.start_episode(req.split, req.episode_id, req.goal)
        else:
            ok, message = self.referee.place(int(req.house_seed), req.start_x, req.start_y,
                                             req.start_yaw)
        episode = self.referee.episode if ok else None
        resp.success, resp.message = ok, message
        resp.house_seed = self.world.house.seed
        resp.episode_id = episode.episode_id if episode else ""
        resp.goal = episode.goal if episode else req.goal
        if ok:
            self._cmd = Twist()
            self._step = 0  # every episode starts at time 0 (its stamps seed the detector)
            self._await_first_action()
            self.status.ok(message, phase="episode")
            self._publish_observation(0.0, 0.0)
        else:
            self.status.error(f"reset refused: {message}")
        return resp

    def _on_stop(self, _req: Trigger.Request, resp: Trigger.Response) -> Trigger.Response:
        r = self.referee.stop()
        if r is None:
            resp.success, resp.message = False, "no episode is running"
            return resp
        self._finish(EpisodeEnd.STOPPED, r)
        resp.success = True
        resp.message = f"success={r.success} spl={r.spl:.3f} softspl={r.softspl:.3f}"
        return resp

    def _finish(self, reason: str, r: EpisodeResult) -> None:
        episode = self.referee.episode
        assert episode is not None  # a meter runs only with its episode
        self._pub_metrics.publish(convert.episode_metrics_msg(episode, reason, r, self._stamp()))
        self.status.ok(f"episode {episode.episode_id} over ({reason}): success={r.success} "
                       f"spl={r.spl:.3f} softspl={r.softspl:.3f} steps={r.steps}",
                       phase="episode_over")

    # -- stepping --------------------------------------------------------------------------
    def _tick(self) -> None:
        """Realtime: one step with the newest command while it is younger than
        ``cmd_timeout_s`` (simulated time), else standing still."""
        self._cmd_steps += 1
        if self._cmd_steps > self._hold_steps:
            self._cmd = Twist()
        action, self._action = self._action, None
        self._advance(self._cmd, action)

    def _repeat(self) -> None:
        """Lockstep: no answer for ``lockstep_repeat_s`` since the last observation (the
        timer restarts with each one): the frame may be lost, send it again."""
        if self.referee.ended:
            return  # the episode is over: nothing to answer until the next reset
        self._publish_observation(0.0, 0.0, advance_clock=False)

    def _advance(self, cmd: Twist, action: int | None = None) -> None:
        dt = self.config.step_period_s
        if action is not None:
            yaw = self.world.pose[2]
            moved = self.world.act(action)
            wz = math.remainder(self.world.pose[2] - yaw, math.tau) / dt
        else:
            moved = self.world.step(cmd.linear.x * dt, cmd.angular.z * dt)
            wz = cmd.angular.z
        self._step += 1
        self._publish_observation(moved / dt, wz)

    def _stamp(self) -> Any:
        return convert.ns_to_time(round(self._step * self.config.step_period_s * 1e9))

    def _publish_observation(self, vx: float, wz: float, advance_clock: bool = True) -> None:
        if self._repeat_timer is not None:
            self._repeat_timer.reset()  # lockstep_repeat_s from now without an answer
        stamp = self._stamp()
        # Pose and intrinsics first, then the clock (a node ticking on simulated time decides
        # on the pose of the new step, not the previous one), then the images that need them
        # (as robot drivers do).
        x, y, yaw = self.world.pose
        if self._pub_tf is not None:
            self._pub_tf.publish(convert.robot_tf_msg(x, y, yaw, self.world.mount().base_T_link(),
                                                      stamp))
        self._pub_odom.publish(convert.odometry_msg(x, y, yaw, vx, wz, stamp))
        self._pub_info.publish(convert.camera_info_msg(self.world.intrinsics, stamp,
                                                       CAMERA_FRAME))
        if advance_clock:
            self._pub_clock.publish(Clock(clock=stamp))
        # A re-sent frame is no step, nor (realtime) a frame before the robot's first action.
        metering = advance_clock and self.referee.running and not self._awaiting_action
        # The semantic pass (a second render with EGL) only when someone reads it: the
        # simulated detector or a recorder subscribed, or an episode's metrics.
        rgb, depth, inst = self.world.render(
            segmentation=metering or self._pub_sem.get_subscription_count() > 0)
        self._pub_rgb.publish(convert.array_to_image(rgb, "rgb8", stamp, CAMERA_FRAME))
        self._pub_depth.publish(convert.array_to_image(depth, "32FC1", stamp, CAMERA_FRAME))
        if inst is not None:
            self._pub_sem.publish(convert.array_to_image(inst, "32SC1", stamp, CAMERA_FRAME))
            # Step 0 (a reset's first frame) is where the episode starts, not one of its steps.
            if metering and self._step > 0 and (r := self.referee.observe(inst)) is not None:
                self._finish(EpisodeEnd.MAX_STEPS, r)

    def _await_first_action(self) -> None:
        """A new episode: realtime with ``budget_from: first_action``, its steps count from
        the robot's first action (:meth:`_first_action`)."""
        self._awaiting_action = (self.config.mode == "realtime"
                                 and self.config.budget_from == "first_action")
        if self._awaiting_action and self.referee.running:
            self.status.ok("the episode's steps count from the robot's first action")

    def _first_action(self) -> None:
        """The robot moved or turned: the running episode's steps count from now on."""
        if self._awaiting_action and self.referee.running:
            self._awaiting_action = False
            self.status.ok(f"first action at {self._step * self.config.step_period_s:.1f} s: "
                           "the episode's steps count from here")

    def _publish_table(self) -> None:
        self._pub_table.publish(convert.instance_table_msg(
            self.world.house.seed, self.world.instances.values(), self._stamp(), MAP_FRAME))

    def destroy_node(self) -> None:
        """Close the PyBullet client with the node."""
        self.referee.close()
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    """``ros2 run esc_sim_bridge sim_bridge_node``."""
    return run(SimBridgeNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
