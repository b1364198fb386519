"""Managed nodes (esc.ros.lifecycle): the planner through configure, activate, deactivate and
cleanup, in process and with the real ``ros2 lifecycle``."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from typing import Any

import pytest
from geometry_msgs.msg import Twist
from helpers import spin_until, wait_until
from rclpy.executors import SingleThreadedExecutor
from rclpy.lifecycle import TransitionCallbackReturn
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import String

from esc.ros.qos import pub_qos, sub_qos

pytestmark = pytest.mark.ros

OK, FAIL = TransitionCallbackReturn.SUCCESS, TransitionCallbackReturn.FAILURE


def _planner(ctx: Any, *params: Parameter) -> Any:
    from esc_planner.planner_node import PlannerNode

    return PlannerNode(context=ctx, parameter_overrides=[
        Parameter("autostart", value=False), Parameter("method", value="gow"), *params])


def test_planner_goes_through_its_lifecycle(ros_context: Any) -> None:
    planner = _planner(ros_context, Parameter("action_space", value="continuous"))
    probe = Node("probe", context=ros_context)
    twists: list[Twist] = []
    probe.create_subscription(Twist, "/cmd_vel", twists.append, sub_qos("/cmd_vel"))
    goal_pub = probe.create_publisher(String, "/esc/goal", pub_qos("/esc/goal"))
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(planner)
    ex.add_node(probe)
    try:
        assert not hasattr(planner, "config")  # unconfigured: nothing built yet
        assert goal_pub.get_subscription_count() == 0
        assert planner.trigger_configure() == OK
        assert planner.config.method == "gow" and not planner.managed_active
        assert spin_until(ex, lambda: goal_pub.get_subscription_count() > 0, 10.0)
        goal_pub.publish(String(data="toilet"))  # inactive: the goal is not taken
        spin_until(ex, lambda: False, 0.5)
        assert not planner.goal.running
        # Activated: the latched goal that came while inactive is taken at once.
        assert planner.trigger_activate() == OK and planner.managed_active
        assert planner.goal.running and planner.goal.goal == "toilet"
        assert planner.trigger_deactivate() == OK and not planner.managed_active
        assert spin_until(ex, lambda: bool(twists), 10.0)  # deactivate stops the robot
        assert twists[-1] == Twist()
        assert planner.trigger_cleanup() == OK
        assert spin_until(ex, lambda: goal_pub.get_subscription_count() == 0, 10.0)
        # Configured again after a cleanup: the parameters are declared once and read again.
        assert planner.trigger_configure() == OK and planner.config.method == "gow"
        assert spin_until(ex, lambda: goal_pub.get_subscription_count() > 0, 10.0)
        assert planner.trigger_activate() == OK
    finally:
        ex.shutdown()
        planner.destroy_node()
        probe.destroy_node()


def test_a_bad_parameter_fails_configure_and_leaves_it_unconfigured(ros_context: Any) -> None:
    planner = _planner(ros_context, Parameter("drive", value="navigate_to_pose"),
                       Parameter("lockstep", value=True))
    try:
        assert planner.trigger_configure() == FAIL
        assert planner.configure_error.startswith("drive navigate_to_pose needs lockstep false")
        assert not hasattr(planner, "_action")  # nothing of the failed setup remains
        assert planner.trigger_configure() == FAIL  # still unconfigured: it can be tried again
    finally:
        planner.destroy_node()


def test_autostart_refuses_a_bad_parameter_in_one_line(ros_context: Any) -> None:
    from esc_planner.planner_node import PlannerNode

    with pytest.raises(ValueError, match=r"^drive goal_pose needs lockstep false"):
        PlannerNode(context=ros_context, parameter_overrides=[
            Parameter("drive", value="goal_pose"), Parameter("lockstep", value=True)])


def _ros2(env: dict[str, str], *args: str) -> subprocess.CompletedProcess[str]:
    # Through the ros2 daemon of this test's own domain, as a user's shell runs it: one
    # discovery for the whole test, not a 3 s --no-daemon spin for every call.
    return subprocess.run(["ros2", *args], env=env, text=True, capture_output=True,
                          timeout=60, check=False)


def _daemons(domain: str) -> list[Any]:
    """The ros2 daemons running for ``domain`` (a later test given it must find none)."""
    import psutil

    found = []
    for p in psutil.process_iter(["cmdline"]):
        args = p.info["cmdline"] or []
        if any("ros2cli.daemon" in a for a in args) and "--ros-domain-id" in args \
                and args[args.index("--ros-domain-id") + 1:][:1] == [domain]:
            found.append(p)
    return found


def test_ros2_lifecycle_drives_the_planner(ros_env: dict[str, str]) -> None:
    import shutil

    if shutil.which("ros2", path=ros_env.get("PATH")) is None:
        pytest.skip("no ros2 command (make setup builds it from ../shared/vendor)")
    node = subprocess.Popen(["ros2", "run", "esc_planner", "planner_node", "--ros-args",
                             "-p", "autostart:=false", "-p", "use_sim_time:=false"],
                            env=ros_env, text=True, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, start_new_session=True)
    try:
        r = _ros2(ros_env, "daemon", "start")
        assert r.returncode == 0, r.stdout + r.stderr
        end = time.monotonic() + 60
        while time.monotonic() < end:
            r = _ros2(ros_env, "lifecycle", "nodes")
            if "/planner_node" in r.stdout:
                break
            time.sleep(0.5)
        assert "/planner_node" in r.stdout, r.stdout + r.stderr
        assert _ros2(ros_env, "lifecycle", "get", "/planner_node").stdout.strip() == \
            "unconfigured [1]"
        for transition, state in (("configure", "inactive [2]"), ("activate", "active [3]"),
                                  ("deactivate", "inactive [2]"),
                                  ("cleanup", "unconfigured [1]")):
            r = _ros2(ros_env, "lifecycle", "set", "/planner_node", transition)
            assert r.returncode == 0 and "Transitioning successful" in r.stdout, r
            assert _ros2(ros_env, "lifecycle", "get", "/planner_node").stdout.strip() == state
    finally:
        _ros2(ros_env, "daemon", "stop")
        os.killpg(node.pid, signal.SIGINT)  # Ctrl-C: ros2 run and its node both get it
        out, _ = node.communicate(timeout=30)
        gone = wait_until(lambda: not _daemons(ros_env["ROS_DOMAIN_ID"]), 15.0)
        for p in _daemons(ros_env["ROS_DOMAIN_ID"]):
            p.kill()
    assert node.returncode == 0, out
    assert gone, "ros2 daemon stop left this domain's daemon running"
