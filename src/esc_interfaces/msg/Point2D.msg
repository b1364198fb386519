# A point in an image, in pixels (vision_msgs/Point2D).
float64 x
float64 y
