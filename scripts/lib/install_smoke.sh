#!/usr/bin/env bash
# Launch smoke test from the install space: a private roscore, map_builder.launch with an
# initial grid, then the latched map, a set_grid and a fit_grid call; and no installed executable
# links FCL. Exits non-zero on any failure.
set -euo pipefail
install_space="$1"
set +u
# shellcheck disable=SC1091
source "$install_space/setup.bash"
set -u
port=$(/usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
export ROS_MASTER_URI="http://127.0.0.1:$port" ROS_HOSTNAME=127.0.0.1
export ROS_LOG_DIR
ROS_LOG_DIR=$(mktemp -d)
pids=()
trap 'for p in "${pids[@]}"; do kill -INT "$p" 2>/dev/null || true; done; wait 2>/dev/null || true' EXIT
share=$(rospack find map_builder)
case "$share" in "$install_space"/*) ;; *) echo "map_builder found at $share, not in $install_space"; exit 1 ;; esac
# FCL is the reference of the tests and the benchmark only: the installed node, nodelet and CLI
# must not load it (doc/layout.md).
for binary in "$install_space"/lib/map_builder/map_builder_node "$install_space"/lib/map_builder/map_builder_cli \
  "$install_space"/lib/libmap_builder_nodelet.so; do
  [ -e "$binary" ] || { echo "not installed: $binary"; exit 1; }
  if ldd "$binary" | grep -q 'libfcl'; then echo "$binary links FCL:"; ldd "$binary" | grep fcl; exit 1; fi
done
roscore -p "$port" >"$ROS_LOG_DIR/roscore.log" 2>&1 &
pids+=($!)
for _ in $(seq 100); do rostopic list >/dev/null 2>&1 && break; sleep 0.2; done
roslaunch map_builder map_builder.launch initial_grid:="$share/config/demo_grid.yaml" \
  probability_data_file:="$ROS_LOG_DIR/MapData/" >"$ROS_LOG_DIR/launch.log" 2>&1 &
pids+=($!)
if ! timeout 60 rostopic echo -n 1 /map_metadata >"$ROS_LOG_DIR/metadata.txt" 2>&1; then
  echo "no latched /map_metadata from the installed node"; cat "$ROS_LOG_DIR/launch.log"; exit 1
fi
grep -q "width: 164" "$ROS_LOG_DIR/metadata.txt" || { cat "$ROS_LOG_DIR/metadata.txt"; exit 1; }
response=$(timeout 60 rosservice call /set_grid -- 0 0 0 0.1 80 60 12 0)
grep -q "success: True" <<<"$response" || { echo "$response"; exit 1; }
response=$(timeout 60 rosservice call /fit_grid "{grid_size: 0.1, margin: 0.2}")
grep -q "success: True" <<<"$response" || { echo "$response"; exit 1; }
echo "install space OK: $share"
