# A class hypothesis with an optional 3D pose (vision_msgs/ObjectHypothesisWithPose).
esc_interfaces/ObjectHypothesis hypothesis
# Pose in header.frame_id of the enclosing detection; all zeros with covariance -1 when unknown.
geometry_msgs/PoseWithCovariance pose
