# Shared by scripts/demo, scripts/test and the other scripts: installs what is missing, builds
# the catkin workspace in <repo>/.ws (ignored by git), and sets up its environment.
# Source it; it defines REPO, WS and the functions below.

set -euo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
WS="${MAP_BUILDER_WS:-$REPO/.ws}"
# ROS tooling needs Debian's interpreter, not a pyenv or venv python3 earlier on PATH.
export PATH="/usr/bin:/bin:/usr/sbin:/sbin:$PATH"

MB_APT_PACKAGES=(
  build-essential cmake catkin python3-catkin-pkg catkin-lint
  ros-core-dev libnodeletlib-dev libnodeletlib-tools python3-nodelet pluginlib-dev libnav-msgs-dev libvisualization-msgs-dev libtf2-ros-dev
  librostest-dev python3-rostest python3-rosservice python3-rostopic python3-roslaunch rosbash
  python3-yaml python3-nav-msgs python3-geometry-msgs python3-visualization-msgs python3-std-msgs
  liboctomap-dev octomap-tools libfcl-dev libassimp-dev libcoin-dev libsdformat-dev liburdfdom-dev libtinyxml2-dev libeigen3-dev libgtest-dev
  libgdal-dev libfreeimage-dev libxxhash-dev nlohmann-json3-dev
  pybind11-dev python3-dev python3-numpy python3-pytest clang-format
)

log() { printf '[map_builder] %s\n' "$*" >&2; }

as_root() {
  if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi
}

# Installs the Debian packages that are not installed yet (apt-get update only when needed).
ensure_packages() {
  local missing=() pkg
  for pkg in "${MB_APT_PACKAGES[@]}" "$@"; do
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
  done
  if [ ${#missing[@]} -gt 0 ]; then
    log "installing: ${missing[*]}"
    as_root apt-get update -qq
    as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  fi
}

# True when the system (not this repository) provides octomap_msgs.
system_has_octomap_msgs() {
  [ -f /usr/share/octomap_msgs/package.xml ] || [ -f /opt/ros/noetic/share/octomap_msgs/package.xml ]
}

# $WS/src/map_builder: a folder of links to the checkout's top-level entries. A link to the
# checkout itself would put $WS/src below the package it holds, and rosrun's `find -L` over the
# package folder would print "File system loop detected" on every call.
link_package() {
  local pkg="$WS/src/map_builder" entry name ws_real
  ws_real=$(realpath -m "$WS")
  [ -L "$pkg" ] && rm -f "$pkg"   # the earlier layout: one link to the checkout
  mkdir -p "$pkg"
  for entry in "$pkg"/* "$pkg"/.[!.]*; do   # links to entries since removed from the checkout
    if [ -L "$entry" ] && [ ! -e "$entry" ]; then rm -f "$entry"; fi
  done
  for entry in "$REPO"/* "$REPO"/.[!.]*; do
    [ -e "$entry" ] || continue
    name=$(basename "$entry")
    case "$name" in .git | .ws | build* | demo_output | MapData) continue ;; esac
    [ "$(realpath -m "$entry")" = "$ws_real" ] && continue
    ln -sfn "$entry" "$pkg/$name"
  done
}

# Lays out $WS/src with this repository (and its octomap_msgs where the system has none), builds it.
build_workspace() {
  mkdir -p "$WS/src"
  link_package
  if system_has_octomap_msgs; then
    rm -f "$WS/src/octomap_msgs"
  else
    ln -sfn "$REPO/octomap_msgs" "$WS/src/octomap_msgs"
  fi
  log "building the catkin workspace in $WS"
  (cd "$WS" && catkin_make -DPYTHON_EXECUTABLE=/usr/bin/python3 -DCMAKE_BUILD_TYPE=Release "$@" >"$WS/build.log" 2>&1) || {
    tail -n 60 "$WS/build.log" >&2
    log "build failed; full log: $WS/build.log"
    return 1
  }
}

source_workspace() {
  set +u
  # shellcheck disable=SC1091
  source "$WS/devel/setup.bash"
  set -u
}

# The xacro tests run the `xacro` command, which Debian 12 does not package: without one on PATH,
# pip's goes into $WS/xacro_venv and only its `xacro` into $WS/tools/bin (the venv's python must not
# shadow Debian's). Prints the folder to put on PATH; fails (the tests then skip) if pip cannot.
setup_xacro() {
  local venv="$WS/xacro_venv"
  mkdir -p "$WS/tools/bin"
  if command -v xacro >/dev/null 2>&1 && [ "$(command -v xacro)" != "$WS/tools/bin/xacro" ]; then
    echo "$WS/tools/bin"
    return 0
  fi
  if [ ! -x "$venv/bin/xacro" ]; then
    /usr/bin/python3 -m venv --help >/dev/null 2>&1 || ensure_packages python3-venv >&2 || return 1
    { /usr/bin/python3 -m venv "$venv" && "$venv/bin/python" -m pip install -q xacro; } >"$WS/xacro_pip.log" 2>&1 || return 1
  fi
  ln -sfn "$venv/bin/xacro" "$WS/tools/bin/xacro"
  echo "$WS/tools/bin"
}

# A TCP port nobody listens on, for a private roscore.
free_port() {
  /usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1]); s.close()'
}
