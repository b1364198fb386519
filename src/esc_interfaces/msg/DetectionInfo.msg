# What perception_node's detections mean; latched on /esc/detections/info, sent again when
# the goal changes. A detection's class_id is one of these phrases.
std_msgs/Header header
# The goal the object prompt was built for (empty: none yet).
string goal
# The grounded prompt phrases, in prompt order, of /esc/detections/objects and .../rooms.
string[] object_phrases
string[] room_phrases
# Detection backend, e.g. "sim" or "transformers", and its model id.
string backend
string model
# Detections below this score are not published.
float32 threshold
