"""PyBullet bridge standing in for the robot: RGB-D camera, odometry, clock, cmd_vel."""


def sim_bridge_node() -> int:
    """``ros2 run esc_sim_bridge sim_bridge_node``:
    :func:`esc.ros.entry.start` imports the node's module and runs its ``main()``; a stop
    while it imports exits 0."""
    from esc.ros.entry import start

    return start("esc_sim_bridge.sim_bridge_node", "sim_bridge_node")
