"""The committed sample bag (bags/sample) is a real run that the mcap library reads."""

from __future__ import annotations

from pathlib import Path

import pytest
from helpers import ROOT, decode_with_stored_definitions
from mcap.reader import make_reader

from esc.bag import BagReader, bag_info
from esc.bag.types import typestore

BAG = ROOT / "bags" / "sample"


def test_sample_bag_reads_with_the_mcap_library() -> None:
    files = sorted(p.name for p in BAG.iterdir())
    assert files == ["metadata.yaml", "sample.mcap"]
    assert sum((BAG / f).stat().st_size for f in files) < 20 * 2**20
    counts: dict[str, int] = {}
    with (BAG / "sample.mcap").open("rb") as f:
        reader = make_reader(f)
        schemas = {s.name for s in reader.get_summary().schemas.values()}
        for _schema, channel, _message in reader.iter_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
    assert {"vision_msgs/msg/Detection2DArray", "tf2_msgs/msg/TFMessage",
            "esc_interfaces/msg/DetectionInfo"} <= schemas
    for name in ("/camera/color/image_raw", "/camera/depth/image_raw", "/odom", "/clock",
                 "/esc/map", "/esc/detections/objects", "/tf"):
        assert counts.get(name, 0) > 10, name
    assert counts["/esc/goal"] == 1 and counts["/esc/prior"] == 2
    assert counts["/tf_static"] == 1 and counts["/esc/detections/info"] >= 1
    assert counts.get("/esc/frontier", 0) >= 1  # the planner chose frontiers


def test_sample_bag_decodes_from_its_own_definitions() -> None:
    """Every message decodes with rosbags from the definitions stored in the bag alone."""
    decoded = decode_with_stored_definitions(BAG)
    assert sum(decoded.values()) == sum(t.count for t in bag_info(BAG).topics) > 500


@pytest.mark.ros
def test_sample_bag_tf_gives_the_camera_pose_of_each_frame() -> None:
    """The recorded TF tree, composed by hand, puts the camera 0.88 m up on the robot."""
    from esc.ros import convert

    store = typestore()
    with BagReader(BAG) as r:
        static = [store.deserialize_cdr(m.data, m.msgtype) for m in r.messages(["/tf_static"])]
        dynamic = [store.deserialize_cdr(m.data, m.msgtype) for m in r.messages(["/tf"])]
    edges = {(t.header.frame_id, t.child_frame_id): convert.transform_to_matrix(t)
             for t in static[0].transforms}
    assert set(edges) == {("map", "odom"), ("base_link", "camera_link"),
                          ("camera_link", "camera_color_optical_frame")}
    [odom_base] = dynamic[-1].transforms
    assert (odom_base.header.frame_id, odom_base.child_frame_id) == ("odom", "base_link")
    cam = (edges[("map", "odom")] @ convert.transform_to_matrix(odom_base)
           @ edges[("base_link", "camera_link")]
           @ edges[("camera_link", "camera_color_optical_frame")])
    assert abs(cam[2, 3] - 0.88) < 1e-9
    assert abs(cam[2, 2]) < 1e-9  # the optical axis is level


def test_sample_bag_images_decode() -> None:
    store = typestore()
    with BagReader(BAG) as r:
        msg = next(r.messages(["/camera/color/image_raw"]))
    img = store.deserialize_cdr(msg.data, msg.msgtype)
    assert (img.width, img.height, img.encoding) == (320, 240, "rgb8")
    assert len(img.data) == img.step * img.height
    info = bag_info(BAG)
    assert info.compression == "zstd" and info.duration_s > 10


def test_demo_picture_from_the_sample_bag(tmp_path: Path) -> None:
    """``esc demo``'s report reads a bag with vision_msgs detections and TF (it once failed on
    the vision_msgs type) and draws its picture."""
    from esc.demo import report

    result = report(BAG, tmp_path, {"goal": "toilet", "nodes": {}, "status": {}})
    assert (tmp_path / "demo.png").stat().st_size > 10_000
    assert result["steps"] > 50 and result["topic_counts"]["/esc/detections/objects"] > 10


def test_a_bag_recorded_before_a_message_gained_fields_still_decodes() -> None:
    """bags/sample was recorded before SemanticMap gained ``sight_blocked`` and ObjectInstance
    ``cells`` (issue 32): its reader's typestore decodes it with the definitions it stored."""
    with BagReader(BAG) as reader:
        store = reader.typestore()
        maps = [store.deserialize_cdr(m.data, m.msgtype)
                for m in reader.messages(["/esc/semantic_map"])]
    assert maps and maps[-1].objects
    assert not hasattr(maps[-1], "sight_blocked") and not hasattr(maps[-1].objects[0], "cells")
