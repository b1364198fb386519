"""Camera streams that are not the simulator's: best-effort (sensor-data) and reliable
publishers alike, on a RealSense driver's topic names (``esc launch --camera realsense``,
``params/realsense.yaml``), with its frame shape (848x480, depth aligned to colour in 16UC1
millimetres). Real rclpy nodes in their own domain."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from helpers import ROOT, spin_until
from nav_msgs.msg import OccupancyGrid, Odometry
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import CameraInfo, Image

from esc.launch import CAMERAS, camera_remaps, node_argv
from esc.ros.msgtypes import detection_classes

pytestmark = pytest.mark.ros

W, H = 848, 480  # a D435's colour stream and the depth aligned to it
REALSENSE = CAMERAS["realsense"]
PARAMS = ROOT / "src/esc_bringup/params/realsense.yaml"


def _remap_args() -> list[str]:
    args = ["--ros-args", "--params-file", str(PARAMS)]
    for src, dst in camera_remaps("realsense"):
        args += ["-r", f"{src}:={dst}"]
    return args


def _frames(stamp: Any) -> tuple[Image, Image, CameraInfo]:
    colour = Image(height=H, width=W, encoding="rgb8", step=3 * W)
    colour.data = np.full((H, W, 3), 120, np.uint8).tobytes()
    depth = Image(height=H, width=W, encoding="16UC1", step=2 * W)
    d = np.full((H, W), 2000, np.uint16)  # a wall 2 m ahead, in millimetres
    d[:, :40] = 0  # the driver's invalid band at the left edge: 0 = no reading
    depth.data = d.tobytes()
    info = CameraInfo(height=H, width=W, distortion_model="plumb_bob")
    info.k = [615.0, 0.0, 424.0, 0.0, 615.0, 240.0, 0.0, 0.0, 1.0]
    info.p = [615.0, 0.0, 424.0, 0.0, 0.0, 615.0, 240.0, 0.0, 0.0, 0.0, 1.0, 0.0]
    for m in (colour, depth, info):
        m.header.stamp, m.header.frame_id = stamp, "camera_color_optical_frame"
    return colour, depth, info


def test_camera_remaps_reach_every_node_but_the_simulator(tmp_path: Path) -> None:
    from esc.launch import GRAPH

    assert camera_remaps("sim") == []
    with pytest.raises(ValueError, match="expected one of sim, realsense"):
        camera_remaps("kinect")
    spec = next(s for s in GRAPH if s.name == "mapping_node")
    argv = node_argv(spec, [tmp_path / "p.yaml"], remaps=camera_remaps("realsense"))
    assert argv[argv.index("-r") + 1] == ("/camera/camera_info:=/camera/camera/"
                                         "aligned_depth_to_color/camera_info")
    assert set(REALSENSE) == {"/camera/color/image_raw", "/camera/depth/image_raw",
                              "/camera/camera_info"}


@pytest.mark.parametrize("reliability", [ReliabilityPolicy.BEST_EFFORT,
                                         ReliabilityPolicy.RELIABLE],
                         ids=["best_effort", "reliable"])
def test_mapping_and_perception_take_a_realsense_stream(ros_context: Any,
                                                        reliability: ReliabilityPolicy) -> None:
    from esc_mapping.mapping_node import MappingNode
    from esc_perception.perception_node import PerceptionNode

    from esc_interfaces.msg import InstanceTable

    # The robot file's values, but the odometry pose (no robot TF here) and the sim detector
    # (the transformers backend's weights cannot be downloaded here).
    mapping = MappingNode(context=ros_context, cli_args=_remap_args(), parameter_overrides=[
        Parameter("pose_source", value="odom")])
    perception = PerceptionNode(context=ros_context, cli_args=_remap_args(),
                                parameter_overrides=[Parameter("backend", value="sim")])
    assert mapping.config.depth_max_m == 4.0  # realsense.yaml was read
    assert mapping.get_parameter("use_sim_time").value is False
    driver = Node("camera", namespace="camera", context=ros_context)
    qos = QoSProfile(depth=5, reliability=reliability)  # what the driver offers
    pubs = {n: driver.create_publisher(t, REALSENSE[n], qos) for n, t in (
        ("/camera/color/image_raw", Image), ("/camera/depth/image_raw", Image),
        ("/camera/camera_info", CameraInfo))}
    odom_pub = driver.create_publisher(Odometry, "/odom", 10)
    sem_pub = driver.create_publisher(Image, "/sim/semantic/instances", qos)
    table_pub = driver.create_publisher(
        InstanceTable, "/sim/semantic/instance_table",
        QoSProfile(depth=1, durability=1))  # transient local, as the simulator latches it
    maps: list[OccupancyGrid] = []
    dets: list[Any] = []
    probe = Node("probe", context=ros_context)
    probe.create_subscription(OccupancyGrid, "/esc/map", maps.append,
                              QoSProfile(depth=1, durability=1))
    probe.create_subscription(detection_classes()[0], "/esc/detections/objects", dets.append,
                              10)
    ex = SingleThreadedExecutor(context=ros_context)
    for n in (mapping, perception, driver, probe):
        ex.add_node(n)
    try:
        assert spin_until(ex, lambda: all(p.get_subscription_count() for p in pubs.values()),
                          10.0), "the nodes did not subscribe the driver's topics"
        # One room's floor: a table must name an instance (an empty one is refused since
        # issue 31); none of them is in view below.
        table_pub.publish(InstanceTable(house_seed=1, ids=[1000], categories=["floor"],
                                        rooms=["bedroom_1"], room_types=["bedroom"]))
        for k in range(8):
            stamp = driver.get_clock().now().to_msg()
            odom = Odometry()
            odom.header.stamp, odom.header.frame_id, odom.child_frame_id = stamp, "odom", \
                "base_link"
            odom.pose.pose.orientation.w = 1.0
            odom_pub.publish(odom)
            colour, depth, info = _frames(stamp)
            sem = Image(height=H, width=W, encoding="32SC1", step=4 * W)
            sem.data = bytes(4 * W * H)  # no instance in view
            sem.header = colour.header
            pubs["/camera/camera_info"].publish(info)
            pubs["/camera/depth/image_raw"].publish(depth)
            pubs["/camera/color/image_raw"].publish(colour)
            sem_pub.publish(sem)
            spin_until(ex, lambda: False, 0.3)
            if k == 0:
                time.sleep(0.1)
        assert spin_until(ex, lambda: bool(maps) and bool(dets), 20.0), (len(maps), len(dets))
        grid = np.asarray(maps[-1].data, np.int16).reshape(maps[-1].info.height,
                                                           maps[-1].info.width)
        assert (grid == 0).sum() > 100 and (grid == 100).sum() > 10  # free floor, the wall
    finally:
        ex.shutdown()
        for n in (mapping, perception, driver, probe):
            n.destroy_node()
