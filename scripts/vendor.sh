#!/usr/bin/env bash
# ROS 2 Jazzy packages with no PyPI wheel, from ../shared/vendor (unmodified upstream source),
# used only when the system has no ROS 2 of its own (a full install's packages win):
#   - Python tools into the venv: ros2cli (the `ros2` command), launch, launch_ros, ros2launch
#     (`ros2 launch`), rosidl_runtime_py;
#   - packages unpacked under .stamps/vendor-src/ for setup.sh's colcon build into the
#     workspace: composition_interfaces (launch_ros imports it at start), the tf2 stack (tf2,
#     tf2_msgs, tf2_py, tf2_ros_py) and vision_msgs (about 70 s of colcon here, once; colcon
#     rebuilds them only when their sources change).
# Idempotent: each part is redone only when its archives change (hash stamps in .stamps/).
# Called by scripts/setup.sh with the venv's python as $1.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
PY="$1"
VENDOR="${ESC_VENDOR_DIR:-$root/../shared/vendor}"
log() { printf '\033[1m[vendor]\033[0m %s\n' "$*"; }
mkdir -p .stamps

if [ -f /opt/ros/jazzy/setup.bash ]; then
  log "ROS 2 Jazzy is installed in /opt/ros/jazzy: its ros2, launch and interfaces are used"
  rm -rf .stamps/vendor-src
  exit 0
fi
if [ ! -d "$VENDOR" ]; then
  log "no $VENDOR and no system ROS 2: the ros2 command and ros2 launch are not installed;" \
      "the tests that need them are skipped"
  rm -rf .stamps/vendor-src
  exit 0
fi

hash_of() { cat "$@" | sha256sum | cut -c1-16; }

tools=(ros2cli-jazzy launch-jazzy launch_ros-jazzy rosidl_runtime_py-jazzy)
archives=()
for t in "${tools[@]}"; do archives+=("$VENDOR/$t.tar.gz"); done
h=$(hash_of "${archives[@]}" "${BASH_SOURCE[0]}")
if [ "$(cat .stamps/vendor-tools 2>/dev/null)" != "$h" ] || [ ! -x .venv/bin/ros2 ]; then
  log "installing ros2cli, launch and launch_ros from $VENDOR into the venv"
  tmp=$(mktemp -d)
  for a in "${archives[@]}"; do tar xzf "$a" -C "$tmp"; done
  # --no-deps: their requirements name ROS packages by ROS names, which the wheels provide
  # under other distribution names; what they import from PyPI is in requirements.txt.
  "$PY" -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation \
    "$tmp"/rosidl_runtime_py \
    "$tmp"/ros2cli/{ros2cli,ros2pkg,ros2run,ros2topic,ros2node,ros2param,ros2service,ros2action,ros2interface,ros2lifecycle} \
    "$tmp"/launch/{launch,launch_xml,launch_yaml} "$tmp"/launch_ros/{launch_ros,ros2launch} \
    2> >(grep -v "is ignored: it is neither a file nor a directory" >&2)
  rm -rf "$tmp"
  echo "$h" > .stamps/vendor-tools
fi

# Interface packages: unpacked for colcon (setup.sh adds .stamps/vendor-src to its base paths).
mkdir -p .stamps/vendor-src
for name in rcl_interfaces-jazzy-composition geometry2-jazzy-tf2 vision_msgs-ros2; do
  a="$VENDOR/$name.tar.gz"
  h=$(hash_of "$a")
  if [ "$(cat ".stamps/vendor-src/$name.hash" 2>/dev/null)" != "$h" ]; then
    log "unpacking $name for the colcon build"
    rm -rf ".stamps/vendor-src/$name"
    mkdir -p ".stamps/vendor-src/$name"
    tar xzf "$a" -C ".stamps/vendor-src/$name"
    echo "$h" > ".stamps/vendor-src/$name.hash"
  fi
done

# nav2_msgs' NavigateToPose action, for the planner's `drive: navigate_to_pose`. The whole
# nav2_msgs (about 30 interfaces and nav2_common's CMake macros) takes 5-7 min of colcon here;
# the planner needs one action. The action file is taken unmodified from the vendored
# navigation2 archive and generated in a package of the same name with only that action: the
# type (and its RIHS01 type hash, which depends only on the action's own definition and the
# types it uses) is the real nav2_msgs/action/NavigateToPose, so a real Nav2's bt_navigator
# serves it. A full ROS 2 install's nav2_msgs is used instead when there is one (above).
a="$VENDOR/navigation2-jazzy-nav2_msgs.tar.gz"
if [ -f "$a" ]; then
  h=$(hash_of "$a" "${BASH_SOURCE[0]}")
  d=".stamps/vendor-src/nav2_msgs-navigate_to_pose/nav2_msgs"
  if [ "$(cat ".stamps/vendor-src/nav2_msgs-navigate_to_pose.hash" 2>/dev/null)" != "$h" ]; then
    log "unpacking nav2_msgs/action/NavigateToPose for the colcon build"
    rm -rf ".stamps/vendor-src/nav2_msgs-navigate_to_pose"
    mkdir -p "$d/action"
    tar xzf "$a" -O navigation2/nav2_msgs/action/NavigateToPose.action > "$d/action/NavigateToPose.action"
    version=$(tar xzf "$a" -O navigation2/nav2_msgs/package.xml | sed -n 's:.*<version>\(.*\)</version>.*:\1:p')
    cat > "$d/package.xml" <<XML
<?xml version="1.0"?>
<package format="3">
  <name>nav2_msgs</name>
  <version>${version:-1.3.0}</version>
  <description>nav2_msgs/action/NavigateToPose only, generated from the vendored navigation2
    source by esc-ros's scripts/vendor.sh (a full ROS 2 install's nav2_msgs replaces it).</description>
  <maintainer email="esc-ros@example.org">esc-ros developers</maintainer>
  <license>Apache-2.0</license>
  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <depend>builtin_interfaces</depend>
  <depend>geometry_msgs</depend>
  <depend>action_msgs</depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>
  <export><build_type>ament_cmake</build_type></export>
</package>
XML
    cat > "$d/CMakeLists.txt" <<'CMAKE'
cmake_minimum_required(VERSION 3.8)
project(nav2_msgs)
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(action_msgs REQUIRED)
rosidl_generate_interfaces(${PROJECT_NAME} "action/NavigateToPose.action"
  DEPENDENCIES builtin_interfaces geometry_msgs action_msgs)
ament_export_dependencies(rosidl_default_runtime)
ament_package()
CMAKE
    echo "$h" > ".stamps/vendor-src/nav2_msgs-navigate_to_pose.hash"
  fi
fi
