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

# Periodic processing statistics (stats = true; every stats_period_s of wall time).
# A plain status line has stats = false and the fields below empty or zero.
bool stats
# Inputs processed per second over the last period (frames, decisions).
float32 rate_hz
# Latency of the processed inputs, ms (NaN: none yet); what is measured is the node's own:
# perception frame -> detections, mapping depth frame -> maps that include it,
# planner camera frame -> first command decided on maps that include it.
float32 latency_ms_p50
float32 latency_ms_p95
# Inputs processed since start.
uint32 processed
# Inputs dropped since start, by reason (e.g. stale, no_pose, bad_input), as two lists.
string[] drop_reasons
uint32[] drop_counts
# Inputs that are stale now (topic names), empty when none.
string[] stale_inputs
