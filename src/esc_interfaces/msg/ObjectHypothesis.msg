# One class hypothesis (vision_msgs/ObjectHypothesis).
# class_id: the prompt phrase the region was grounded to, e.g. "toilet" or "living room".
string class_id
# Detector confidence in [0, 1].
float64 score
