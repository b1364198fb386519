"""Navigation map, semantic map and frontiers from depth, pose and detections."""


def mapping_node() -> int:
    """``ros2 run esc_mapping mapping_node``:
    :func:`esc.ros.entry.start` imports the node's module and runs its ``main()``; a stop
    while it imports exits 0."""
    from esc.ros.entry import start

    return start("esc_mapping.mapping_node", "mapping_node")
