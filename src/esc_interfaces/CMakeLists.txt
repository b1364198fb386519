cmake_minimum_required(VERSION 3.16)
project(esc_interfaces)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(nav_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  # 2D detection, following vision_msgs field names and structure.
  "msg/Point2D.msg"
  "msg/Pose2D.msg"
  "msg/BoundingBox2D.msg"
  "msg/ObjectHypothesis.msg"
  "msg/ObjectHypothesisWithPose.msg"
  "msg/Detection2D.msg"
  "msg/Detection2DArray.msg"
  "msg/DetectionInfo.msg"
  # Commonsense priors.
  "msg/PriorTable.msg"
  # Semantic map.
  "msg/ObjectInstance.msg"
  "msg/SemanticMap.msg"
  # Frontiers and their PSL scores.
  "msg/Frontier.msg"
  "msg/FrontierArray.msg"
  # Node status.
  "msg/Status.msg"
  # Simulation.
  "msg/InstanceTable.msg"
  "msg/EpisodeMetrics.msg"
  "msg/NavAction.msg"
  "srv/ResetEpisode.srv"
  # Object search.
  "action/FindObject.action"
  DEPENDENCIES builtin_interfaces std_msgs geometry_msgs nav_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
