"""``graph_node``: several esc nodes in one process (``esc launch --one-process``,
``ros2 launch esc_bringup esc.launch.py one_process:=true``).

On a robot computer every camera frame otherwise crosses DDS between five processes (colour to
perception, depth to mapping and perception, maps to the planner). Here the nodes share one
rclpy context and a ``MultiThreadedExecutor`` (:func:`esc.ros.node.run_many`); each node keeps
its name, parameters (the files' sections are keyed by node name), topics and QoS, so the rest
of the graph, the recorder and the ``ros2`` tools see the same graph.

Usage: ``graph_node [NODE ...] --ros-args --params-file FILE ...``; no NODE: all five.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Sequence
from typing import Any

NODES: dict[str, tuple[str, str]] = {
    "sim_bridge_node": ("esc_sim_bridge.sim_bridge_node", "SimBridgeNode"),
    "perception_node": ("esc_perception.perception_node", "PerceptionNode"),
    "mapping_node": ("esc_mapping.mapping_node", "MappingNode"),
    "reasoning_node": ("esc_reasoning.reasoning_node", "ReasoningNode"),
    "planner_node": ("esc_planner.planner_node", "PlannerNode"),
}


def main(argv: Sequence[str] | None = None) -> int:
    """Run the named nodes (all when none is named) in this process."""
    from esc.ros.entry import say
    from esc.ros.node import run_many

    args = list(sys.argv if argv is None else argv)
    cut = args.index("--ros-args") if "--ros-args" in args else len(args)
    names = args[1:cut] or list(NODES)
    unknown = [n for n in names if n not in NODES]
    if unknown:
        say(f"[graph_node] fatal: unknown node {', '.join(unknown)} (known: "
            f"{', '.join(NODES)})")
        return 2
    factories: list[Callable[[], Any]] = []
    for name in names:
        module, cls = NODES[name]
        factories.append(getattr(importlib.import_module(module), cls))
    return run_many(factories, [args[0], *args[cut:]])


if __name__ == "__main__":
    raise SystemExit(main())
