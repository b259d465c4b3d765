# Sourced by the scripts in this folder: where things are, and the one way this package is built.
# (No `set -u`: devel/setup.bash does not survive it; docs/ros-on-debian.md, pitfall 8. The scripts that source
# this file set `-eo pipefail`, which ardrone_nav_build relies on to see the build's own exit status.)

ARDRONE_NAV_ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
ARDRONE_NAV_WS=${ARDRONE_NAV_WS:-$ARDRONE_NAV_ROOT/.ws}
export ARDRONE_NAV_WS                    # the simulator finds the extracted textures in $ARDRONE_NAV_WS/textures
ARDRONE_NAV_BIN=$ARDRONE_NAV_WS/devel/lib/ardrone_nav
export ROS_HOSTNAME=localhost           # keeps all ROS traffic on loopback (docs/ros-on-debian.md, pitfall 7)
export ROS_HOME=$ARDRONE_NAV_WS/ros_home  # logs stay in the workspace, not in ~/.ros
export PYENV_VERSION=system              # ROS's Python is Debian's /usr/bin/python3, not pyenv's

# "2 min 05 s" for a number of seconds; with -v NAME into that variable (no subshell: the progress calls it per line).
ardrone_nav_duration() {
  local into=""
  if [ "$1" = -v ]; then into=$2; shift 2; fi
  local s=$1 text
  if [ "$s" -ge 60 ]; then printf -v text '%d min %02d s' $((s / 60)) $((s % 60)); else text="$s s"; fi
  if [ -n "$into" ]; then printf -v "$into" '%s' "$text"; else printf '%s' "$text"; fi
}

# Fails, saying what to do, when the name localhost does not resolve. roslaunch resolves it whatever ROS_IP and
# ROS_HOSTNAME say (its local machine is hard-wired as "localhost"), and without it every launch dies after its
# timeout with "cannot resolve host address for machine [localhost]" in its log. A bare chroot or a minimal
# container without /etc/hosts is where this happens. The lookup is the one roslaunch makes.
ardrone_nav_check_localhost() {
  local who=$1
  /usr/bin/python3 -c 'import socket; socket.getaddrinfo("localhost", 0, 0, 0, socket.SOL_TCP)' 2>/dev/null && return 0
  echo "$who: the name localhost does not resolve on this machine, and roslaunch needs it (it calls its own" >&2
  echo "$who: machine \"localhost\" whatever ROS_IP or ROS_HOSTNAME say). Add it to /etc/hosts, as root:" >&2
  echo "$who:   echo '127.0.0.1 localhost' >> /etc/hosts" >&2
  echo "$who: (/etc/hosts is missing or has no localhost line: a bare chroot or a minimal container)" >&2
  return 1
}

