"""Navigation map, semantic map and frontiers from depth, pose and detections."""
