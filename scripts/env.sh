# Source this file to use the workspace: the venv, the ROS prefix, the built packages.
#   source scripts/env.sh
# Safe to source more than once.
_esc_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export ESC_ROOT="$_esc_root"
export VIRTUAL_ENV="$_esc_root/.venv"
case ":$PATH:" in *":$VIRTUAL_ENV/bin:"*) ;; *) export PATH="$VIRTUAL_ENV/bin:$PATH" ;; esac
# The venv prefix is the ROS prefix of the PyPI wheels. Set both before sourcing the install
# space, which otherwise replaces an unset AMENT_PREFIX_PATH with the workspace alone.
case ":${AMENT_PREFIX_PATH:-}:" in *":$VIRTUAL_ENV:"*) ;; *)
  export AMENT_PREFIX_PATH="$VIRTUAL_ENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}" ;; esac
case ":${CMAKE_PREFIX_PATH:-}:" in *":$VIRTUAL_ENV:"*) ;; *)
  export CMAKE_PREFIX_PATH="$VIRTUAL_ENV${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}" ;; esac
if [ -f "$_esc_root/install/setup.bash" ]; then
  # colcon's setup scripts read unset variables: relax `set -u` while sourcing them.
  case $- in *u*) _esc_nounset=1; set +u ;; *) _esc_nounset= ;; esac
  # shellcheck disable=SC1091
  COLCON_CURRENT_PREFIX="$_esc_root/install" . "$_esc_root/install/setup.bash"
  [ -n "$_esc_nounset" ] && set -u
  unset _esc_nounset
fi
# Images cross processes through one 16 MB shared-memory transport (docs/topics.md).
export FASTRTPS_DEFAULT_PROFILES_FILE="${FASTRTPS_DEFAULT_PROFILES_FILE:-$_esc_root/src/esc_bringup/config/fastdds_shm.xml}"
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
unset _esc_root
