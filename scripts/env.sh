# shellcheck shell=bash
# The one environment file of shepherd. Every script sources it; to use the stack by hand:
#   source scripts/env.sh
# It activates .venv (PATH, VIRTUAL_ENV), sources the colcon install of ros2_ws/ and puts the venv
# prefix (the ROS 2 "underlay" installed from PyPI wheels) on AMENT_PREFIX_PATH and
# CMAKE_PREFIX_PATH. Created by scripts/setup; safe to source more than once.
# On a full ROS 2 Jazzy install (no .venv), it sources /opt/ros/jazzy first and skips the venv.

_shepherd_here="${BASH_SOURCE[0]:-$0}"
SHEPHERD_ROOT="$(cd "$(dirname "$_shepherd_here")/.." && pwd)"
export SHEPHERD_ROOT
unset _shepherd_here

# Colcon's setup scripts reference unset variables; tolerate callers running with `set -u`.
_shepherd_had_u=0
case $- in *u*) _shepherd_had_u=1; set +u ;; esac

_shepherd_prepend() {  # _shepherd_prepend VAR DIR: put DIR first in VAR, without duplicates
  local var="$1" dir="$2" cur
  cur="${!var:-}"
  cur=":${cur}:"
  cur="${cur//:${dir}:/:}"
  cur="${cur#:}"; cur="${cur%:}"
  if [ -n "$cur" ]; then export "$var=${dir}:${cur}"; else export "$var=${dir}"; fi
}
_shepherd_append() {  # _shepherd_append VAR DIR: add DIR last in VAR unless present
  local var="$1" dir="$2" cur
  cur="${!var:-}"
  case ":${cur}:" in
    *":${dir}:"*) ;;
    *) if [ -n "$cur" ]; then export "$var=${cur}:${dir}"; else export "$var=${dir}"; fi ;;
  esac
}

SHEPHERD_VENV="${SHEPHERD_VENV:-$SHEPHERD_ROOT/.venv}"
export SHEPHERD_VENV
if [ -x "$SHEPHERD_VENV/bin/python" ]; then
  export VIRTUAL_ENV="$SHEPHERD_VENV"
  _shepherd_prepend PATH "$SHEPHERD_VENV/bin"
elif [ -f /opt/ros/jazzy/setup.bash ] && [ -z "${AMENT_PREFIX_PATH:-}" ]; then
  # shellcheck disable=SC1091
  source /opt/ros/jazzy/setup.bash
fi

if [ -f "$SHEPHERD_ROOT/ros2_ws/install/setup.bash" ]; then
  # shellcheck disable=SC1091
  source "$SHEPHERD_ROOT/ros2_ws/install/setup.bash"
fi

# colcon's setup.bash leaves only the workspace packages on AMENT_PREFIX_PATH (the venv has no
# local_setup.*): add the venv prefix back, or get_package_share_directory('std_msgs') fails.
if [ -x "$SHEPHERD_VENV/bin/python" ]; then
  _shepherd_append AMENT_PREFIX_PATH "$SHEPHERD_VENV"
  _shepherd_append CMAKE_PREFIX_PATH "$SHEPHERD_VENV"
fi

export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
# Keep DDS discovery on this host unless the caller asks for more: the Fast DDS profile
# ros2_ws/src/shepherd_sim/dds/localhost_fleet.xml (loopback, UDPv4, up to 120 participants per
# domain; read with the SYSTEM_DEFAULT range: LOCALHOST would replace it and stop at 32).
# A caller's own ROS_AUTOMATIC_DISCOVERY_RANGE or FASTRTPS_DEFAULT_PROFILES_FILE is kept.
if [ -z "${ROS_AUTOMATIC_DISCOVERY_RANGE:-}" ]; then
  export ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT
  export FASTRTPS_DEFAULT_PROFILES_FILE="${FASTRTPS_DEFAULT_PROFILES_FILE:-$SHEPHERD_ROOT/ros2_ws/src/shepherd_sim/dds/localhost_fleet.xml}"
fi
export PYTHONUNBUFFERED=1
export SHEPHERD_ENV=1

unset -f _shepherd_prepend _shepherd_append
if [ "$_shepherd_had_u" = 1 ]; then set -u; fi
unset _shepherd_had_u
