# Health and progress of one esc node, for humans and supervisors.
uint8 OK=0
uint8 WARN=1
uint8 ERROR=2

std_msgs/Header header
# Fully qualified node name.
string node
# OK, WARN or ERROR.
uint8 level
# What the node is doing, e.g. "idle", "loading_model", "exploring", "navigating_to_goal".
string phase
# One human-readable line; never contains secrets.
string message
