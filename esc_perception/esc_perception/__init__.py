"""Open-vocabulary grounding of object and room prompts in RGB frames."""


def perception_node() -> int:
    """``ros2 run esc_perception perception_node``:
    :func:`esc.ros.entry.start` imports the node's module and runs its ``main()``; a stop
    while it imports exits 0."""
    from esc.ros.entry import start

    return start("esc_perception.perception_node", "perception_node")
