# All detections of one image for one prompt: vision_msgs/Detection2DArray, field for field.
# The graph uses vision_msgs' own type when it is installed; this copy stands in for it on a
# machine without vision_msgs (no ROS 2 install and no vendor build), so the same code reads
# both. What the detections mean (prompt phrases, backend, model) is on /esc/detections/info.
# header: stamp and frame_id of the image the detections come from.
std_msgs/Header header
esc_interfaces/Detection2D[] detections
