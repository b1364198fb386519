# Ground truth of the simulator's semantic sensor: what each instance id in
# /sim/semantic/instances is. Only the simulated detector may read it.
std_msgs/Header header
int64 house_seed
# Same length: instance id, its category ("toilet", "floor", "wall", ...), the room it is in
# (e.g. "bathroom_1") and that room's type (e.g. "bathroom").
uint32[] ids
string[] categories
string[] rooms
string[] room_types
