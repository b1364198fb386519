"""The graph's topics, their types and their QoS, written down in one place.

Every node, the launcher, the recorder and the docs read this table; nothing else hard-codes
a topic name or a QoS. :mod:`esc.ros.qos` turns a :class:`QosSpec` into an rclpy profile.

QoS rules of thumb used here (see ``docs/topics.md`` for the table with reasons):

* Camera streams are *published* reliable with a short history and *subscribed* best effort
  with depth 1: a busy node finds only the newest frame waiting (live operation never queues
  up). A best-effort subscriber matches reliable and best-effort publishers alike, so the nodes
  also work with real camera drivers; a reliable publisher lets the recorder (which subscribes
  reliable where the publisher offers it) lose nothing.
* Latched state (maps, priors, goal, the chosen frontier) is reliable + transient local so a
  late subscriber gets the latest value at once (navigation2's map convention).
* Streams where every message matters (odometry, commands, detections) are reliable, volatile.
"""

from __future__ import annotations

import importlib.util
from dataclasses import dataclass
from enum import StrEnum


class Reliability(StrEnum):
    """DDS reliability kind."""

    RELIABLE = "reliable"
    BEST_EFFORT = "best_effort"


class Durability(StrEnum):
    """DDS durability kind."""

    VOLATILE = "volatile"
    TRANSIENT_LOCAL = "transient_local"


@dataclass(frozen=True)
class QosSpec:
    """A keep-last QoS profile.

    :param reliability: reliable or best effort.
    :param durability: volatile or transient local (latched).
    :param depth: history depth (messages kept per writer/reader).
    """

    reliability: Reliability
    durability: Durability
    depth: int

    def __post_init__(self) -> None:
        if self.depth < 1:
            raise ValueError(f"QoS depth must be >= 1, got {self.depth}")


SENSOR_PUB = QosSpec(Reliability.RELIABLE, Durability.VOLATILE, 5)
# Depth 1: a busy node finds only the newest frame waiting, never a queue of stale ones.
SENSOR_SUB = QosSpec(Reliability.BEST_EFFORT, Durability.VOLATILE, 1)
# Depth frames: every one reaches mapping (kept for the detections of its stamp, which come
# later); taking one in is cheap, and only the newest is mapped.
DEPTH_SUB = QosSpec(Reliability.BEST_EFFORT, Durability.VOLATILE, 10)
STREAM = QosSpec(Reliability.RELIABLE, Durability.VOLATILE, 10)
LATCHED = QosSpec(Reliability.RELIABLE, Durability.TRANSIENT_LOCAL, 1)
# Two prior tables (object and room) share /esc/prior: keep both for late subscribers.
LATCHED_PRIOR = QosSpec(Reliability.RELIABLE, Durability.TRANSIENT_LOCAL, 2)
# Durability is per writer: each node keeps its own last lines for late subscribers.
STATUS = QosSpec(Reliability.RELIABLE, Durability.TRANSIENT_LOCAL, 10)
# tf2_ros's own profiles: /tf reliable, volatile, depth 100; /tf_static latched (its
# StaticTransformBroadcaster publishes with depth 1, its listener asks for depth 100).
TF = QosSpec(Reliability.RELIABLE, Durability.VOLATILE, 100)
TF_STATIC_PUB = QosSpec(Reliability.RELIABLE, Durability.TRANSIENT_LOCAL, 1)
TF_STATIC_SUB = QosSpec(Reliability.RELIABLE, Durability.TRANSIENT_LOCAL, 100)


def type_installed(type_name: str) -> bool:
    """True when the Python package of a ROS type (``pkg/msg/Name``) can be imported here.

    tf2_msgs and vision_msgs have no PyPI wheel: they come from a ROS 2 install or from the
    vendor build of ``scripts/setup.sh``.
    """
    try:
        return importlib.util.find_spec(type_name.split("/")[0]) is not None
    except ImportError:
        return False


# Detections use vision_msgs' standard type when it is installed; without it, our copy of
# its layout (esc_interfaces/Detection2DArray: same fields, so the same conversion code).
DETECTIONS_TYPE = ("vision_msgs/msg/Detection2DArray"
                   if type_installed("vision_msgs/msg/Detection2DArray")
                   else "esc_interfaces/msg/Detection2DArray")


