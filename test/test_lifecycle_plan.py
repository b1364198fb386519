"""esc.lifecycle_plan: the transitions that take managed nodes to a goal state, in
nav2_lifecycle_manager's order (ROS-free)."""

from __future__ import annotations

import pytest

from esc.lifecycle_plan import GRAPH_NODES, LifecyclePlanError, ManagerConfig, path, plan


@pytest.mark.parametrize(("state", "goal", "steps"), [
    ("unconfigured", "active", ["configure", "activate"]),
    ("unconfigured", "inactive", ["configure"]),
    ("unconfigured", "unconfigured", []),
    ("inactive", "active", ["activate"]),
    ("inactive", "unconfigured", ["cleanup"]),
    ("active", "inactive", ["deactivate"]),
    ("active", "unconfigured", ["deactivate", "cleanup"]),
    ("active", "active", []),
])
def test_path_of_one_node(state: str, goal: str, steps: list[str]) -> None:
    assert path(state, goal) == steps


def test_up_configures_every_node_before_activating_any() -> None:
    states = {"a": "unconfigured", "b": "unconfigured", "c": "inactive"}
    assert plan(states, ["a", "b", "c"], "active") == [
        ("a", "configure"), ("b", "configure"),
        ("a", "activate"), ("b", "activate"), ("c", "activate")]


def test_down_goes_in_reverse_order() -> None:
    states = {"a": "active", "b": "inactive", "c": "active"}
    assert plan(states, ["a", "b", "c"], "unconfigured") == [
        ("c", "deactivate"), ("a", "deactivate"),
        ("c", "cleanup"), ("b", "cleanup"), ("a", "cleanup")]


def test_mixed_states_to_inactive() -> None:
    states = {"a": "unconfigured", "b": "active", "c": "inactive"}
    assert plan(states, ["a", "b", "c"], "inactive") == [("a", "configure"),
                                                         ("b", "deactivate")]


def test_nothing_to_do() -> None:
    assert plan({"a": "active"}, ["a"], "active") == []


@pytest.mark.parametrize(("states", "goal", "message"), [
    ({"a": "finalized"}, "active", "a: finalized: the node has shut down"),
    ({"a": "configuring"}, "active", "a: state 'configuring': expected one of"),
    ({"a": "active"}, "finalized", "a: goal state 'finalized': expected one of"),
    ({}, "active", "no state for a"),
])
def test_what_no_plan_can_do_is_named(states: dict[str, str], goal: str, message: str) -> None:
    with pytest.raises(LifecyclePlanError, match="^" + message.replace("(", r"\(")):
        plan(states, ["a"], goal)


def test_the_graph_brings_the_planner_up_last() -> None:
    assert GRAPH_NODES[-1] == "planner_node"
    assert ManagerConfig().node_names == GRAPH_NODES
    assert plan(dict.fromkeys(GRAPH_NODES, "active"), list(GRAPH_NODES),
                "inactive")[0] == ("planner_node", "deactivate")
