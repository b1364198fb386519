"""The real ROS 2 command-line tools against the install (ros2cli and launch_ros from
../shared/vendor, or a system ROS 2): ``ros2 run``, ``ros2 param``, ``ros2 launch``,
``ros2 topic echo``, ``ros2 action send_goal``. Skipped, with the reason, where the tools are
not installed."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import time
from pathlib import Path
from typing import Any

import pytest
from helpers import decode_with_stored_definitions, small_params, wait_until

pytestmark = [pytest.mark.ros, pytest.mark.graph]

try:
    import launch_ros  # noqa: F401
    HAVE_TOOLS = shutil.which("ros2") is not None
except ImportError:
    HAVE_TOOLS = False
if not HAVE_TOOLS:
    pytest.skip("the ros2 command and launch_ros are not installed (no system ROS 2 and no "
                "../shared/vendor at set-up; see README)", allow_module_level=True)


def ros2(*args: str, env: dict[str, str], timeout: float = 60.0
         ) -> subprocess.CompletedProcess[str]:
    return subprocess.run(["ros2", *args], env=env, text=True, capture_output=True,
                          timeout=timeout, check=False)


def test_ros2_run_starts_a_node_with_its_parameters(ros_env: dict[str, str]) -> None:
    node = subprocess.Popen(["ros2", "run", "esc_planner", "planner_node", "--ros-args", "-p",
                             "method:=gow", "-p", "d_frontier_m:=2.5"], env=ros_env,
                            text=True, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            start_new_session=True)
    try:
        got = wait_until(lambda: (r := ros2("param", "get", "/planner_node", "method",
                                            "--no-daemon", env=ros_env)).returncode == 0 and r,
                         30.0, period_s=0.5)
        assert got and "gow" in got.stdout, got
        desc = ros2("param", "describe", "/planner_node", "d_frontier_m", "--no-daemon",
                    env=ros_env)
        assert desc.returncode == 0, desc.stderr
        assert "d_f: frontiers closer than this are not candidates" in desc.stdout
        assert "Min value: 0.0" in desc.stdout and "Max value: 20.0" in desc.stdout
        value = ros2("param", "get", "/planner_node", "d_frontier_m", "--no-daemon",
                     env=ros_env)
        assert "2.5" in value.stdout
        execs = ros2("pkg", "executables", "esc_planner", env=ros_env)
        assert "esc_planner planner_node" in execs.stdout
    finally:  # Ctrl-C in a terminal signals the group: ros2 run and the node
        os.killpg(node.pid, signal.SIGINT)
        out, _ = node.communicate(timeout=30)
    assert node.returncode == 0, out
    assert "Traceback" not in out, out


def test_ros2_run_refuses_a_bad_frame_name_in_one_line(ros_env: dict[str, str]) -> None:
    r = subprocess.run(["ros2", "run", "esc_mapping", "mapping_node", "--ros-args", "-p",
                        "map_frame:=/map"], env=ros_env, text=True, capture_output=True,
                       timeout=60, check=False)
    assert r.returncode != 0
    lines = [ln for ln in r.stderr.splitlines() if "fatal" in ln]
    assert lines == ["[mapping_node] fatal: map_frame '/map' is not a tf2 frame id (letters, "
                     "digits, _ and /, no leading slash)"], r.stderr
    assert "Traceback" not in r.stderr


def test_ros2_launch_runs_the_graph_for_topic_echo_and_the_action(
        tmp_path: Path, ros_env: dict[str, str]) -> None:
    launch = subprocess.Popen(
        ["ros2", "launch", "esc_bringup", "esc.launch.py", "episode:=smoke/901-1",
         f"params_file:={small_params(tmp_path)}", f"record:={tmp_path / 'bag'}"],
        env=ros_env, text=True, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
        start_new_session=True)
    try:
        # --no-daemon: a ros2 daemon would outlive the test in its domain, and a later test
        # given the same domain would count it as a process the graph left behind.
        echo = ros2("topic", "echo", "--once", "/esc/frontier", "geometry_msgs/msg/PoseStamped",
                    "--qos-durability", "transient_local", "--qos-reliability", "reliable",
                    "--no-daemon", env=ros_env, timeout=120.0)
        assert echo.returncode == 0, echo.stderr
        assert "frame_id: map" in echo.stdout and "position:" in echo.stdout
        # The action attaches to the running search of the same goal and returns its result.
        result = ros2("action", "send_goal", "/find_object", "esc_interfaces/action/FindObject",
                      "{object_name: picture}", env=ros_env, timeout=180.0)
        assert result.returncode == 0, result.stderr
        assert "Goal accepted" in result.stdout and "Goal finished with status: SUCCEEDED" \
            in result.stdout, result.stdout[-2000:]
        assert "reason:" in result.stdout
    finally:
        os.killpg(launch.pid, signal.SIGINT)  # what Ctrl-C in the terminal sends
        out, _ = launch.communicate(timeout=60)
    assert "Traceback" not in out, out[-3000:]
    for name in ("sim_bridge_node", "perception_node", "mapping_node", "reasoning_node",
                 "planner_node", "recorder", "lifecycle_manager"):
        assert f"[INFO] [{name}-" in out and "process has finished cleanly" in out, name
    assert "process has died" not in out, out[-3000:]
    # The nodes came up through their lifecycle transitions, driven by the manager.
    assert "[lifecycle_manager]: all active in" in out, out[-3000:]
    from esc.bag import BagReader, bag_info

    counts = {t.name: t.count for t in bag_info(tmp_path / "bag").topics}
    assert counts["/esc/frontier"] >= 1 and counts["/odom"] > 10
    # TF is in the bag, and every message decodes from the bag's own definitions.
    decoded = decode_with_stored_definitions(tmp_path / "bag")
    assert decoded == {t: n for t, n in counts.items() if n}  # channels without messages
    assert decoded["/tf"] > 10 and decoded["/tf_static"] == 1
    with BagReader(tmp_path / "bag") as r:
        assert r.topics["/esc/detections/objects"] == "vision_msgs/msg/Detection2DArray"


def test_ros2_launch_autostart_false_waits_for_the_managers_startup(
        tmp_path: Path, ros_env: dict[str, str]) -> None:
    launch = subprocess.Popen(
        ["ros2", "launch", "esc_bringup", "esc.launch.py", "nodes:=planner_node",
         "autostart:=false", "use_sim_time:=false", f"params_file:={small_params(tmp_path)}"],
        env=ros_env, text=True, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
        start_new_session=True)

    def get() -> str:
        return ros2("lifecycle", "get", "/planner_node", "--no-daemon", "--spin-time", "3",
                    env=ros_env).stdout.strip()

    try:
        assert wait_until(lambda: get() == "unconfigured [1]", 60.0, period_s=0.5), get()
        time.sleep(2.0)
        assert get() == "unconfigured [1]"  # autostart false: it waits
        call = ros2("service", "call", "/lifecycle_manager/startup", "std_srvs/srv/Trigger",
                    "{}", env=ros_env, timeout=120.0)
        assert call.returncode == 0 and "success=True" in call.stdout, call.stdout + call.stderr
        assert get() == "active [3]"
    finally:
        os.killpg(launch.pid, signal.SIGINT)
        out, _ = launch.communicate(timeout=60)
    assert "call ~/startup" in out and "process has died" not in out, out[-3000:]


def test_ros2_launch_refuses_a_bad_argument_in_one_line(ros_env: dict[str, str]) -> None:
    r = subprocess.run(["ros2", "launch", "esc_bringup", "esc.launch.py", "nodes:=magic"],
                       env=ros_env, text=True, capture_output=True, timeout=60, check=False)
    lines = [ln for ln in (r.stdout + r.stderr).splitlines() if "error" in ln.lower()]
    assert lines and "nodes:='magic': unknown magic" in lines[0], r.stdout + r.stderr


def test_tf2_and_vision_msgs_from_the_workspace(ros_context: Any) -> None:
    """The tf2 stack and vision_msgs that set-up builds: a transform chain is looked up
    through a real Buffer and TransformListener, and vision_msgs' types load."""
    tf2_ros = pytest.importorskip("tf2_ros", reason="tf2_ros is not built (no vendor tf2)")
    from geometry_msgs.msg import TransformStamped
    from helpers import spin_until, spinning
    from rclpy.node import Node
    from rclpy.time import Time
    from vision_msgs.msg import Detection2DArray

    def tf(parent: str, child: str, x: float, z: float, node: Node) -> TransformStamped:
        t = TransformStamped()
        t.header.stamp = node.get_clock().now().to_msg()
        t.header.frame_id, t.child_frame_id = parent, child
        t.transform.translation.x, t.transform.translation.z = x, z
        t.transform.rotation.w = 1.0
        return t

    pub_node = Node("tf_pub", context=ros_context)
    sub_node = Node("tf_sub", context=ros_context)
    static = tf2_ros.StaticTransformBroadcaster(pub_node)
    moving = tf2_ros.TransformBroadcaster(pub_node)
    buffer = tf2_ros.Buffer()
    tf2_ros.TransformListener(buffer, sub_node)
    static.sendTransform(tf("base_link", "camera_link", 0.0, 0.88, pub_node))
    with spinning(ros_context, pub_node, sub_node) as ex:
        def found() -> bool:
            moving.sendTransform(tf("odom", "base_link", 1.5, 0.0, pub_node))
            return buffer.can_transform("odom", "camera_link", Time())

        assert spin_until(ex, found, 10.0)
        t = buffer.lookup_transform("odom", "camera_link", Time()).transform.translation
        assert (t.x, t.y, t.z) == pytest.approx((1.5, 0.0, 0.88))
    assert Detection2DArray().detections == []