@dataclass(frozen=True)
class TopicSpec:
    """One topic of the graph.

    :param name: absolute topic name.
    :param type: ROS type name, ``pkg/msg/Name``.
    :param publisher: QoS the graph's publishers offer.
    :param subscriber: QoS the graph's subscribers request.
    :param publishers: nodes (executable names) that publish it.
    :param reason: why this QoS.
    """

    name: str
    type: str
    publisher: QosSpec
    subscriber: QosSpec
    publishers: tuple[str, ...]
    reason: str

    @property
    def latched(self) -> bool:
        """True when late subscribers get the last message (transient local)."""
        return self.publisher.durability is Durability.TRANSIENT_LOCAL


def _t(
    name: str,
    type_: str,
    pub: QosSpec,
    publishers: tuple[str, ...],
    reason: str,
    sub: QosSpec | None = None,
) -> TopicSpec:
    return TopicSpec(name, type_, pub, sub or pub, publishers, reason)


SIM = ("sim_bridge_node",)
TOPICS: tuple[TopicSpec, ...] = (
    _t("/camera/color/image_raw", "sensor_msgs/msg/Image", SENSOR_PUB, SIM,
       "Large and periodic: subscribers take the newest frame and may drop late ones; the "
       "reliable publisher lets a reliable recorder keep every frame.", SENSOR_SUB),
    _t("/camera/depth/image_raw", "sensor_msgs/msg/Image", SENSOR_PUB, SIM,
       "As the colour image (32FC1, metres), but every frame reaches mapping: it keeps each "
       "for the detections of its stamp, which come later, and maps only the newest.",
       DEPTH_SUB),
    _t("/camera/camera_info", "sensor_msgs/msg/CameraInfo", SENSOR_PUB, SIM,
       "Sent with every frame, as camera drivers do.", SENSOR_SUB),
    _t("/odom", "nav_msgs/msg/Odometry", STREAM, SIM,
       "Every pose matters for mapping; small messages."),
    _t("/clock", "rosgraph_msgs/msg/Clock", STREAM, ("sim_bridge_node", "esc bag play"),
       "Simulated time; reliable so lockstep never misses a tick (best-effort subscribers, "
       "as rclpy's time source uses, still match)."),
    _t("/cmd_vel", "geometry_msgs/msg/Twist", STREAM, ("planner_node",),
       "Every command is one control step in lockstep mode."),
    _t("/esc/action", "esc_interfaces/msg/NavAction", STREAM, ("planner_node",),
       "The benchmark's discrete actions (action_space discrete): each one is one step."),
    _t("/esc/goal", "std_msgs/msg/String", LATCHED,
       ("esc launch", "user", "planner_node (find_object action)"),
       "The current goal; a node that starts later must still get it."),
    _t("/tf", "tf2_msgs/msg/TFMessage", TF, SIM,
       "odom -> base_link and base_link -> camera_link (the mount, tilted by LOOK_UP/DOWN) "
       "at every step (REP-105); tf2_ros's own QoS. On a robot: its odometry, localisation "
       "and robot_state_publisher publish it."),
    _t("/tf_static", "tf2_msgs/msg/TFMessage", TF_STATIC_PUB, SIM,
       "map -> odom (identity in the simulator), camera_link -> camera_color_optical_frame "
       "(REP-103); latched as tf2_ros does.",
       TF_STATIC_SUB),
    _t("/esc/detections/objects", DETECTIONS_TYPE, STREAM,
       ("perception_node",), "One array per frame (vision_msgs: class id = the phrase, "
       "score); each feeds the semantic map."),
    _t("/esc/detections/rooms", DETECTIONS_TYPE, STREAM,
       ("perception_node",), "One array per frame; each feeds the room map."),
    _t("/esc/detections/info", "esc_interfaces/msg/DetectionInfo", LATCHED,
       ("perception_node",), "What the detections mean: prompt phrases, backend, model; "
       "changes with the goal, latched for late subscribers."),
    _t("/esc/map", "nav_msgs/msg/OccupancyGrid", LATCHED, ("mapping_node",),
       "Latest map for late subscribers (RViz, planner restarts), as nav2's map_server."),
    _t("/esc/semantic_map", "esc_interfaces/msg/SemanticMap", LATCHED, ("mapping_node",),
       "Latest semantic map, latched like the navigation map."),
    _t("/esc/prior", "esc_interfaces/msg/PriorTable", LATCHED_PRIOR, ("reasoning_node",),
       "Object and room tables of the current goal (depth 2: both) for a planner that starts "
       "later."),
    _t("/esc/frontiers", "esc_interfaces/msg/FrontierArray", LATCHED, ("mapping_node",),
       "Latest frontiers with their path distances, for the planner and late subscribers."),
    _t("/esc/frontiers/markers", "visualization_msgs/msg/MarkerArray", LATCHED,
       ("mapping_node",), "RViz view of the latest frontiers (namespace frontiers)."),
    _t("/esc/semantic_map/markers", "visualization_msgs/msg/MarkerArray", LATCHED,
       ("mapping_node",), "RViz view of the latest semantic map (namespaces objects, "
       "object_labels, rooms, room_labels)."),
    _t("/esc/frontiers/scored", "esc_interfaces/msg/FrontierArray", LATCHED, ("planner_node",),
       "The candidates of the last frontier choice with each one's total loss and the "
       "contribution of each rule."),
    _t("/esc/frontiers/scored/markers", "visualization_msgs/msg/MarkerArray", LATCHED,
       ("planner_node",), "RViz view of the last choice (namespace scored_frontiers)."),
    _t("/esc/frontier", "geometry_msgs/msg/PoseStamped", LATCHED, ("planner_node",),
       "The frontier the planner chose; other stacks that subscribe late get the current one."),
    _t("/sim/semantic/instances", "sensor_msgs/msg/Image", SENSOR_PUB, SIM,
       "Per-pixel instance ids (32SC1) of the simulator's semantic sensor, like a camera "
       "stream; only the simulated detector reads it.", SENSOR_SUB),
    _t("/sim/semantic/instance_table", "esc_interfaces/msg/InstanceTable", LATCHED, SIM,
       "What each instance id is (category, room); changes only with the house."),
    _t("/sim/episode_metrics", "esc_interfaces/msg/EpisodeMetrics", LATCHED, SIM,
       "Metrics of the last finished episode, for an evaluator that asks after the end."),
    _t("/esc/status", "esc_interfaces/msg/Status", STATUS,
       ("perception_node", "mapping_node", "reasoning_node", "planner_node", "sim_bridge_node"),
       "Health and phase lines from every node; none may be lost, and a supervisor that joins "
       "late still gets each node's last 10 lines (transient local is kept per publisher)."),
)

