"""planner_node: picks frontiers with soft commonsense constraints and drives the robot.

Subscribes ``/esc/map``, ``/esc/semantic_map``, ``/esc/frontiers`` (from mapping_node),
``/esc/prior``, ``/odom``, ``/esc/goal``, ``/esc/detections/objects`` and
``/camera/camera_info`` (a goal detected beyond the depth range gives a bearing). Publishes
``/cmd_vel`` (``action_space: discrete``, the benchmark's: one ``esc_interfaces/NavAction``
per step on ``/esc/action`` instead), ``/esc/frontier`` (the chosen frontier, ``PoseStamped``
in ``map``, on every new choice), the scored frontiers on ``/esc/frontiers/scored`` (each
candidate's total loss and the contribution of each rule) with markers on
``/esc/frontiers/scored/markers``, and ``/esc/status``. Serves the ``find_object``
action (``esc_interfaces/action/FindObject``): goal name in, feedback every 0.2 s, result when
the robot stops; cancelling stops the robot.

**Live** (default): a timer runs the policy once per ``control_period_s`` on the node's clock
(simulated time with ``use_sim_time``) on the newest maps mapping has published and the
newest odometry. Odometry older than ``odom_timeout_s`` or maps older than ``maps_timeout_s``
make the robot hold still at once, say which input is stale on ``/esc/status``, and the
search resumes when they return. **Lockstep** (``lockstep: true``): the node answers
observation t exactly once, when the odometry and the three maps of t are here (mapping
publishes a frame's maps after fusing its detections), so a run takes the same decisions as
``esc eval --graph inproc``.

``drive: goal_pose`` hands the driving to another stack (Nav2): no ``/cmd_vel``; each target
(in-place look-around headings, frontiers, then the approach pose by the goal) is published on
``/esc/frontier`` (remap it to ``/goal_pose``); the planner decides from the pose when a target
is reached and ends the search as in ``cmd_vel`` mode (:mod:`esc.planner.goalpose`).
``drive: navigate_to_pose`` sends each target as a Nav2 ``NavigateToPose`` goal instead.

The robot pose is the odometry moved into ``map_frame`` by tf2 (``map_frame`` → the
odometry's frame at its stamp, or the newest: SLAM or localisation on a robot, identity in the
simulator); with ``pose_source: odom``, or ``auto`` while no TF has arrived, the odometry pose
as it is (docs/frames.md).

What a step decides, and what the node then publishes, says and does, is
:class:`esc.planner.search.Search` (ROS-free); the policy itself is :mod:`esc.planner.policy`,
what is decided on when :mod:`esc.planner.inputs`, the prior tables :mod:`esc.planner.priors`.
The goal rule is :mod:`esc.goals`: re-sending the running goal changes nothing; a new goal, a
pose jump above ``max_jump_m`` and stamps that go backwards restart the search with a logged
reason. The rclpy side of the action is :mod:`esc.ros.find_object`, of the publishers
:mod:`esc.ros.drive`.
"""

from __future__ import annotations

import math
import time
from functools import partial
from typing import Any

from nav_msgs.msg import OccupancyGrid, Odometry
from sensor_msgs.msg import CameraInfo
from std_msgs.msg import String

from esc.goals import GoalError, GoalState, parse_goal
from esc.planner.config import PlannerConfig
from esc.planner.inputs import PlannerInputs
from esc.planner.policy import Action
from esc.planner.priors import PriorTables
from esc.planner.search import Outcome, Progress, Search
from esc.planner.view import far_goal_bearing
from esc.pose_source import PoseSource
from esc.ros import convert
from esc.ros.drive import DriveOutput
from esc.ros.find_object import FindObjectServer
from esc.ros.lifecycle import ManagedNode
from esc.ros.msgtypes import detection_classes
from esc.ros.nav2 import Nav2Client
from esc.ros.node import run
from esc.ros.params import declare_config
from esc.ros.qos import pub_qos, sub_qos
from esc.ros.status import StatusReporter
from esc.ros.tf import HAVE_TF2, TfInput, odometry_in_map, tf_input
from esc.sync import Pose2D, pose_jump
from esc_interfaces import msg as esc_msg


