"""Which lifecycle transitions take managed nodes to a goal state, and in what order.

ROS-free: the plan that :mod:`esc.ros.lifecycle_manager` (the ``lifecycle_manager`` node and
``esc launch``) carries out over each node's ``change_state`` service. States and transitions
are the ROS 2 managed-node names (design article "Managed nodes"; ``lifecycle_msgs``):
``unconfigured``, ``inactive``, ``active``, ``finalized``; ``configure``, ``activate``,
``deactivate``, ``cleanup``.

The order is nav2_lifecycle_manager's: going up, every node takes one transition before any
node takes the next (all configured, then all activated), in the order the nodes are listed;
going down, the same in reverse order (the last node up is the first down: the planner stops
commanding the robot before its inputs go away).

>>> plan({"perception_node": "unconfigured", "planner_node": "inactive"},
...      ["perception_node", "planner_node"], "active")
[('perception_node', 'configure'), ('perception_node', 'activate'), ('planner_node', 'activate')]
>>> plan({"a": "active", "b": "active"}, ["a", "b"], "unconfigured")
[('b', 'deactivate'), ('a', 'deactivate'), ('b', 'cleanup'), ('a', 'cleanup')]
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from esc.config import param

STATES = ("unconfigured", "inactive", "active", "finalized")
GOALS = ("unconfigured", "inactive", "active")
UP = ("configure", "activate")  # unconfigured -> inactive -> active
DOWN = ("deactivate", "cleanup")  # active -> inactive -> unconfigured
_LEVEL = {"unconfigured": 0, "inactive": 1, "active": 2}


class LifecyclePlanError(ValueError):
    """A state or goal no transition sequence can handle; the message names it."""


def path(state: str, goal: str) -> list[str]:
    """The transitions that take one node from ``state`` to ``goal``.

    >>> path("unconfigured", "active"), path("active", "inactive"), path("inactive", "inactive")
    (['configure', 'activate'], ['deactivate'], [])

    :raises LifecyclePlanError: an unknown state or goal, or a finalized node (it cannot
        leave that state: only a restart of its process can).
    """
    if goal not in GOALS:
        raise LifecyclePlanError(f"goal state {goal!r}: expected one of {', '.join(GOALS)}")
    if state == "finalized":
        raise LifecyclePlanError("finalized: the node has shut down (restart its process)")
    if state not in _LEVEL:
        raise LifecyclePlanError(f"state {state!r}: expected one of {', '.join(STATES)}")
    here, there = _LEVEL[state], _LEVEL[goal]
    return list(UP[here:there]) if there >= here else list(DOWN[2 - here:2 - there])


def plan(states: Mapping[str, str], order: Sequence[str], goal: str
         ) -> list[tuple[str, str]]:
    """``(node, transition)`` steps that take every node of ``order`` from its state in
    ``states`` to ``goal``, transition by transition (module docstring).

    :param states: current state of each node in ``order``.
    :param order: the nodes, in bring-up order.
    :raises LifecyclePlanError: as :func:`path`, naming the node; or a node without a state.
    """
    missing = [n for n in order if n not in states]
    if missing:
        raise LifecyclePlanError(f"no state for {', '.join(missing)}")
    paths: dict[str, list[str]] = {}
    for name in order:
        try:
            paths[name] = path(states[name], goal)
        except LifecyclePlanError as exc:
            raise LifecyclePlanError(f"{name}: {exc}") from None
    steps: list[tuple[str, str]] = []
    for transition in (*UP, *DOWN):
        nodes = order if transition in UP else list(reversed(order))
        steps += [(n, transition) for n in nodes if transition in paths[n]]
    return steps

# The managed nodes of the graph, in bring-up order: the planner, which commands the robot,
# is activated last and deactivated first.
GRAPH_NODES = ("perception_node", "mapping_node", "reasoning_node", "planner_node")


@dataclass(frozen=True)
class ManagerConfig:
    """Parameters of the ``lifecycle_manager`` node (``esc.ros.lifecycle_manager``)."""

    node_names: tuple[str, ...] = param(
        GRAPH_NODES, "Managed nodes, in bring-up order (configured, then activated, in this "
        "order; deactivated and cleaned up in reverse).")
    autostart: bool = param(True, "Bring every node up (configure, activate) as soon as its "
                            "lifecycle services answer; false: wait for ~/startup.")
    service_wait_s: float = param(60.0, "How long to wait for a node's lifecycle services "
                                  "when bringing it up.", unit="s", min=0.1, max=3600.0)
    transition_timeout_s: float = param(
        120.0, "Longest a transition may take (configure loads models).", unit="s", min=0.1,
        max=3600.0)
    check_period_s: float = param(
        1.0, "How often the manager asks every node its state: a node that stops answering "
        "is reported, and brought back to the others' state when it answers again (restarted); "
        "0: never.", unit="s", min=0.0, max=60.0)
