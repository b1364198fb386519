"""Commonsense prior tables (object and room) for a goal from a language model."""


def reasoning_node() -> int:
    """``ros2 run esc_reasoning reasoning_node``:
    :func:`esc.ros.entry.start` imports the node's module and runs its ``main()``; a stop
    while it imports exits 0."""
    from esc.ros.entry import start

    return start("esc_reasoning.reasoning_node", "reasoning_node")
