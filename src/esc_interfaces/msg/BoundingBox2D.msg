# An axis-aligned (theta = 0) or rotated box in an image (vision_msgs/BoundingBox2D).
# center: the box centre in pixels, x to the right, y down, origin at the top-left pixel corner.
esc_interfaces/Pose2D center
# Full width and height of the box, in pixels.
float64 size_x
float64 size_y
