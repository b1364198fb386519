# The ObjectNav metrics of one finished episode (Habitat definitions; see esc.sim.metrics).
std_msgs/Header header
string episode_id
int64 house_seed
string goal
# "stopped" (the agent called STOP) or "max_steps".
string reason
bool success
float32 spl
float32 softspl
# Geodesic distance from the start / from the end to the nearest goal view point, metres.
float32 d0_m
float32 distance_to_goal_m
# Sum of Euclidean steps, metres.
float32 path_length_m
uint32 steps
bool goal_ever_in_view
bool stuck
# Geodesic distance from each chosen frontier to the nearest goal view point, metres.
float32[] frontier_distances_m
