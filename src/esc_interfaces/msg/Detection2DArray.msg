# All detections of one image for one prompt (vision_msgs/Detection2DArray).
# header: stamp and frame_id of the image the detections come from.
std_msgs/Header header
esc_interfaces/Detection2D[] detections
# The prompt phrases that were grounded, in prompt order (not in vision_msgs).
string[] phrases
# Detection backend, e.g. "sim" or "transformers", and its model id (not in vision_msgs).
string backend
string model
