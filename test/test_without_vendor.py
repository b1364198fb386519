"""On a machine without tf2 and vision_msgs (no ROS 2 install, no ../shared/vendor build) the
graph still runs: no TF, poses from /odom, detections in esc_interfaces' copy of vision_msgs'
layout, each said in one line. The packages are hidden from a child process's imports."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from helpers import ROOT

HIDE = '''
import importlib.abc
import sys


class _Hide(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in ("tf2_ros", "tf2_msgs", "tf2_py", "vision_msgs"):
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)
        return None


sys.meta_path.insert(0, _Hide())
'''

RUN = '''
import json, time
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from nav_msgs.msg import OccupancyGrid
from esc.ros.msgtypes import detection_classes
from esc.ros.qos import sub_qos
from esc.ros.tf import HAVE_TF2
from esc.topics import DETECTIONS_TYPE
from esc_interfaces.msg import Status
from esc_mapping.mapping_node import MappingNode
from esc_perception.perception_node import PerceptionNode
from esc_sim_bridge.sim_bridge_node import SimBridgeNode

ctx = Context()
rclpy.init(context=ctx, domain_id=int(__import__("os").environ["ROS_DOMAIN_ID"]))
small = [Parameter("image_width", value=64), Parameter("image_height", value=48),
         Parameter("mode", value="lockstep"), Parameter("lockstep_repeat_s", value=0.5)]
sim = SimBridgeNode(context=ctx, parameter_overrides=small)
per = PerceptionNode(context=ctx)
mapping = MappingNode(context=ctx, parameter_overrides=[Parameter("publish_period_s", value=0.0)])
probe = Node("probe", context=ctx)
got = {"map": [], "dets": [], "status": []}
probe.create_subscription(OccupancyGrid, "/esc/map", got["map"].append, sub_qos("/esc/map"))
probe.create_subscription(detection_classes()[0], "/esc/detections/objects", got["dets"].append,
                          sub_qos("/esc/detections/objects"))
probe.create_subscription(Status, "/esc/status", got["status"].append, sub_qos("/esc/status"))
ex = SingleThreadedExecutor(context=ctx)
for n in (sim, per, mapping, probe):
    ex.add_node(n)
end = time.monotonic() + 60
while time.monotonic() < end and not (got["map"] and got["dets"]):
    ex.spin_once(timeout_sec=0.1)
for _ in range(20):
    ex.spin_once(timeout_sec=0.05)
print(json.dumps({"have_tf2": HAVE_TF2, "type": DETECTIONS_TYPE, "maps": len(got["map"]),
                  "dets": len(got["dets"]), "topics": sorted(n for n, _ in
                                                             probe.get_topic_names_and_types()),
                  "status": [s.message for s in got["status"]]}))
ex.shutdown()
for n in (probe, mapping, per, sim):
    n.destroy_node()
ctx.try_shutdown()
'''


@pytest.mark.graph
def test_graph_runs_without_tf2_and_vision_msgs(tmp_path: Path, domain_id: int) -> None:
    (tmp_path / "sitecustomize.py").write_text(HIDE)
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id),
               PYTHONPATH=os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")]))
    r = subprocess.run([sys.executable, "-c", RUN], env=env, text=True, capture_output=True,
                       timeout=120, cwd=ROOT, check=False)
    assert r.returncode == 0, r.stderr[-3000:]
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert out["have_tf2"] is False
    assert out["type"] == "esc_interfaces/msg/Detection2DArray"
    assert out["maps"] >= 1 and out["dets"] >= 1
    assert "/tf" not in out["topics"] and "/tf_static" not in out["topics"]
    lines = out["status"]
    assert any("no TF: tf2_msgs is not installed" in s for s in lines), lines
    assert any(s.startswith("tf2_ros is not installed") and "/odom" in s for s in lines), lines
