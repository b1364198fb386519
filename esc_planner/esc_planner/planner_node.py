"""planner_node: picks frontiers with soft commonsense constraints and drives the robot.

Subscribes ``/esc/map``, ``/esc/semantic_map``, ``/esc/frontiers`` (from mapping_node),
``/esc/prior``, ``/odom``, ``/esc/goal``, ``/esc/detections/objects`` and
``/camera/camera_info`` (a goal detected beyond the depth range gives a bearing). Publishes
``/cmd_vel``, ``/esc/frontier`` (the chosen frontier, ``PoseStamped`` in ``map``, on every new
choice), the scored frontiers on ``/esc/frontiers`` (each candidate's total loss and the
contribution of each rule) with markers, and ``/esc/status``. Serves the ``find_object``
action (``esc_interfaces/action/FindObject``): goal name in, feedback every step, result when
the robot stops; cancelling stops the robot.

One observation, one answer: the node acts on stamp t once the odometry and the three maps
of t are here (mapping publishes a frame's maps after fusing its detections), so a lockstep
run takes the same decisions as ``esc eval --graph inproc``. The policy itself is
:mod:`esc.planner.policy`. Stale, empty or inconsistent inputs are logged and answered with a
zero Twist; the node recovers when good data returns.
"""

from __future__ import annotations

import zlib
from collections import OrderedDict
from typing import Any

from geometry_msgs.msg import PoseStamped, Twist
from nav_msgs.msg import OccupancyGrid, Odometry
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.node import Node
from rclpy.task import Future
from sensor_msgs.msg import CameraInfo
from std_msgs.msg import String
from visualization_msgs.msg import Marker, MarkerArray

from esc.perception.prompts import normalise_phrase
from esc.planner.config import PlannerConfig
from esc.planner.policy import Action, Agent, FrontierChoice
from esc.planner.view import far_goal_bearing
from esc.ros import convert
from esc.ros.node import run
from esc.ros.params import declare_config
from esc.ros.qos import pub_qos, sub_qos
from esc.ros.status import StatusReporter
from esc_interfaces.action import FindObject
from esc_interfaces.msg import Detection2DArray, FrontierArray, PriorTable, SemanticMap
from esc_interfaces.msg import Frontier as FrontierMsg

KEEP = 8  # messages kept per topic while waiting for the others of the same stamp
NEEDS_PRIOR = ("esc", "esc-object", "esc-room")


