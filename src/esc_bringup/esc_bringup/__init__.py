"""Bringup of esc-ros: see share/esc_bringup (params/, config/)."""


def graph_node() -> int:
    """``ros2 run esc_bringup graph_node [NODE ...]``: several nodes in one process
    (:mod:`esc_bringup.graph`); a stop while it imports exits 0."""
    from esc.ros.entry import start

    return start("esc_bringup.graph", "graph_node")


def lifecycle_manager() -> int:
    """``ros2 run esc_bringup lifecycle_manager``: brings the managed nodes up
    (:mod:`esc_bringup.manager`); a stop while it imports exits 0."""
    from esc.ros.entry import start

    return start("esc_bringup.manager", "lifecycle_manager")
