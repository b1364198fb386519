"""PyBullet bridge standing in for the robot: RGB-D camera, odometry, clock, cmd_vel."""
