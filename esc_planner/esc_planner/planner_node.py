"""planner_node: picks frontiers with soft commonsense constraints and drives the robot.

Subscribes ``/esc/map``, ``/esc/semantic_map``, ``/esc/frontiers``, ``/esc/prior``, ``/odom``
and ``/esc/goal``; publishes ``/cmd_vel``, ``/esc/frontier`` (the chosen frontier, a
``PoseStamped`` in ``map``), scored ``/esc/frontiers`` with markers, and ``/esc/status``.

Built so far: the look-around of algorithm 1 (a full turn in 30 degree steps when a goal
arrives). Frontier selection is not built yet: after the turn the robot holds still and the
node reports this on ``/esc/status``.
"""

from __future__ import annotations

import math
from typing import Any

from geometry_msgs.msg import PoseStamped, Twist
from nav_msgs.msg import OccupancyGrid, Odometry
from rclpy.node import Node
from std_msgs.msg import String
from visualization_msgs.msg import MarkerArray

from esc.perception.prompts import normalise_phrase
from esc.planner.config import PlannerConfig
from esc.ros import convert
from esc.ros.node import run
from esc.ros.params import declare_config
from esc.ros.qos import pub_qos, sub_qos
from esc.ros.status import StatusReporter
from esc_interfaces.msg import FrontierArray, PriorTable, SemanticMap

LOOK_AROUND_STEP_DEG = 30.0


class PlannerNode(Node):
    """The navigation policy."""

    def __init__(self, **kwargs: Any) -> None:
        """Build the node; ``kwargs`` go to ``rclpy.node.Node`` (context, overrides)."""
        super().__init__("planner_node", **kwargs)
        self.config = declare_config(self, PlannerConfig)
        self.status = StatusReporter(self)
        self.goal = ""
        self.priors: dict[str, PriorTable] = {}
        self.pose: tuple[float, float, float] | None = None
        self._turn_steps_left = 0
        self._steps = 0
        self._last_stamp_ns = -1
        self._pub_cmd = self.create_publisher(Twist, "/cmd_vel", pub_qos("/cmd_vel"))
        self._pub_frontier = self.create_publisher(PoseStamped, "/esc/frontier",
                                                   pub_qos("/esc/frontier"))
        self._pub_scored = self.create_publisher(FrontierArray, "/esc/frontiers",
                                                 pub_qos("/esc/frontiers"))
        self._pub_markers = self.create_publisher(MarkerArray, "/esc/frontiers/markers",
                                                  pub_qos("/esc/frontiers/markers"))
        self.create_subscription(String, "/esc/goal", self._on_goal, sub_qos("/esc/goal"))
        self.create_subscription(PriorTable, "/esc/prior", self._on_prior, sub_qos("/esc/prior"))
        self.create_subscription(OccupancyGrid, "/esc/map", self._on_map, sub_qos("/esc/map"))
        self.create_subscription(SemanticMap, "/esc/semantic_map", self._on_semantic,
                                 sub_qos("/esc/semantic_map"))
        self.create_subscription(FrontierArray, "/esc/frontiers", self._on_frontiers,
                                 sub_qos("/esc/frontiers"))
        self.create_subscription(Odometry, "/odom", self._on_odom, sub_qos("/odom"))
        self.status.ok(f"method {self.config.method}, solver {self.config.solver}; "
                       "waiting for a goal", phase="idle")

    def _on_goal(self, msg: String) -> None:
        goal = normalise_phrase(msg.data)
        if not goal:
            self.status.error("ignored an empty goal")
            return
        self.goal = goal
        self._steps = 0
        self._turn_steps_left = round(360.0 / LOOK_AROUND_STEP_DEG)
        self.status.ok(f"goal {goal!r}: looking around", phase="look_around")

    def _on_prior(self, msg: PriorTable) -> None:
        if msg.goal == self.goal and len(msg.labels) == len(msg.scores):
            self.priors[msg.kind] = msg

    def _on_map(self, msg: OccupancyGrid) -> None:
        try:
            convert.msg_to_grid(msg)
        except convert.ConversionError as exc:
            self.status.error(f"ignored a map: {exc}")

    def _on_semantic(self, msg: SemanticMap) -> None:
        pass

    def _on_frontiers(self, msg: FrontierArray) -> None:
        pass

    def _on_odom(self, msg: Odometry) -> None:
        try:
            self.pose = convert.odometry_to_pose2d(msg)
        except convert.ConversionError as exc:
            self.status.error(f"ignored odometry: {exc}")
            return
        stamp = convert.time_to_ns(msg.header.stamp)
        if stamp == self._last_stamp_ns or not self.goal:
            # Answered already (lockstep re-sends an observation when the answer seems lost),
            # or nothing to do yet: without an answer a lockstep simulator waits, so an
            # episode's steps start with the goal.
            return
        self._last_stamp_ns = stamp
        self._control()

    def _control(self) -> None:
        """Answer one observation (an odometry message) with one command."""
        cmd = Twist()
        if self._turn_steps_left > 0:
            cmd.angular.z = math.radians(LOOK_AROUND_STEP_DEG) / self.config.control_period_s
            self._turn_steps_left -= 1
            if self._turn_steps_left == 0:
                self.status.warn("look-around done; frontier selection is not implemented "
                                 "yet, holding still", phase="holding")
        self._steps += 1
        self._pub_cmd.publish(cmd)


def main(args: list[str] | None = None) -> int:
    """``ros2 run esc_planner planner_node``."""
    return run(PlannerNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
