"""``lifecycle_manager``: brings esc's managed nodes up through their lifecycle transitions.

``ros2 run esc_bringup lifecycle_manager --ros-args -p node_names:="[planner_node]"``; the
launch file starts it beside nodes that wait unconfigured. Parameters and services:
:mod:`esc.ros.lifecycle_manager` (docs/live.md, "Managed (lifecycle) nodes").
"""

from __future__ import annotations

from collections.abc import Sequence


def main(args: Sequence[str] | None = None) -> int:
    """Run the manager until Ctrl-C (the Jazzy pattern of :func:`esc.ros.node.run`)."""
    from esc.ros.lifecycle_manager import LifecycleManagerNode
    from esc.ros.node import run

    return run(LifecycleManagerNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