class PlannerNode(Node):
    """The navigation policy."""

    def __init__(self, **kwargs: Any) -> None:
        """Build the node; ``kwargs`` go to ``rclpy.node.Node`` (context, overrides)."""
        super().__init__("planner_node", **kwargs)
        self.config = declare_config(self, PlannerConfig)
        self.status = StatusReporter(self)
        self.goal = ""
        self.priors: dict[str, PriorTable] = {}
        self.agent: Agent | None = None
        self.done = False
        self.last_action: Action | None = None
        self.path_length_m = 0.0
        self.pose: tuple[float, float, float] | None = None
        self._fx_cx: tuple[float, float] | None = None
        self._answered = -1
        self._odom: OrderedDict[int, tuple[float, float, float]] = OrderedDict()
        self._maps: OrderedDict[int, OccupancyGrid] = OrderedDict()
        self._sems: OrderedDict[int, SemanticMap] = OrderedDict()
        self._fronts: OrderedDict[int, FrontierArray] = OrderedDict()
        self._dets: OrderedDict[int, Detection2DArray] = OrderedDict()
        self._result: Future | None = None
        self._pub_cmd = self.create_publisher(Twist, "/cmd_vel", pub_qos("/cmd_vel"))
        self._pub_frontier = self.create_publisher(PoseStamped, "/esc/frontier",
                                                   pub_qos("/esc/frontier"))
        self._pub_scored = self.create_publisher(FrontierArray, "/esc/frontiers",
                                                 pub_qos("/esc/frontiers"))
        self._pub_markers = self.create_publisher(MarkerArray, "/esc/frontiers/markers",
                                                  pub_qos("/esc/frontiers/markers"))
        self._pub_goal = self.create_publisher(String, "/esc/goal", pub_qos("/esc/goal"))
        self.create_subscription(String, "/esc/goal", self._on_goal, sub_qos("/esc/goal"))
        self.create_subscription(PriorTable, "/esc/prior", self._on_prior, sub_qos("/esc/prior"))
        self.create_subscription(OccupancyGrid, "/esc/map", self._on_map, sub_qos("/esc/map"))
        self.create_subscription(SemanticMap, "/esc/semantic_map", self._on_semantic,
                                 sub_qos("/esc/semantic_map"))
        self.create_subscription(FrontierArray, "/esc/frontiers", self._on_frontiers,
                                 sub_qos("/esc/frontiers"))
        self.create_subscription(Odometry, "/odom", self._on_odom, sub_qos("/odom"))
        self.create_subscription(Detection2DArray, "/esc/detections/objects", self._on_dets,
                                 sub_qos("/esc/detections/objects"))
        self.create_subscription(CameraInfo, "/camera/camera_info", self._on_info,
                                 sub_qos("/camera/camera_info"))
        self._action = ActionServer(self, FindObject, "find_object", self._execute,
                                    goal_callback=self._accept, cancel_callback=self._cancel)
        self.status.ok(f"method {self.config.method}, solver {self.config.solver}; "
                       "waiting for a goal", phase="idle")

    # -- goal and priors -------------------------------------------------------------------
    def _on_goal(self, msg: String) -> None:
        goal = normalise_phrase(msg.data)
        if not goal or len(goal) > 100:
            self.status.error(f"ignored goal {msg.data[:40]!r}: empty or too long")
            return
        if goal == self.goal and not self.done:
            return
        self.goal, self.agent, self.done = goal, None, False
        self.priors = {k: v for k, v in self.priors.items() if v.goal == goal}
        self.path_length_m, self.last_action = 0.0, None
        for buf in (self._maps, self._sems, self._fronts, self._dets, self._odom):
            buf.clear()
        self._answered = -1  # a new episode's stamps may start again from 0
        self.status.ok(f"goal {goal!r}: looking around", phase="look_around")

    def _on_prior(self, msg: PriorTable) -> None:
        if len(msg.labels) != len(msg.scores) or not all(
                0.0 <= s <= 1.0 for s in msg.scores):
            self.status.error(f"ignored a {msg.kind} prior: labels and scores disagree or a "
                              "score is outside [0, 1]")
            return
        self.priors[msg.kind] = msg
        self._try_act()

    # -- inputs ------------------------------------------------------------------------------
    @staticmethod
    def _keep(buf: OrderedDict[int, Any], key: int, value: Any) -> None:
        buf[key] = value
        while len(buf) > KEEP:
            buf.popitem(last=False)

    def _on_info(self, msg: CameraInfo) -> None:
        try:
            k = convert.intrinsics_from_msg(msg)
        except convert.ConversionError:
            return
        self._fx_cx = (k.fx, k.cx)

    def _on_map(self, msg: OccupancyGrid) -> None:
        self._keep(self._maps, convert.time_to_ns(msg.header.stamp), msg)
        self._try_act()

    def _on_semantic(self, msg: SemanticMap) -> None:
        self._keep(self._sems, convert.time_to_ns(msg.header.stamp), msg)
        self._try_act()

    def _on_frontiers(self, msg: FrontierArray) -> None:
        if msg.method:  # our own scored republication
            return
        self._keep(self._fronts, convert.time_to_ns(msg.header.stamp), msg)
        self._try_act()

    def _on_dets(self, msg: Detection2DArray) -> None:
        self._keep(self._dets, convert.time_to_ns(msg.header.stamp), msg)

    def _on_odom(self, msg: Odometry) -> None:
        try:
            pose = convert.odometry_to_pose2d(msg)
        except convert.ConversionError as exc:
            self.status.error(f"ignored odometry: {exc}")
            return
        self.pose = pose
        self._keep(self._odom, convert.time_to_ns(msg.header.stamp), pose)
        self._try_act()

    # -- acting ------------------------------------------------------------------------------
    def _try_act(self) -> None:
        """Answer the newest observation whose odometry and maps are all here."""
        if not self.goal or self.done:
            return
        ready = [t for t in self._odom if t > self._answered and t in self._maps
                 and t in self._sems and t in self._fronts]
        if not ready:
            return
        stamp = max(ready)
        if self.agent is None and not self._make_agent():
            return
        pose = self._odom[stamp]
        try:
            view = convert.planner_view(self._maps[stamp], self._sems[stamp],
                                        self._fronts[stamp])
        except convert.ConversionError as exc:  # not answered: a re-sent frame gets a new try
            self.status.error(f"inconsistent maps at this step ({exc}): holding still")
            self._pub_cmd.publish(Twist())
            return
        bearing = None
        if stamp in self._dets and self._fx_cx is not None:
            bearing = far_goal_bearing(convert.detections_from_msg(self._dets[stamp]),
                                       self.goal, *self._fx_cx)
        assert self.agent is not None
        try:
            action = self.agent.step(pose, view, bearing)
        except Exception as exc:
            self.status.error(f"policy failed ({type(exc).__name__}: {exc}): holding still")
            self._pub_cmd.publish(Twist())
            return
        self._answered = stamp
        self._apply(action, stamp)

    def _make_agent(self) -> bool:
        c = self.config
        if c.method in NEEDS_PRIOR and not {"object", "room"} <= {
                k for k, v in self.priors.items() if v.goal == self.goal}:
            self.status.warn(f"waiting for the prior tables of {self.goal!r}",
                             phase="waiting_prior")
            return False
        obj = self.priors.get("object")
        room = self.priors.get("room")
        self.agent = Agent(c, self.goal,
                           dict(zip(obj.labels, obj.scores, strict=True)) if obj else {},
                           dict(zip(room.labels, room.scores, strict=True)) if room else {},
                           seed=zlib.crc32(self.goal.encode()) ^ c.seed)
        return True

    def _apply(self, action: Action, stamp: int) -> None:
        c = self.config
        self.last_action = action
        if action.choice is not None:
            self._publish_choice(action.choice, stamp)
        if action.stop:
            self.done = True
            self._pub_cmd.publish(Twist())
            self.status.ok(f"STOP: {action.reason}", phase="done")
            if self._result is not None and not self._result.done():
                self._result.set_result(action)
            return
        cmd = Twist()
        cmd.linear.x = float(action.forward_m / c.control_period_s)
        cmd.angular.z = float(action.turn_rad / c.control_period_s)
        self.path_length_m += abs(action.forward_m)
        self._pub_cmd.publish(cmd)
        if self.agent is not None and self.agent.state.steps == 13:
            self.status.ok("look-around done: exploring", phase="explore")

    def _publish_choice(self, choice: FrontierChoice, stamp: int) -> None:
        header_stamp = convert.ns_to_time(stamp)
        pose = PoseStamped()
        pose.header.stamp, pose.header.frame_id = header_stamp, "map"
        pose.pose.position.x, pose.pose.position.y = float(choice.x), float(choice.y)
        pose.pose.orientation.w = 1.0
        self._pub_frontier.publish(pose)
        arr = FrontierArray()
        arr.header = pose.header
        names = sorted({n for cand in choice.candidates for n in cand["rules"]})
        arr.rule_names = names
        arr.method, arr.solver = choice.method, self.config.solver
        arr.has_choice, arr.chosen_id = True, int(choice.index)
        markers = MarkerArray()
        clear = Marker()
        clear.header, clear.action = pose.header, Marker.DELETEALL
        markers.markers.append(clear)
        for i, cand in enumerate(choice.candidates):
            m = FrontierMsg()
            m.id = i
            m.position.x, m.position.y = float(cand["x"]), float(cand["y"])
            m.path_distance_m = float(cand["path_m"])
            m.candidate = True
            m.total_loss = float(cand["loss"])
            m.rule_losses = [float(cand["rules"].get(n, 0.0)) for n in names]
            arr.frontiers.append(m)
            mk = Marker()
            mk.header, mk.ns, mk.id = pose.header, "scored_frontiers", i
            mk.type, mk.action = Marker.SPHERE, Marker.ADD
            mk.pose.position.x, mk.pose.position.y = float(cand["x"]), float(cand["y"])
            mk.pose.orientation.w = 1.0
            mk.scale.x = mk.scale.y = mk.scale.z = 0.5 if i == choice.index else 0.25
            mk.color.a = 1.0
            mk.color.g = 1.0 if i == choice.index else 0.4
            mk.color.r = 0.0 if i == choice.index else 1.0
            markers.markers.append(mk)
        self._pub_scored.publish(arr)
        self._pub_markers.publish(markers)
        self.status.ok(f"frontier ({choice.x:.2f}, {choice.y:.2f}) of {len(choice.candidates)}"
                       f" (loss {choice.loss:.3f})", phase="explore")

    # -- FindObject --------------------------------------------------------------------------
    def _accept(self, request: Any) -> GoalResponse:
        if not normalise_phrase(request.object_name):
            return GoalResponse.REJECT
        return GoalResponse.ACCEPT

    def _cancel(self, _handle: Any) -> CancelResponse:
        return CancelResponse.ACCEPT

    async def _execute(self, handle: Any) -> Any:
        name = normalise_phrase(handle.request.object_name)
        self._pub_goal.publish(String(data=name))
        self._on_goal(String(data=name))
        self._result = Future()
        result = FindObject.Result()
        while not self._result.done():
            if handle.is_cancel_requested:
                self.done = True
                self._pub_cmd.publish(Twist())
                self.status.ok("find_object cancelled: stopped", phase="done")
                handle.canceled()
                result.success, result.reason = False, "cancelled"
                result.path_length_m = float(self.path_length_m)
                result.steps = self.agent.state.steps if self.agent else 0
                return result
            fb = FindObject.Feedback()
            fb.phase = self.last_action.phase if self.last_action else "starting"
            fb.path_length_m = float(self.path_length_m)
            fb.steps = self.agent.state.steps if self.agent else 0
            target = self.agent.state.target if self.agent else None
            fb.has_frontier = target is not None
            if target is not None:
                fb.current_frontier.header.frame_id = "map"
                fb.current_frontier.pose.position.x = float(target.xy[0])
                fb.current_frontier.pose.position.y = float(target.xy[1])
            handle.publish_feedback(fb)
            await _sleep(self, 0.2)
        action: Action = self._result.result()
        handle.succeed()
        result.success = action.reason == "at the goal"
        if self.agent is not None and self.agent.state.goal_xy is not None:
            result.goal_detected = True
            result.goal_position.x, result.goal_position.y = (
                float(v) for v in self.agent.state.goal_xy)
        result.reason = action.reason
        result.path_length_m = float(self.path_length_m)
        result.steps = self.agent.state.steps if self.agent else 0
        return result


async def _sleep(node: Node, seconds: float) -> None:
    """Yield to the executor for ``seconds`` (wall time) inside a coroutine callback."""
    fut: Future = Future()
    timer = node.create_timer(seconds, lambda: fut.done() or fut.set_result(True))
    try:
        await fut
    finally:
        node.destroy_timer(timer)


def main(args: list[str] | None = None) -> int:
    """``ros2 run esc_planner planner_node``."""
    return run(PlannerNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
