# A position and orientation in an image (vision_msgs/Pose2D).
# position: pixels; theta: radians, counter-clockwise.
esc_interfaces/Point2D position
float64 theta