class PlannerNode(ManagedNode):
    """The navigation policy, a lifecycle node (:mod:`esc.ros.lifecycle`): configure builds
    what follows, activate starts deciding, deactivate stops the robot."""

    def __init__(self, **kwargs: Any) -> None:
        """Build the node; ``kwargs`` go to ``rclpy.node.Node`` (context, overrides). With
        ``autostart`` (the default) it configures and activates itself."""
        super().__init__("planner_node", **kwargs)

    def setup(self) -> None:
        """Configure: parameters, publishers, subscriptions, the find_object action."""
        self.config = declare_config(self, PlannerConfig)
        c = self.config
        self._nav: Nav2Client | None = None
        if c.drive == "navigate_to_pose":
            self._nav = Nav2Client(self, c.nav2_action, c.nav2_behavior_tree, c.map_frame)
        self.status = StatusReporter(self)
        self.goal = GoalState()
        self.priors = PriorTables()
        self.pose: Pose2D | None = None
        self._fx_cx: tuple[float, float] | None = None
        self.inputs = PlannerInputs(c.lockstep, c.odom_timeout_s, c.maps_timeout_s,
                                    self.status.stats.drops)
        self.search = Search(c, self.inputs)
        self._bad_maps = False  # the last step found the maps inconsistent
        # The planner decides on each odometry message and cannot wait for TF: wait 0 s.
        self.source = PoseSource(c.pose_source, HAVE_TF2, wait_s=0.0)
        self.tf: TfInput | None = tf_input(self, self.source, c.max_jump_m,
                                           on_error=self.status.error)
        self.out = DriveOutput(self, c)
        self._pub_goal = self.create_publisher(String, "/esc/goal", pub_qos("/esc/goal"))
        self.create_subscription(String, "/esc/goal", self._on_goal, sub_qos("/esc/goal"))
        self.create_subscription(esc_msg.PriorTable, "/esc/prior", self._on_prior,
                                 sub_qos("/esc/prior"))
        for stream, kind, topic in (("map", OccupancyGrid, "/esc/map"),
                                    ("semantic", esc_msg.SemanticMap, "/esc/semantic_map"),
                                    ("frontiers", esc_msg.FrontierArray, "/esc/frontiers")):
            self.create_subscription(kind, topic, partial(self._on_maps, stream),
                                     sub_qos(topic))
        self.create_subscription(Odometry, "/odom", self._on_odom, sub_qos("/odom"))
        self.create_subscription(detection_classes()[0], "/esc/detections/objects",
                                 self._on_dets, sub_qos("/esc/detections/objects"))
        self.create_subscription(CameraInfo, "/camera/camera_info", self._on_info,
                                 sub_qos("/camera/camera_info"))
        self._action = FindObjectServer(self, self, c.map_frame)
        if not c.lockstep:
            self.create_timer(c.control_period_s, self._tick)
        self.status.start_stats(lambda: self.inputs.stale)
        if c.goal:  # latched for the other nodes, as esc launch --goal does
            try:
                goal = parse_goal(c.goal)
            except GoalError as exc:
                raise ValueError(f"goal: {exc}") from None
            self._pub_goal.publish(String(data=goal))
            self._on_goal(String(data=goal))
        mode = "lockstep" if c.lockstep else f"live at {1.0 / c.control_period_s:g} Hz"
        self.status.ok(f"method {c.method}, solver {c.solver}, {mode}, drive {c.drive}; "
                       "waiting for a goal", phase="idle")

    def stop_acting(self) -> None:
        """Deactivated: the robot stops (a zero Twist, or STOP in the discrete action space)
        and a NavigateToPose goal is canceled; the search state stays for the next
        activation."""
        self.out.stop()
        if self._nav is not None:
            self._nav.cancel()
        self.status.ok("deactivated: the robot is stopped", phase="inactive")

    def teardown(self) -> None:
        """Cleaned up: the action server and the Nav2 client go, the search is forgotten."""
        self._action.destroy()
        if self._nav is not None:
            self._nav.destroy()
        self._nav = None
        self.search.forget()
        self.__dict__.pop("status", None)  # its publisher is gone: errors go to the log

    # -- goal and priors -------------------------------------------------------------------
    def _now_ns(self) -> int:
        return int(self.get_clock().now().nanoseconds)

    def _on_goal(self, msg: String) -> None:
        before = self.goal.goal
        goal = self.status.offer_goal(self.goal, msg.data)
        if goal is None:
            return
        self.priors.keep(goal)
        if goal != before:  # mapping clears its maps for another goal: so do we
            self.inputs.restart()
        self.search.new_goal()
        self.status.ok(f"goal {goal!r}: looking around", phase="look_around")
        self._try_act()  # lockstep: an observation that came before the goal is answered

    def _on_prior(self, msg: Any) -> None:
        try:
            scores = convert.prior_scores(msg)
        except convert.ConversionError as exc:
            self.status.error(f"ignored a {msg.kind} prior: {exc}")
            return
        self.priors.put(msg.kind, msg.goal, scores)
        self._try_act()

    # -- inputs ------------------------------------------------------------------------------
    def _on_info(self, msg: CameraInfo) -> None:
        try:
            k = convert.intrinsics_from_msg(msg)
        except convert.ConversionError:
            return
        self._fx_cx = (k.fx, k.cx)
        self.inputs.put_frame(convert.time_to_ns(msg.header.stamp), time.monotonic())

    def _same_epoch(self, stream: str, stamp: int) -> bool:
        """False for a message from before the clock went back (dropped); a stamp that goes
        back restarts the inputs and, while a search runs, the search."""
        epoch = self.inputs.epoch(stream, stamp)
        if epoch == "old":
            return False
        if epoch == "new_epoch":
            if self.goal.running:
                self.search.restart()
            self.status.warn("stamps went backwards (a new episode or a bag played in a "
                             "loop): inputs dropped" + (", search restarted"
                                                        if self.goal.running else ""))
        return True

    def _on_maps(self, stream: str, msg: Any) -> None:
        stamp = convert.time_to_ns(msg.header.stamp)
        if not self._same_epoch("maps", stamp):
            return
        self.inputs.put_map(stream, stamp, msg, self._now_ns())
        self._try_act()

    def _on_dets(self, msg: Any) -> None:
        self.inputs.put_dets(convert.time_to_ns(msg.header.stamp), msg)

    def _on_odom(self, msg: Odometry) -> None:
        pose = self.status.decode(convert.odometry_to_pose2d,
                                  msg, "ignored odometry", drop="bad_odometry")
        if pose is None:
            return
        stamp = convert.time_to_ns(msg.header.stamp)
        if not self._same_epoch("odom", stamp):
            return
        in_map = odometry_in_map(self.tf, self.source, self.status, self.config.map_frame,
                                 pose, msg.header.frame_id, stamp)
        if in_map is None:
            self.status.stats.drop("no_tf")
            return
        pose = in_map
        jump = pose_jump(self.pose, pose, self.config.max_jump_m)
        if jump is not None and self.goal.running and self.search.agent is not None:
            self.search.restart()
            self.status.warn(f"the pose jumped {jump:.2f} m "
                             f"(more than {self.config.max_jump_m:g} m): search restarted")
        self.pose = pose
        self.inputs.put_odom(stamp, self._now_ns(), pose)
        if self.config.lockstep:
            self._try_act()

    # -- acting ------------------------------------------------------------------------------
    def _say_waiting(self, line: str, phase: str) -> None:
        if self.inputs.new_waiting(line):
            self.status.warn(line, phase=phase)

    def _bearing(self, stamp: int | None) -> float | None:
        """The far-goal bearing of a detection array not used before: the frame's own
        (lockstep, ``stamp`` given), or the newest one (live)."""
        if self._fx_cx is None:
            return None
        dets = self.inputs.unused_dets(stamp)
        if dets is None:
            return None
        return far_goal_bearing(convert.detections_from_msg(dets), self.goal.goal,
                                *self._fx_cx)

    def _try_act(self) -> None:
        """Lockstep: answer every observation whose odometry and maps are all here, oldest
        first (with the simulator's lockstep there is one at a time; a replayed bag may
        deliver the next before this one is answered, and every one must be answered)."""
        while self.config.lockstep and self.goal.running:
            observation = self.inputs.lockstep_next()
            if observation is None:
                return
            stamp, parts = observation
            pose: Pose2D = parts["odom"]  # type: ignore[assignment]
            answered = self._step(pose, parts, stamp, self._bearing(stamp))
            if not self.inputs.lockstep_done(stamp, answered, self._bad_maps):
                return

    def _tick(self) -> None:
        """Live: one decision on the newest maps and pose, or hold still."""
        if not self.goal.running:
            self.inputs.idle()
            return
        check = self.inputs.check(self._now_ns())
        if check.stale:
            self.out.hold()
            if not check.started:  # nothing came yet: waiting, not a failure
                self._say_waiting(f"waiting for {', '.join(check.stale)}", "waiting_inputs")
            elif check.newly_stale:
                self.status.warn(f"holding still: stale input {', '.join(check.stale)} (no "
                                 "message within its timeout)", phase="stale")
            return
        if check.back:
            self.status.ok(f"inputs back ({', '.join(check.back)}): resuming", phase="explore")
        sample = self.inputs.live_next(self.pose is not None)
        if sample is None:
            return
        stamp, parts, arrived = sample
        assert self.pose is not None
        if self._step(self.pose, parts, stamp, self._bearing(None)):
            self.inputs.decided(stamp)
            self.status.stats.done(None if arrived is None else time.monotonic() - arrived)

    def _step(self, pose: Pose2D, parts: dict[str, Any], stamp: int,
              bearing: float | None) -> bool:
        """One policy step on these maps (:meth:`esc.planner.search.Search.step`), carried
        out; False when nothing was decided."""
        self._bad_maps = False
        waiting = self.search.start(self.goal.goal, self.priors, pose)
        if waiting is not None:
            self._say_waiting(waiting, "waiting_prior")
            return False
        try:
            view = convert.planner_view(parts["map"], parts["semantic"], parts["frontiers"])
        except convert.ConversionError as exc:  # not answered: a re-sent frame gets a new try
            self._bad_maps = True
            self.status.stats.drop("bad_maps")
            self.status.error(f"inconsistent maps at this step ({exc}): holding still")
            self.out.hold()
            return False
        nav_result = self._nav.take_outcome() if self._nav is not None else None
        self._carry_out(self.search.step(pose, view, bearing, stamp, nav_result), stamp)
        return True

    def _carry_out(self, outcome: Outcome, stamp: int) -> None:
        """Publish, say and do what a step decided, in :class:`Outcome`'s order."""
        if outcome.choice is not None:
            self.out.choice(outcome.choice, stamp, publish_pose=self.search.driver is None)
        if outcome.drop is not None:
            self.status.stats.drop(outcome.drop)
        for line in outcome.lines:
            getattr(self.status, line.level)(line.text, phase=line.phase)
        if outcome.hold:
            self.out.hold()
        if outcome.finish is not None:
            self._finish(outcome.finish)
            return
        if outcome.command is not None:
            self.out.command(outcome.command, stamp)
        if outcome.target is not None:
            x, y, yaw = outcome.target
            pose = self.out.target(x, y, yaw, self.get_clock().now().to_msg())
            if self._nav is not None:
                self._nav.send(pose, outcome.phase)

    def _finish(self, action: Action) -> None:
        self.goal.end()
        self.out.hold()
        if self._nav is not None:
            self._nav.cancel()  # the search is over: Nav2 stops driving
        self.status.ok(f"STOP: {action.reason}", phase="done")
        self._action.finish(action.reason)

    # -- FindObject hooks (esc.ros.find_object) ---------------------------------------------
    def start_search(self, name: str) -> None:
        """find_object: search for ``name``, as a goal on ``/esc/goal`` would."""
        self._pub_goal.publish(String(data=name))
        self._on_goal(String(data=name))

    def cancel_search(self) -> None:
        """find_object cancelled: the search ends and the robot stops."""
        self.goal.end()
        self.out.hold()
        self.status.ok("find_object cancelled: stopped", phase="done")

    def search_progress(self) -> Progress:
        """Where the search stands, for find_object's feedback and result."""
        return self.search.progress(self._nav.distance_remaining_m if self._nav is not None
                                    else math.nan)

    def refuse_goal(self, line: str) -> None:
        """find_object refused a goal: say why."""
        self.status.error(line)


def main(args: list[str] | None = None) -> int:
    """``ros2 run esc_planner planner_node``."""
    return run(PlannerNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
