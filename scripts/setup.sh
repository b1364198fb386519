#!/usr/bin/env bash
# One-time (and every-time) set-up of the workspace; idempotent and incremental:
#   1. a virtualenv in .venv with the pinned requirements (reinstalled when they change),
#   2. the esc core and CLI installed into it (editable),
#   3. the ROS wheels' CMake files patched for this interpreter,
#   4. the ROS 2 tools with no wheel from ../shared/vendor when the system has no ROS
#      (scripts/vendor.sh),
#   5. colcon build of the ROS packages into install/.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
PYTHON="${PYTHON:-python3.11}"
command -v "$PYTHON" >/dev/null || PYTHON=python3
log() { printf '\033[1m[setup]\033[0m %s\n' "$*"; }
t0=$(date +%s)

if [ ! -x .venv/bin/python ]; then
  log "creating .venv with $($PYTHON --version)"
  "$PYTHON" -m venv .venv
fi
touch .venv/COLCON_IGNORE   # colcon must not crawl the venv
mkdir -p .stamps
req_hash=$(cat requirements.txt pyproject.toml | sha256sum | cut -c1-16)
if [ "$(cat .stamps/requirements 2>/dev/null)" != "$req_hash" ]; then
  log "installing pinned requirements (requirements.txt)"
  .venv/bin/python -m pip install --quiet --disable-pip-version-check -r requirements.txt \
    2> >(grep -v "is ignored: it is neither a file nor a directory" >&2)
  .venv/bin/python -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e . \
    2> >(grep -v "is ignored: it is neither a file nor a directory" >&2)
  .venv/bin/python scripts/patch_ros_wheels.py .venv
  echo "$req_hash" > .stamps/requirements
else
  log "requirements up to date"
fi

# ROS 2 packages with no wheel (ros2cli, launch) from ../shared/vendor when there is no system ROS.
bash scripts/vendor.sh .venv/bin/python
vendor_src=()
[ -d .stamps/vendor-src ] && vendor_src=(.stamps/vendor-src)

# shellcheck disable=SC1091
source scripts/env.sh
log "colcon build"
colcon --log-base log build --base-paths src esc_sim_bridge esc_perception esc_mapping \
  esc_reasoning esc_planner "${vendor_src[@]}" --symlink-install \
  --event-handlers console_cohesion- summary+ \
  --cmake-args -DPython3_EXECUTABLE="$VIRTUAL_ENV/bin/python" \
  -DPYTHON_EXECUTABLE="$VIRTUAL_ENV/bin/python" 2>&1 \
  | grep -v -e "^$" -e "doesn't contain any 'local_setup" | tail -n 20
test -f install/setup.bash || { echo "colcon build produced no install/setup.bash" >&2; exit 1; }
log "ready in $(( $(date +%s) - t0 )) s: source scripts/env.sh"
