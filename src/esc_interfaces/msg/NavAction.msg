# One discrete action of the benchmark's action space (Habitat ObjectNav, the ESC paper's
# section 4.1), published by planner_node on /esc/action when action_space is discrete and
# executed by sim_bridge_node: one message, one step. Robots drive with /cmd_vel instead.
uint8 STOP=0
# 0.25 m along the heading (sim_bridge_node's max_step_m); slides along walls.
uint8 MOVE_FORWARD=1
# 30 degrees counter-clockwise (max_turn_deg).
uint8 TURN_LEFT=2
# 30 degrees clockwise.
uint8 TURN_RIGHT=3
# Tilt the camera 30 degrees up (look_deg), within max_tilt_deg.
uint8 LOOK_UP=4
# Tilt the camera 30 degrees down.
uint8 LOOK_DOWN=5

# Stamp of the observation this action answers; frame_id unused.
std_msgs/Header header
# One of the constants above.
uint8 action
