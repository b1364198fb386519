# A robot with an Intel RealSense D4xx on realsense2_camera (ROS 2 wrapper 4.x), instead of the
# simulator: the camera driver, the robot's base and its TF (map -> odom -> base_link -> ...
# -> camera_color_optical_frame) come from the robot. Start the robot's nodes with the
# driver's topic names (docs/live.md, "A RealSense camera"):
#
#   ros2 launch realsense2_camera rs_launch.py align_depth.enable:=true
#   esc launch --nodes robot --camera realsense --goal toilet \
#     --params $(ros2 pkg prefix esc_bringup)/share/esc_bringup/params/realsense.yaml
#   # or: ros2 launch esc_bringup esc.launch.py nodes:=robot camera:=realsense \
#   #       params_file:=.../realsense.yaml goal:=toilet
#
# The driver publishes colour (rgb8) and depth aligned to colour (16UC1, millimetres; mapping
# converts it) with best-effort or reliable QoS, both of which the nodes take. Only the values
# that differ from the defaults (docs/parameters.md) are set here.
/**:
  ros__parameters:
    use_sim_time: false  # the robot's clock, no /clock

perception_node:
  ros__parameters:
    # A real open-vocabulary detector: the sim backend needs the simulator's semantic sensor.
    backend: transformers
    model: IDEA-Research/grounding-dino-tiny  # a hub id or a local folder with its weights
    local_files_only: false  # allow the first download of the weights
    threshold: 0.35  # Grounding DINO's box scores are lower than the sim detector's

mapping_node:
  ros__parameters:
    depth_max_m: 4.0  # a D435's depth error grows quadratically: keep the near range
    pose_source: tf  # the robot's TF, never the odometry fallback
    camera_frame: camera_color_optical_frame  # aligned depth is in the colour camera's frame

planner_node:
  ros__parameters:
    pose_source: tf
