"""The PyBullet world that stands in for the robot: scene, kinematic robot, RGB-D camera."""
