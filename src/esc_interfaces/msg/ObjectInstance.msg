# One object instance of the semantic map.
uint32 id
# Prompt phrase the detections were grounded to.
string label
# Highest detection confidence fused into the instance, in [0, 1].
float32 score
# Position in the map frame, metres (z: height of the projected box centre).
geometry_msgs/Point position
# Number of detections fused into this instance.
uint32 observations
# Its extent: the cells its detections covered, row-major indices (row * width + column) into
# the grid of the SemanticMap that carries it (empty: not known).
uint32[] cells
