"""PSL frontier selection and the navigation policy; emits Twist commands."""


def planner_node() -> int:
    """``ros2 run esc_planner planner_node``: :func:`esc.ros.entry.start` imports the node's
    module and runs its ``main()``; a stop while it imports exits 0."""
    from esc.ros.entry import start

    return start("esc_planner.planner_node", "planner_node")