_BY_NAME = {t.name: t for t in TOPICS}


def topic(name: str) -> TopicSpec:
    """Return the spec of a graph topic.

    :param name: absolute topic name, e.g. ``/esc/map``.
    :raises KeyError: when the topic is not part of the graph.
    """
    try:
        return _BY_NAME[name]
    except KeyError:
        raise KeyError(f"{name!r} is not a topic of the esc graph") from None


def graph_topic_names() -> list[str]:
    """All topic names of the graph, in table order."""
    return [t.name for t in TOPICS]


def markdown_table() -> str:
    """The topic table in Markdown, as it appears in ``docs/topics.md`` (the same on every
    install: detections are listed with vision_msgs' type)."""

    def fmt(q: QosSpec) -> str:
        return f"{q.reliability.value}, {q.durability.value}, depth {q.depth}"

    rows = [
        "| topic | type | publisher QoS | subscriber QoS | published by | why |",
        "|---|---|---|---|---|---|",
    ]
    for t in TOPICS:
        shown = "vision_msgs/msg/Detection2DArray" if t.type == DETECTIONS_TYPE else t.type
        rows.append(
            f"| `{t.name}` | `{shown}` | {fmt(t.publisher)} | {fmt(t.subscriber)} | "
            f"{', '.join(t.publishers)} | {t.reason} |"
        )
    return "\n".join(rows)
