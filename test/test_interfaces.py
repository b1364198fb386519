"""The generated esc_interfaces types: vision_msgs field layout, constants, serialisation."""

from __future__ import annotations

import pytest
from rclpy.serialization import deserialize_message, serialize_message

from esc_interfaces.action import FindObject
from esc_interfaces.msg import (
    Detection2D,
    Detection2DArray,
    Frontier,
    FrontierArray,
    ObjectHypothesisWithPose,
    PriorTable,
    SemanticMap,
    Status,
)
from esc_interfaces.srv import ResetEpisode

pytestmark = pytest.mark.ros  # ROS message types or rclpy at module level


def test_detection_follows_vision_msgs() -> None:
    d = Detection2D()
    assert set(d.get_fields_and_field_types()) == {"header", "results", "bbox", "id"}
    assert set(d.bbox.get_fields_and_field_types()) == {"center", "size_x", "size_y"}
    assert set(d.bbox.center.get_fields_and_field_types()) == {"position", "theta"}
    h = ObjectHypothesisWithPose()
    assert set(h.hypothesis.get_fields_and_field_types()) == {"class_id", "score"}
    assert "pose" in h.get_fields_and_field_types()
    arr = Detection2DArray()
    assert {"header", "detections"} <= set(arr.get_fields_and_field_types())


def test_roundtrip_with_content() -> None:
    arr = Detection2DArray()
    arr.header.frame_id = "camera_color_optical_frame"
    det = Detection2D()
    det.bbox.center.position.x, det.bbox.size_x = 320.5, 40.0
    hyp = ObjectHypothesisWithPose()
    hyp.hypothesis.class_id, hyp.hypothesis.score = "toilet", 0.8
    det.results.append(hyp)
    arr.detections.append(det)
    back = deserialize_message(serialize_message(arr), Detection2DArray)
    assert back == arr


def test_prior_table_constants_and_arrays() -> None:
    assert (PriorTable.KIND_OBJECT, PriorTable.KIND_ROOM) == ("object", "room")
    t = PriorTable(goal="toilet", kind="room", labels=["bathroom"], scores=[0.9])
    assert deserialize_message(serialize_message(t), PriorTable).scores[0] == pytest.approx(0.9)


def test_semantic_map_and_frontiers() -> None:
    s = SemanticMap()
    assert {"info", "objects", "room_labels", "room_ids", "room_confidence"} <= set(
        s.get_fields_and_field_types())
    f = Frontier()
    assert {"id", "position", "size_cells", "path_distance_m", "total_loss", "rule_losses",
            "candidate"} <= set(f.get_fields_and_field_types())
    fa = FrontierArray()
    assert {"rule_names", "chosen_id", "has_choice", "solver", "method"} <= set(
        fa.get_fields_and_field_types())
    assert (Status.OK, Status.WARN, Status.ERROR) == (0, 1, 2)


def test_action_and_service_shapes() -> None:
    assert "object_name" in FindObject.Goal.get_fields_and_field_types()
    assert {"success", "reason", "path_length_m"} <= set(
        FindObject.Result.get_fields_and_field_types())
    assert {"phase", "current_frontier", "path_length_m"} <= set(
        FindObject.Feedback.get_fields_and_field_types())
    assert {"house_seed", "start_x", "start_y", "start_yaw", "goal", "episode_id"} <= set(
        ResetEpisode.Request.get_fields_and_field_types())
