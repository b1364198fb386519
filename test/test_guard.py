"""Callbacks that raise never end a node (esc.ros.guard), and a failing policy ends the search
with its reason instead of holding the robot still for ever."""

from __future__ import annotations

from typing import Any

import pytest
from helpers import spin_until, spinning
from rclpy.node import Node
from std_msgs.msg import String
from std_srvs.srv import Trigger

from esc.ros.guard import GuardedNode
from esc.ros.qos import pub_qos, sub_qos
from esc.ros.status import StatusReporter
from esc_interfaces.msg import Status

pytestmark = pytest.mark.ros


class _Fragile(GuardedNode):
    def __init__(self, **kwargs: Any) -> None:
        super().__init__("fragile", **kwargs)
        self.status = StatusReporter(self)
        self.taken: list[str] = []
        self.create_subscription(String, "/esc/goal", self._on, sub_qos("/esc/goal"))
        self.create_service(Trigger, "/fragile/boom", self._boom)

    def _on(self, msg: String) -> None:
        if msg.data == "boom":
            raise ZeroDivisionError("a callback bug")
        self.taken.append(msg.data)

    def _boom(self, _req: Any, _resp: Any) -> Any:
        raise OverflowError("math range error")


def test_a_raising_callback_is_reported_and_the_node_goes_on(ros_context: Any) -> None:
    node = _Fragile(context=ros_context)
    probe = Node("probe", context=ros_context)
    lines: list[Any] = []
    probe.create_subscription(Status, "/esc/status", lines.append, sub_qos("/esc/status"))
    pub = probe.create_publisher(String, "/esc/goal", pub_qos("/esc/goal"))
    client = probe.create_client(Trigger, "/fragile/boom")
    with spinning(ros_context, node, probe) as ex:
        pub.publish(String(data="boom"))
        assert spin_until(ex, lambda: any("raised ZeroDivisionError" in s.message
                                          for s in lines), 5.0)
        pub.publish(String(data="toilet"))  # the next message is taken as usual
        assert spin_until(ex, lambda: node.taken == ["toilet"], 5.0)
        assert client.wait_for_service(timeout_sec=5.0)
        future = client.call_async(Trigger.Request())
        assert spin_until(ex, future.done, 5.0)
        assert future.result() is not None and future.result().success is False
    [line] = [s for s in lines if "ZeroDivisionError" in s.message]
    assert line.level == Status.ERROR and "/esc/goal callback" in line.message
    assert any("service /fragile/boom raised OverflowError" in s.message for s in lines)
    assert node.status.stats.drops.counts()["callback_error"] == 2


def test_a_policy_exception_ends_the_search_with_its_reason(ros_context: Any) -> None:
    """The planner answers a failing policy with STOP and the reason (the evaluation then
    ends the episode), not by holding still until it times out."""
    import numpy as np
    from esc_planner.planner_node import PlannerNode

    from esc.ros import convert
    from esc_interfaces.msg import FrontierArray, SemanticMap

    node = PlannerNode(context=ros_context)
    probe = Node("probe", context=ros_context)
    lines: list[Any] = []
    probe.create_subscription(Status, "/esc/status", lines.append, sub_qos("/esc/status"))
    with spinning(ros_context, node, probe) as ex:
        node.goal.offer("toilet")

        class _Broken:
            def step(self, *_a: Any) -> Any:
                raise KeyError("a policy bug")

        node.search.agent = _Broken()  # type: ignore[assignment]
        stamp = convert.ns_to_time(1)
        grid = convert.grid_to_msg(np.zeros((4, 4), np.int8), 0.5, (0.0, 0.0), stamp)
        sem = SemanticMap()
        sem.header, sem.info = grid.header, grid.info
        fronts = FrontierArray()
        fronts.header = grid.header
        decided = node._step((1.0, 1.0, 0.0), {"map": grid, "semantic": sem,
                                               "frontiers": fronts}, 1, None)
        assert decided and node.goal.ended
        assert spin_until(ex, lambda: any("policy failed: KeyError" in s.message
                                          and "the search ends" in s.message
                                          for s in lines), 5.0)
        assert spin_until(ex, lambda: any(s.phase == "done" and "STOP: policy failed" in
                                          s.message for s in lines), 5.0)