# Reads the build's output on stdin: every line goes to the log file $1; stdout gets the progress of the make goals
# $2... On a terminal that is one line, rewritten in place (the goal, the compile's percentage and what it is doing);
# otherwise (a log, a pipe) a plain line each time a compile or link step passes a multiple of 10 %, so that CI logs
# stay short and a build with nothing to do prints nothing but its end.
_ardrone_nav_build_progress() {
  local log=$1 line pct=-1 shown=-1 doing="" tty=false cols=80 start=$SECONDS phase="" goal=0 work=false
  shift
  local goals=("$@") label=""
  [ ${#goals[@]} -gt 1 ] && label="${goals[0]} "
  if [ -t 1 ]; then
    tty=true
    cols=$(tput cols 2>/dev/null || echo 80)
  fi
  while IFS= read -r line; do
    printf '%s\n' "$line" >&3
    work=false
    case "$line" in
      '#### Running command: "cmake '*)
        phase="configuring (cmake)"
        $tty || echo "build: configuring (cmake)" ;;
      '#### Running command: "make cmake_check_build_system"'*) ;;
      '#### Running command: "make '*)
        phase="compiling"; pct=-1; shown=-1
        local command=${line#*\"}
        $tty || echo "build: compiling (${command%%\"*})" ;;
      '['*'%] '*)
        local p=${line#[}
        p=${p%%\%]*}
        p=${p// /}
        [[ "$p" =~ ^[0-9]+$ ]] || continue
        # One make run builds its goals one after the other ("all", then "tests"), each counting from 0 %.
        if [ "$p" -lt $((pct - 50)) ]; then
          shown=-1
          goal=$((goal + 1))
          [ "$goal" -lt ${#goals[@]} ] && label="${goals[$goal]} "
        fi
        pct=$p
        local what=${line#*%] }
        work=true
        case "$what" in
          "Building CXX object "*)
            what=${what#Building CXX object }
            local target=${what#*CMakeFiles/}
            target=${target%%.dir/*}
            local file=${what#*.dir/}
            doing="$target: ${file%.o}" ;;
          "Linking "*) doing="linking ${what##*/}" ;;
          "Built target "*) doing="${what#Built target }"; work=false ;;
          "Generating "*) doing="${what:0:60}" ;;
          *) doing="${what:0:60}" ;;
        esac
        ;;
      *) $tty || continue ;;
    esac
    local elapsed
    ardrone_nav_duration -v elapsed $((SECONDS - start))
    if $tty; then
      local text
      if [ "$pct" -ge 0 ] && [ "$phase" = compiling ]; then
        printf -v text 'build: %s%3d%% %s  %s' "$label" "$pct" "$elapsed" "$doing"
      else
        text="build: ${phase:-starting} $elapsed"
      fi
      printf '\r\033[K%s' "${text:0:$((cols - 1))}"
    elif $work && [ "$pct" -ge 0 ] && [ $((pct / 10)) -gt "$shown" ] && [ "$phase" = compiling ]; then
      shown=$((pct / 10))
      printf 'build: %s%3d%% after %s (%s)\n' "$label" "$pct" "$elapsed" "$doing"
    fi
  done 3>"$log"
  $tty && printf '\r\033[K'
  return 0
}

# Builds the package (and, with "tests", its tests) in the workspace $ARDRONE_NAV_WS, creating it on first use.
# The whole output goes to $ARDRONE_NAV_WS/build.log; the terminal sees the progress and, on failure, the log's end.
ardrone_nav_build() {
  local targets=("$@")
  mkdir -p "$ARDRONE_NAV_WS/src" "$ROS_HOME"
  [ -e "$ARDRONE_NAV_WS/src/ardrone_nav" ] || ln -s "$ARDRONE_NAV_ROOT" "$ARDRONE_NAV_WS/src/ardrone_nav"
  # Pitfall 5: rostest's environment is cached at the first configure; the generated Python modules' folder must exist.
  mkdir -p "$ARDRONE_NAV_WS/devel/lib/python3/dist-packages"
  local jobs start=$SECONDS
  jobs=$(nproc 2>/dev/null || echo 2)
  # The build's status, not the progress filter's: PIPESTATUS, so that a caller without pipefail sees a failure.
  (cd "$ARDRONE_NAV_WS" && catkin_make -j"$jobs" "${targets[@]}" \
      -DPYTHON_EXECUTABLE=/usr/bin/python3 -DPython3_EXECUTABLE=/usr/bin/python3 \
      -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCATKIN_ENABLE_TESTING=ON -DARDRONE_NAV_WERROR=ON \
      ${ARDRONE_NAV_CMAKE_EXTRA:+"$ARDRONE_NAV_CMAKE_EXTRA"}) 2>&1 \
      | _ardrone_nav_build_progress "$ARDRONE_NAV_WS/build.log" "${targets[@]}"
  local status=${PIPESTATUS[0]}
  if [ "$status" -ne 0 ]; then
    tail -n 60 "$ARDRONE_NAV_WS/build.log"
    echo "build failed after $(ardrone_nav_duration $((SECONDS - start))); the whole log is $ARDRONE_NAV_WS/build.log" >&2
    return 1
  fi
  echo "build: done in $(ardrone_nav_duration $((SECONDS - start)))"
  # The default world's textures that Debian ships inside zip archives (idempotent, quick when present).
  /usr/bin/python3 "$ARDRONE_NAV_ROOT/scripts/extract_textures.py" --out "$ARDRONE_NAV_WS/textures" > /dev/null
  # shellcheck disable=SC1091
  source "$ARDRONE_NAV_WS/devel/setup.bash"
}
