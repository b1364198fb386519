"""What planner_node publishes to drive the robot and to show its choice.

* ``/cmd_vel`` (``geometry_msgs/Twist``): with ``drive: cmd_vel`` and ``action_space:
  continuous``, one control step as a velocity held for ``control_period_s``
  (:func:`esc.actions.velocity_command`); a zero Twist holds the robot still.
* ``/esc/action`` (``esc_interfaces/NavAction``): with ``action_space: discrete``, one action
  per step stamped with the observation it answers (no action: the simulator stands still).
* ``/esc/frontier`` (``geometry_msgs/PoseStamped`` in ``map_frame``): the chosen frontier, or
  with ``drive: goal_pose`` / ``navigate_to_pose`` each target pose for the other stack.
* ``/esc/frontiers/scored`` and ``/esc/frontiers/scored/markers``: the scored candidates of a
  choice (:func:`esc.ros.convert.scored_frontiers_msg`,
  :func:`esc.ros.convert.scored_frontier_markers`).
"""

from __future__ import annotations

from typing import Any

from geometry_msgs.msg import PoseStamped, Twist
from rclpy.node import Node
from visualization_msgs.msg import MarkerArray

from esc.actions import velocity_command
from esc.planner.config import PlannerConfig
from esc.planner.policy import Action, FrontierChoice
from esc.ros import convert
from esc.ros.qos import pub_qos
from esc_interfaces import msg as esc_msg


class DriveOutput:
    """The planner's publishers on ``node``, and how each step goes out on them.

    :param node: the node that publishes.
    :param config: ``drive``, ``action_space``, ``control_period_s``, the speed limits,
        ``map_frame`` and ``solver`` (in the scored frontiers).
    """

    def __init__(self, node: Node, config: PlannerConfig) -> None:
        self.config = config
        self.continuous = config.drive == "cmd_vel" and config.action_space == "continuous"
        self._cmd = node.create_publisher(Twist, "/cmd_vel", pub_qos("/cmd_vel"))
        self._action = node.create_publisher(esc_msg.NavAction, "/esc/action",
                                             pub_qos("/esc/action"))
        self._frontier = node.create_publisher(PoseStamped, "/esc/frontier",
                                               pub_qos("/esc/frontier"))
        self._scored = node.create_publisher(esc_msg.FrontierArray, "/esc/frontiers/scored",
                                             pub_qos("/esc/frontiers/scored"))
        self._markers = node.create_publisher(MarkerArray, "/esc/frontiers/scored/markers",
                                              pub_qos("/esc/frontiers/scored/markers"))

    def hold(self) -> None:
        """Hold the robot still: a zero Twist in the continuous action space (discrete: no
        action is no step)."""
        if self.continuous:
            self._cmd.publish(Twist())

    def stop(self) -> None:
        """Stop the robot (deactivated): a zero Twist, or STOP in the discrete action space;
        nothing when another stack drives."""
        if self.continuous:
            self._cmd.publish(Twist())
        elif self.config.drive == "cmd_vel":
            self._action.publish(convert.nav_action_msg(esc_msg.NavAction.STOP))

    def command(self, action: Action, stamp: int) -> None:
        """One step of ``action`` (not a stop) answering the observation of ``stamp`` (ns):
        its discrete action, or its motion as a clipped velocity."""
        c = self.config
        if c.action_space == "discrete" and action.discrete is not None:
            self._action.publish(convert.nav_action_msg(action.discrete, stamp))
        else:
            self._cmd.publish(convert.twist_msg(*velocity_command(
                action.forward_m, action.turn_rad, c.control_period_s, c.max_linear_mps,
                c.max_angular_dps)))

    def choice(self, choice: FrontierChoice, stamp: int, publish_pose: bool = True) -> None:
        """A frontier chosen on the maps of ``stamp`` (ns): its pose on ``/esc/frontier``
        (unless ``publish_pose`` is False: the target poses go there instead), the scored
        candidates and their markers."""
        pose = convert.pose_stamped_msg(choice.x, choice.y, 0.0, convert.ns_to_time(stamp),
                                        self.config.map_frame)
        if publish_pose:
            self._frontier.publish(pose)
        self._scored.publish(convert.scored_frontiers_msg(choice, pose.header,
                                                          self.config.solver))
        self._markers.publish(convert.scored_frontier_markers(choice, pose.header))

    def target(self, x: float, y: float, yaw: float, stamp: Any) -> Any:
        """A target pose (m, m, rad in ``map_frame``, ``stamp`` a ``builtin_interfaces/Time``)
        for the stack that drives, on ``/esc/frontier``; returns the ``PoseStamped``."""
        pose = convert.pose_stamped_msg(x, y, yaw, stamp, self.config.map_frame)
        self._frontier.publish(pose)
        return pose
