# All frontiers of one map update and, when the planner scored them, the decision.
# header: stamp of the observation the map comes from; frame_id "map".
std_msgs/Header header
esc_interfaces/Frontier[] frontiers
# Rule names in PSL notation, e.g. "1.0: IsCooccur(G,O) & IsNearObj(F,O) -> Choose(F)".
string[] rule_names
# id of the chosen frontier; valid only when has_choice is true.
bool has_choice
uint32 chosen_id
# Planner method ("esc", "gow", ...) and solver ("onehot", "admm", "psl"); empty from mapping.
string method
string solver
