"""The lifecycle manager (esc.ros.lifecycle_manager) against real rclpy lifecycle nodes:
bring-up order, startup/pause/resume/reset services, a failed configure, and a restarted node
brought back; and ``esc launch`` failing one line on a node that cannot configure."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from typing import Any

import pytest
from helpers import esc_cli, wait_until
from rclpy.executors import MultiThreadedExecutor
from rclpy.lifecycle import LifecycleState, TransitionCallbackReturn
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import String
from std_srvs.srv import Trigger

from esc.ros.lifecycle import ManagedNode

pytestmark = pytest.mark.ros


class Toy(ManagedNode):
    """A managed node that writes down its transitions."""

    def __init__(self, name: str, log: list[tuple[str, str]], fail: bool = False,
                 **kwargs: Any) -> None:
        self.log, self.fail = log, fail
        super().__init__(name, parameter_overrides=[Parameter("autostart", value=False)],
                         **kwargs)

    def setup(self) -> None:
        self.log.append((self.get_name(), "configure"))
        if self.fail:
            raise ValueError("no model here")
        self.pub = self.create_publisher(String, f"/{self.get_name()}/out", 10)

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.log.append((self.get_name(), "activate"))
        return super().on_activate(state)

    def stop_acting(self) -> None:
        self.log.append((self.get_name(), "deactivate"))

    def teardown(self) -> None:
        self.log.append((self.get_name(), "cleanup"))


class Graph:
    """Nodes spun by a multi-threaded executor on a thread of its own."""

    def __init__(self, ctx: Any) -> None:
        self.ctx = ctx
        self.ex = MultiThreadedExecutor(num_threads=4, context=ctx)
        self.nodes: list[Node] = []
        self._thread = threading.Thread(target=self.ex.spin, daemon=True)
        self._thread.start()

    def add(self, node: Node) -> Any:
        self.nodes.append(node)
        self.ex.add_node(node)
        return node

    def remove(self, node: Node) -> None:
        self.ex.remove_node(node)
        self.nodes.remove(node)
        node.destroy_node()

    def close(self) -> None:
        self.ex.shutdown()
        for n in reversed(self.nodes):
            n.destroy_node()


@pytest.fixture
def graph(ros_context: Any) -> Iterator[Graph]:
    g = Graph(ros_context)
    yield g
    g.close()


def _manager(graph: Graph, names: list[str], autostart: bool, check_s: float = 0.0) -> Any:
    from esc.ros.lifecycle_manager import LifecycleManagerNode

    return graph.add(LifecycleManagerNode(context=graph.ctx, parameter_overrides=[
        Parameter("node_names", value=names), Parameter("autostart", value=autostart),
        Parameter("check_period_s", value=check_s), Parameter("service_wait_s", value=20.0)]))


def _call(graph: Graph, service: str) -> Any:
    probe = next((n for n in graph.nodes if n.get_name() == "probe"), None) or \
        graph.add(Node("probe", context=graph.ctx))
    client = probe.create_client(Trigger, service)
    assert client.wait_for_service(timeout_sec=20.0), service
    future = client.call_async(Trigger.Request())
    assert wait_until(future.done, 60.0), f"{service} did not answer"
    return future.result()


def test_autostart_configures_all_then_activates_all_in_order(graph: Graph) -> None:
    log: list[tuple[str, str]] = []
    a, b = graph.add(Toy("toy_a", log, context=graph.ctx)), graph.add(
        Toy("toy_b", log, context=graph.ctx))
    manager = _manager(graph, ["toy_a", "toy_b"], autostart=True)
    assert wait_until(lambda: a.managed_active and b.managed_active, 30.0), log
    # configure runs on both at once (either may log first); activation is in order
    assert sorted(log[:2]) == [("toy_a", "configure"), ("toy_b", "configure")]
    assert log[2:] == [("toy_a", "activate"), ("toy_b", "activate")]
    assert manager.last.ok and set(manager.last.timings()) == {"toy_a", "toy_b"}
    assert _call(graph, "/lifecycle_manager/is_active").success


def test_services_pause_resume_reset_and_startup(graph: Graph) -> None:
    log: list[tuple[str, str]] = []
    a, b = graph.add(Toy("toy_a", log, context=graph.ctx)), graph.add(
        Toy("toy_b", log, context=graph.ctx))
    _manager(graph, ["toy_a", "toy_b"], autostart=False)
    time.sleep(1.0)  # autostart false: nothing happens by itself
    assert log == [] and not hasattr(a, "pub")
    res = _call(graph, "/lifecycle_manager/is_active")
    assert not res.success and res.message == "toy_a=unconfigured, toy_b=unconfigured"
    assert _call(graph, "/lifecycle_manager/startup").success
    assert a.managed_active and b.managed_active
    log.clear()
    assert _call(graph, "/lifecycle_manager/pause").success
    assert log == [("toy_b", "deactivate"), ("toy_a", "deactivate")]  # last up, first down
    assert not a.managed_active and hasattr(a, "pub")
    assert _call(graph, "/lifecycle_manager/resume").success and b.managed_active
    log.clear()
    res = _call(graph, "/lifecycle_manager/reset")
    assert res.success and res.message == "all unconfigured"
    assert log == [("toy_b", "deactivate"), ("toy_a", "deactivate"), ("toy_b", "cleanup"),
                   ("toy_a", "cleanup")]


def test_a_failed_configure_is_named_and_nothing_is_activated(graph: Graph) -> None:
    log: list[tuple[str, str]] = []
    a = graph.add(Toy("toy_a", log, context=graph.ctx))
    graph.add(Toy("toy_b", log, fail=True, context=graph.ctx))
    manager = _manager(graph, ["toy_a", "toy_b"], autostart=False)
    res = _call(graph, "/lifecycle_manager/startup")
    assert not res.success
    assert res.message == "toy_b: configure failed (its log says why)"
    assert ("toy_a", "activate") not in log and not a.managed_active
    assert manager.last.failed_node == "toy_b"


def test_a_missing_node_is_named_after_the_wait(graph: Graph) -> None:
    from esc.ros.lifecycle_manager import LifecycleDriver

    probe = graph.add(Node("driver", context=graph.ctx))
    res = LifecycleDriver(probe, ["nobody"]).drive("active", service_wait_s=0.5,
                                                   transition_timeout_s=1.0)
    assert not res.ok and res.error == ("nobody: no lifecycle services after 0.5 s (not "
                                        "started, or not a managed node)")


def test_a_restarted_node_is_brought_back_and_a_hand_set_state_is_left_alone(
        graph: Graph) -> None:
    log: list[tuple[str, str]] = []
    a = graph.add(Toy("toy_a", log, context=graph.ctx))
    manager = _manager(graph, ["toy_a"], autostart=True, check_s=0.2)
    assert wait_until(lambda: a.managed_active, 30.0)
    # An operator's `ros2 lifecycle set toy_a deactivate`: the manager does not undo it.
    assert a.trigger_deactivate() == TransitionCallbackReturn.SUCCESS
    time.sleep(1.0)
    assert not a.managed_active
    assert a.trigger_activate() == TransitionCallbackReturn.SUCCESS
    graph.remove(a)  # its process died ...
    assert wait_until(lambda: "toy_a" in manager._silent, 20.0)
    again = graph.add(Toy("toy_a", log, context=graph.ctx))  # ... and was restarted
    assert wait_until(lambda: again.managed_active, 30.0), log
    assert wait_until(lambda: "toy_a" not in manager._silent, 5.0)


def test_esc_launch_stops_with_one_line_when_a_node_cannot_configure(
        ros_env: dict[str, str]) -> None:
    r = esc_cli("launch", "--nodes", "planner_node", "--set", "planner_node.drive=goal_pose",
                "--set", "planner_node.lockstep=true", "--duration", "60", env=ros_env,
                timeout=120.0)
    assert r.returncode == 1, r.stdout + r.stderr
    assert "esc launch: error: planner_node: configure failed (its log says why); stopping " \
           "the graph" in r.stderr, r.stdout + r.stderr
    assert "configure failed: drive goal_pose needs lockstep false" in r.stdout + r.stderr
    assert "Traceback" not in r.stdout + r.stderr


def test_an_inactive_node_keeps_each_subscriptions_newest_messages_to_its_depth(
        graph: Graph) -> None:
    got: list[str] = []

    class Holder(Toy):
        def setup(self) -> None:
            self.create_subscription(String, "/t1", lambda m: got.append(f"t1:{m.data}"), 2)
            self.create_subscription(String, "/t2", lambda m: got.append(f"t2:{m.data}"), 1)

    node = graph.add(Holder("holder", [], context=graph.ctx))
    pub = graph.add(Node("pub", context=graph.ctx))
    p1, p2 = pub.create_publisher(String, "/t1", 10), pub.create_publisher(String, "/t2", 10)
    assert node.trigger_configure() == TransitionCallbackReturn.SUCCESS
    assert wait_until(lambda: p1.get_subscription_count() and p2.get_subscription_count(), 10.0)
    for p, text in ((p1, "a"), (p2, "x"), (p1, "b"), (p1, "c"), (p2, "y")):
        p.publish(String(data=text))
        time.sleep(0.2)  # one arrival order
    assert got == []  # inactive: held
    assert node.trigger_activate() == TransitionCallbackReturn.SUCCESS
    assert got == ["t1:b", "t1:c", "t2:y"]  # each topic's newest (depth 2 and 1), by arrival
    p1.publish(String(data="d"))
    assert wait_until(lambda: got[-1:] == ["t1:d"], 10.0)
