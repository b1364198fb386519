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
h=$(hash_of "${archives[@]}")
if [ "$(cat .stamps/vendor-tools 2>/dev/null)" != "$h" ] || [ ! -x .venv/bin/ros2 ]; then
  log "installing ros2cli, launch and launch_ros from $VENDOR into the venv"
  tmp=$(mktemp -d)
  for a in "${archives[@]}"; do tar xzf "$a" -C "$tmp"; done
  # --no-deps: their requirements name ROS packages by ROS names, which the wheels provide
  # under other distribution names; what they import from PyPI is in requirements.txt.
  "$PY" -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation \
    "$tmp"/rosidl_runtime_py \
    "$tmp"/ros2cli/{ros2cli,ros2pkg,ros2run,ros2topic,ros2node,ros2param,ros2service,ros2action,ros2interface} \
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
