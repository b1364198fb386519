"""The whole graph as separate processes through ``esc launch``: topics end to end, clean stop."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest
import yaml
from helpers import ROOT, spin_until, telling_lines
from nav_msgs.msg import OccupancyGrid, Odometry
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image

from esc.ros.msgtypes import detection_classes
from esc.ros.qos import sub_qos
from esc.topics import TOPICS, type_installed
from esc_interfaces.msg import (
    FrontierArray,
    InstanceTable,
    PriorTable,
    SemanticMap,
)

pytestmark = pytest.mark.ros  # ROS message types or rclpy at module level


def _graph_pids(domain_id: int) -> list[int]:
    """Processes whose environment names this test's domain (the graph and its children)."""
    pids = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit() or int(d.name) == os.getpid():
            continue
        try:
            env = (d / "environ").read_bytes().split(b"\0")
            stat = (d / "stat").read_text()
        except OSError:
            continue
        if f"ROS_DOMAIN_ID={domain_id}".encode() in env and stat.split(")")[-1].split()[0] != "Z":
            pids.append(int(d.name))
    return pids


def _cmdline(pid: int) -> str:
    try:
        return (Path("/proc") / str(pid) / "cmdline").read_bytes().replace(b"\0", b" ").decode()
    except OSError:
        return "(gone)"


@pytest.mark.parametrize("stop_signal", [signal.SIGTERM, signal.SIGINT], ids=["TERM", "INT"])
def test_launch_runs_the_graph_and_stops_cleanly(tmp_path: Path, ros_context: Any,
                                                 ros_env: dict[str, str], domain_id: int,
                                                 stop_signal: int) -> None:
    params = yaml.safe_load((ROOT / "src/esc_bringup/params/esc.yaml").read_text())
    params["sim_bridge_node"]["ros__parameters"].update(image_width=160, image_height=120,
                                                        rate_hz=10.0)
    # A small map around the robot's start in house 0, (1.98, 8.03) m: a 10 m map at the
    # default origin (-20, -20) would not hold it ("outside the map" in the log).
    params["mapping_node"]["ros__parameters"].update(size_m=10.0, origin_x_m=-3.0,
                                                     origin_y_m=3.0)
    pfile = tmp_path / "params.yaml"
    pfile.write_text(yaml.safe_dump(params))
    launcher = subprocess.Popen(
        [sys.executable, "-m", "esc.cli", "launch", "--params", str(pfile), "--goal", "sofa",
         "--record", str(tmp_path / "bag")], env=ros_env, text=True,
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    probe = Node("graph_probe", context=ros_context)
    types = {"/camera/color/image_raw": Image, "/camera/depth/image_raw": Image,
             "/camera/camera_info": CameraInfo, "/odom": Odometry, "/clock": Clock,
             "/esc/map": OccupancyGrid, "/esc/semantic_map": SemanticMap,
             "/esc/frontiers": FrontierArray, "/esc/prior": PriorTable,
             "/esc/detections/objects": detection_classes()[0],
             "/sim/semantic/instances": Image, "/sim/semantic/instance_table": InstanceTable,
             "/esc/detections/rooms": detection_classes()[0]}
    got: dict[str, list[Any]] = {t: [] for t in types}
    for name, cls in types.items():
        probe.create_subscription(cls, name, got[name].append, sub_qos(name))
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(probe)
    failed: AssertionError | None = None
    try:
        ok = spin_until(ex, lambda: all(got.values()) and len(got["/esc/prior"]) >= 2, 90.0)
        missing = [t for t, v in got.items() if not v]
        assert ok, f"no messages on {missing}"
        published = dict(probe.get_topic_names_and_types())
        for spec in TOPICS:
            if spec.name in ("/esc/frontier", "/esc/frontiers/scored",  # no choice yet
                             "/esc/frontiers/scored/markers", "/sim/episode_metrics"):
                continue
            if not type_installed(spec.type):  # /tf without tf2_msgs: not published
                assert spec.name not in published, spec.name
                continue
            assert published.get(spec.name) == [spec.type], spec.name
        img = got["/camera/color/image_raw"][-1]
        assert (img.width, img.height, img.encoding) == (160, 120, "rgb8")
        assert got["/camera/depth/image_raw"][-1].encoding == "32FC1"
        assert {t.kind for t in got["/esc/prior"]} == {"object", "room"}
        assert all(t.goal == "sofa" for t in got["/esc/prior"])
        # Stamps flow: detections carry the stamp of a colour frame.
        def stamps_flow() -> bool:
            frames = {(m.header.stamp.sec, m.header.stamp.nanosec)
                      for m in got["/camera/color/image_raw"]}
            return any((d.header.stamp.sec, d.header.stamp.nanosec) in frames
                       for d in got["/esc/detections/objects"])

        assert spin_until(ex, stamps_flow, 30.0), "no detection has a colour frame's stamp"
    except AssertionError as exc:  # said below, with the graph's output
        failed = exc
    finally:
        ex.shutdown()
        probe.destroy_node()
        t0 = time.monotonic()
        launcher.send_signal(stop_signal)  # SIGINT is what Ctrl-C sends
        out, _ = launcher.communicate(timeout=60)
        stop_s = time.monotonic() - t0
    why = f"{out}\n--- why (the lines that tell) ---\n{telling_lines(out)}"
    if failed is not None:
        raise AssertionError(f"{failed}\n--- the graph's output ---\n{why}") from failed
    assert launcher.returncode == 0, why
    assert stop_s < 30, f"stop took {stop_s:.1f} s\n{why}"
    assert "stopped: recorder=0, sim_bridge_node=0, perception_node=0, mapping_node=0, " \
           "reasoning_node=0, planner_node=0" in out, why
    deadline = time.monotonic() + 10
    while _graph_pids(domain_id) and time.monotonic() < deadline:
        time.sleep(0.1)
    left = {pid: _cmdline(pid) for pid in _graph_pids(domain_id)}
    assert left == {}, f"processes outlived esc launch: {left}"
    # The recorder closed its bag properly on the way out.
    from esc.bag import bag_info

    info = bag_info(tmp_path / "bag")
    counts = {t.name: t.count for t in info.topics}
    assert counts["/camera/color/image_raw"] > 0 and counts["/esc/goal"] == 1
