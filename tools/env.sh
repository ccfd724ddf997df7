# Source this file to get arlight's ROS 2 environment in a shell:  . tools/env.sh
# It only sets variables; `tools/setup.sh` (run by ./arlight and make) installs what they point at.
# Why each variable: docs/setup.md, "A ROS shell".
_arlight_root="$(cd "$(dirname "${BASH_SOURCE[0]:-$0}")/.." && pwd)"
export ARLIGHT_ROOT="$_arlight_root"
export ARLIGHT_PREFIX="$_arlight_root/.ros/venv"
export ROS_DISTRO=jazzy ROS_VERSION=2 ROS_PYTHON_VERSION=3
export AMENT_PREFIX_PATH="$ARLIGHT_PREFIX"
# r2r keys its generated bindings on AMENT_PREFIX_PATH/CMAKE_PREFIX_PATH/IDL_PACKAGE_FILTER only,
# not on the .msg files: a second CMAKE_PREFIX_PATH entry named after the hash of our built
# interface packages (tools/setup.sh's stamps) makes it regenerate when msgs/ changes, and when
# tools/ros-requirements.txt does (a message wheel such as diagnostic_msgs added to the prefix):
# those stamps hash the fixes stamp, which hashes the wheel list's. The entry is a folder that
# does not exist, which CMake and r2r skip.
_arlight_ifaces="$({ cat "$_arlight_root"/.ros/stamps/msgs-* 2>/dev/null || true; } | sha256sum | cut -c1-12)"
export CMAKE_PREFIX_PATH="$ARLIGHT_PREFIX:$_arlight_root/.ros/interfaces-$_arlight_ifaces"
_arlight_ld="$ARLIGHT_PREFIX/lib"
for _d in "$ARLIGHT_PREFIX"/lib/python3.11/site-packages/ros_*.libs; do
  [ -d "$_d" ] && _arlight_ld="$_arlight_ld:$_d"
done
export LD_LIBRARY_PATH="$_arlight_ld${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
export PYTHONPATH="$ARLIGHT_PREFIX/lib/python3.11/site-packages"
export PATH="$ARLIGHT_PREFIX/bin:$PATH"
export _ROS_WHEELS_BOOTSTRAP_COMPLETE=1
export RMW_IMPLEMENTATION=rmw_fastrtps_cpp
# DDS stays on this host (config/fastdds.xml: loopback only) unless ARLIGHT_NETWORK=hosts
# (config/fastdds-hosts.xml; docs/graph.md, "Across hosts"). A profile of the user's own wins;
# one of ours left by an earlier sourcing is replaced by the mode's.
case "${FASTRTPS_DEFAULT_PROFILES_FILE:-}" in
  "" | "$_arlight_root"/config/fastdds*.xml) _arlight_ours=1 ;;
  *) _arlight_ours=0 ;;
esac
if [ "${ARLIGHT_NETWORK:-loopback}" = hosts ]; then
  [ "$_arlight_ours" = 1 ] && export FASTRTPS_DEFAULT_PROFILES_FILE="$_arlight_root/config/fastdds-hosts.xml"
  [ "${ROS_AUTOMATIC_DISCOVERY_RANGE:-SYSTEM_DEFAULT}" = SYSTEM_DEFAULT ] && export ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET
else
  [ "$_arlight_ours" = 1 ] && export FASTRTPS_DEFAULT_PROFILES_FILE="$_arlight_root/config/fastdds.xml"
  case "${ROS_STATIC_PEERS:+peers}${ROS_AUTOMATIC_DISCOVERY_RANGE:-}" in
    "" | SYSTEM_DEFAULT | LOCALHOST) ;;
    *) echo "arlight: ROS_STATIC_PEERS or ROS_AUTOMATIC_DISCOVERY_RANGE is set, but DDS stays on loopback; export ARLIGHT_NETWORK=hosts before sourcing tools/env.sh to reach other hosts" >&2 ;;
  esac
  # The profile binds loopback and finds peers there; rmw's LOCALHOST mode would add a UDP
  # transport of its own on every interface.
  export ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT
fi
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-47}"
export ROS_LOG_DIR="$_arlight_root/target/ros-log"
export WGPU_BACKEND="${WGPU_BACKEND:-vulkan}"
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp}"
unset _arlight_root _arlight_ld _d _arlight_ifaces _arlight_ours
