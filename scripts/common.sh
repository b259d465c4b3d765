# Sourced by the scripts in this folder: where things are, and the one way this package is built.
# (No `set -u`: devel/setup.bash does not survive it; see shared/docs/ros-on-debian.md, pitfall 8.)

ARDRONE_NAV_ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
ARDRONE_NAV_WS=${ARDRONE_NAV_WS:-$ARDRONE_NAV_ROOT/.ws}
export ARDRONE_NAV_WS                    # the simulator finds the extracted textures in $ARDRONE_NAV_WS/textures
ARDRONE_NAV_BIN=$ARDRONE_NAV_WS/devel/lib/ardrone_nav
export ROS_HOSTNAME=localhost           # roslaunch dies on an unresolvable hostname; keeps traffic on loopback
export ROS_HOME=$ARDRONE_NAV_WS/ros_home  # logs stay in the workspace, not in ~/.ros
export PYENV_VERSION=system              # ROS's Python is Debian's /usr/bin/python3, not pyenv's

# Builds the package (and, with "tests", its tests) in the workspace $ARDRONE_NAV_WS, creating it on first use.
ardrone_nav_build() {
  local targets=("$@")
  mkdir -p "$ARDRONE_NAV_WS/src" "$ROS_HOME"
  [ -e "$ARDRONE_NAV_WS/src/ardrone_nav" ] || ln -s "$ARDRONE_NAV_ROOT" "$ARDRONE_NAV_WS/src/ardrone_nav"
  # Pitfall 5: rostest's environment is cached at the first configure; the generated Python modules' folder must exist.
  mkdir -p "$ARDRONE_NAV_WS/devel/lib/python3/dist-packages"
  local jobs
  jobs=$(nproc 2>/dev/null || echo 2)
  (cd "$ARDRONE_NAV_WS" && catkin_make -j"$jobs" "${targets[@]}" \
      -DPYTHON_EXECUTABLE=/usr/bin/python3 -DPython3_EXECUTABLE=/usr/bin/python3 \
      -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCATKIN_ENABLE_TESTING=ON -DARDRONE_NAV_WERROR=ON) \
      > "$ARDRONE_NAV_WS/build.log" 2>&1 || {
    tail -n 60 "$ARDRONE_NAV_WS/build.log"
    echo "build failed; the whole log is $ARDRONE_NAV_WS/build.log" >&2
    return 1
  }
  # The default world's textures that Debian ships inside zip archives (idempotent, quick when present).
  /usr/bin/python3 "$ARDRONE_NAV_ROOT/scripts/extract_textures.py" --out "$ARDRONE_NAV_WS/textures" > /dev/null
  # shellcheck disable=SC1091
  source "$ARDRONE_NAV_WS/devel/setup.bash"
}
