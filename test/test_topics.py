"""The topic table: names, types and QoS rules, and the doc that lists them."""

from __future__ import annotations

from helpers import ROOT

from esc import topics
from esc.topics import Durability, Reliability


def test_names_are_absolute_and_unique() -> None:
    names = topics.graph_topic_names()
    assert len(names) == len(set(names))
    assert all(n.startswith("/") for n in names)


def test_issue_topics_present_with_types() -> None:
    expected = {
        "/camera/color/image_raw": "sensor_msgs/msg/Image",
        "/camera/depth/image_raw": "sensor_msgs/msg/Image",
        "/camera/camera_info": "sensor_msgs/msg/CameraInfo",
        "/odom": "nav_msgs/msg/Odometry",
        "/clock": "rosgraph_msgs/msg/Clock",
        "/cmd_vel": "geometry_msgs/msg/Twist",
        "/esc/goal": "std_msgs/msg/String",
        "/esc/detections/objects": topics.DETECTIONS_TYPE,
        "/esc/detections/rooms": topics.DETECTIONS_TYPE,
        "/esc/detections/info": "esc_interfaces/msg/DetectionInfo",
        "/tf": "tf2_msgs/msg/TFMessage",
        "/tf_static": "tf2_msgs/msg/TFMessage",
        "/esc/map": "nav_msgs/msg/OccupancyGrid",
        "/esc/semantic_map": "esc_interfaces/msg/SemanticMap",
        "/esc/prior": "esc_interfaces/msg/PriorTable",
        "/esc/frontiers": "esc_interfaces/msg/FrontierArray",
        "/esc/frontiers/markers": "visualization_msgs/msg/MarkerArray",
        "/esc/frontiers/scored": "esc_interfaces/msg/FrontierArray",
        "/esc/frontiers/scored/markers": "visualization_msgs/msg/MarkerArray",
        "/esc/frontier": "geometry_msgs/msg/PoseStamped",
    }
    for name, type_ in expected.items():
        assert topics.topic(name).type == type_


def test_latched_state_and_sensor_streams() -> None:
    for name in ("/esc/goal", "/esc/map", "/esc/semantic_map", "/esc/prior", "/esc/frontier"):
        spec = topics.topic(name)
        assert spec.latched and spec.publisher.reliability is Reliability.RELIABLE
    # Both prior tables (object and room) survive for a late subscriber.
    assert topics.topic("/esc/prior").publisher.depth >= 2
    for name in ("/camera/color/image_raw", "/camera/depth/image_raw"):
        spec = topics.topic(name)
        assert spec.subscriber.reliability is Reliability.BEST_EFFORT
        assert spec.publisher.reliability is Reliability.RELIABLE  # recorder loses nothing
        assert spec.publisher.durability is Durability.VOLATILE


def test_unknown_topic_is_a_clear_error() -> None:
    import pytest

    with pytest.raises(KeyError, match="not a topic of the esc graph"):
        topics.topic("/nope")


def test_docs_list_the_table_as_it_is() -> None:
    doc = (ROOT / "docs" / "topics.md").read_text()
    assert topics.markdown_table() in doc, "regenerate docs/topics.md: esc info --topics"


def test_foxglove_layout_names_only_graph_topics_and_frames() -> None:
    import json

    from esc.frames import BASE_FRAME, MAP_FRAME

    layout = json.loads((ROOT / "docs" / "foxglove" / "esc.layout.json").read_text())
    panels = layout["configById"]

    def leaves(node: object) -> list[str]:
        if isinstance(node, str):
            return [node]
        assert isinstance(node, dict)
        return leaves(node["first"]) + leaves(node["second"])

    assert sorted(leaves(layout["layout"])) == sorted(panels)
    named: set[str] = set()
    for pid, cfg in panels.items():
        named |= {t for t in cfg.get("topics", {}) if cfg["topics"][t].get("visible", True)}
        if "imageMode" in cfg and "imageTopic" in cfg["imageMode"]:
            named.add(cfg["imageMode"]["imageTopic"])
        if "topicPath" in cfg:
            named.add(cfg["topicPath"].split(".")[0])
        assert pid.split("!")[0] in ("3D", "Image", "RawMessages"), pid
    graph = set(topics.graph_topic_names())
    assert named and named <= graph, named - graph
    assert {"/esc/map", "/esc/frontiers/markers", "/camera/color/image_raw",
            "/esc/status"} <= named
    three_d = panels["3D!esc-map"]
    assert three_d["followTf"] == BASE_FRAME and three_d["layers"]["grid"]["frameId"] == \
        MAP_FRAME


RVIZ_TYPES = {  # the message type each RViz display class subscribes to
    "rviz_default_plugins/Map": "nav_msgs/msg/OccupancyGrid",
    "rviz_default_plugins/MarkerArray": "visualization_msgs/msg/MarkerArray",
    "rviz_default_plugins/Pose": "geometry_msgs/msg/PoseStamped",
    "rviz_default_plugins/Odometry": "nav_msgs/msg/Odometry",
    "rviz_default_plugins/Image": "sensor_msgs/msg/Image",
}


def test_rviz_config_names_graph_topics_with_their_types_and_a_matching_qos() -> None:
    import yaml

    from esc.frames import BASE_FRAME, MAP_FRAME

    cfg = yaml.safe_load((ROOT / "src/esc_bringup/config/esc.rviz").read_text())
    manager = cfg["Visualization Manager"]
    assert manager["Global Options"]["Fixed Frame"] == MAP_FRAME
    assert manager["Views"]["Current"]["Target Frame"] == BASE_FRAME
    shown: dict[str, str] = {}
    for display in manager["Displays"]:
        if "Topic" not in display:
            assert display["Class"] in ("rviz_default_plugins/Grid", "rviz_default_plugins/TF")
            continue
        name, cls = display["Topic"]["Value"], display["Class"]
        spec = topics.topic(name)  # a KeyError names a topic that is not the graph's
        assert RVIZ_TYPES[cls] == spec.type, (name, cls)
        # A reliable or transient-local reader matches only a writer that offers as much.
        qos = display["Topic"]
        if qos["Reliability Policy"] == "Reliable":
            assert spec.publisher.reliability is Reliability.RELIABLE, name
        if qos["Durability Policy"] == "Transient Local":
            assert spec.publisher.durability is Durability.TRANSIENT_LOCAL, name
        shown[name] = cls
    assert {"/esc/map", "/esc/semantic_map/markers", "/esc/frontiers/markers",
            "/esc/frontiers/scored/markers", "/esc/frontier",
            "/camera/color/image_raw"} <= set(shown)
    assert any(d["Class"] == "rviz_default_plugins/TF" for d in manager["Displays"])
