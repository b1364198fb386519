# One detected region of an image (vision_msgs/Detection2D).
std_msgs/Header header
# Class hypotheses, best first.
esc_interfaces/ObjectHypothesisWithPose[] results
esc_interfaces/BoundingBox2D bbox
# Optional tracking or instance id; empty when none.
string id
