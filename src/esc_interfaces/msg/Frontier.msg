# One frontier (border between known free space and unknown space) with its PSL scoring.
uint32 id
# Centroid cell of the frontier cluster, in the map frame, metres.
geometry_msgs/Point position
# Number of grid cells in the cluster.
uint32 size_cells
# Path distance from the robot on the inflated obstacle map, metres (inf when unreachable).
float32 path_distance_m
# False when filtered out (closer than d_f, unreachable); only candidates are scored.
bool candidate
# Total weighted distance to satisfaction of the one-hot assignment choosing this frontier
# (lower is better); NaN when not scored.
float32 total_loss
# Contribution of each rule to total_loss, same length as FrontierArray.rule_names.
float32[] rule_losses
