#!/usr/bin/env bash
# lingo-ros2 (runtime/ros2, docs/guides/ros2.md) against real ROS 2: an rclpy node on Fast DDS
# (the ros-kilted-* wheels of scripts/ros2/requirements.txt, installed into the
# project-local .pydeps/ros2 venv and reused while the list is unchanged) and a perception node on
# cyclonedds, all inside a network namespace with only loopback up and a fixed domain id, so no
# discovery traffic leaves the process group.
#
# vision_msgs, which has no wheel, is generated for rclpy from scripts/ros2/msgs/vision_msgs with
# the rosidl build tools of scripts/ros2/build-requirements.txt (CMake, g++, python3.11's headers).
#
# Checks (scripts/ros2/check.py): each message type's CDR bytes against rclpy's
# serialize_message (and cyclonedds' for vision_msgs); every goal, from a MarkerArray and a
# Detection3DArray scene (rclpy) and a Detection3DArray scene (cyclonedds), equal bit for bit to `lingo ground --json` on the same
# scene file and parse, with its PoseStamped and rviz markers; bad scenes and requests each
# answered with a status naming the reason while the node serves on; the perception node and
# lingo-ros2 restarted; then LINGO_ROS2_REQUESTS (1,000) requests in a row, none lost or
# misattributed. Needs root for the namespace (CI runs as root) and python3.11.
set -euo pipefail
cd "$(dirname "$0")/.."
root="$PWD"
profile="${PROFILE:-debug}"
flag=(); [ "$profile" = release ] && flag=(--release)
requests="${LINGO_ROS2_REQUESTS:-1000}"

# The venv: $venv and its python $py.
source scripts/ros2/venv.sh

echo "-- build lingo-ros2 and its CDR samples ($profile)"
cargo build --quiet "${flag[@]}" -p lingo-ros2 --bin lingo-ros2 --example cdr_samples
if cargo tree -p lingo-ros2 -e normal --prefix none | grep -q '^iceoryx2 '; then
    echo "FAIL: lingo-ros2 compiles iceoryx2: it needs the pipeline, not the IPC service" >&2; exit 1
fi
bin="$root/target/$profile"
lingo="${LINGO:-$bin/lingo}"
[ -x "$lingo" ] || cargo build --quiet "${flag[@]}" -p lingo-host-tools --bin lingo

W="$(mktemp -d /tmp/lingo-ros2-check.XXXXXX)"
trap 'rm -rf "$W"' EXIT
export RMW_IMPLEMENTATION=rmw_fastrtps_cpp ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-42}" PYTHONPATH="$root/scripts/ros2"
# ROS 2's logging writes under $HOME unless told otherwise.
export ROS_LOG_DIR="$W/roslog"

echo "-- CDR bytes: lingo-ros2 = rclpy's serialize_message (and cyclonedds' for vision_msgs)"
"$bin/examples/cdr_samples" > "$W/cdr.jsonl"
"$py" scripts/ros2/cdr.py "$W/cdr.jsonl"

echo "-- reference goals: lingo ground --json on examples/scene.json, 64x32 grid"
scene="$root/examples/scene.json"
instructions=(
    "put the cyan bowl above the chocolate and left of the silver spoon"
    "place the red apple right of the green mug"
    "move the black marker below the yellow banana"
    "put the red apple 10 cm right of the green mug"
)
refs=()
for i in "${!instructions[@]}"; do
    "$lingo" ground --scene "$scene" --grid 64x32 --json "${instructions[$i]}" > "$W/ref-$i.json"
    printf '%s' "${instructions[$i]}" > "$W/ref-$i.txt"
    refs+=("$W/ref-$i")
done
"$py" - "$W/refs.json" "${refs[@]}" <<'PY'
import json, sys
out = {}
for f in sys.argv[2:]:
    out[open(f + ".txt").read()] = json.load(open(f + ".json"))
json.dump(out, open(sys.argv[1], "w"))
PY
cat > "$W/params.yaml" <<'YAML'
lingo_ros2:
  ros__parameters:
    grid: [64, 32]
    top_k: 3
YAML
cat > "$W/config.json" <<JSON
{"node": "$bin/lingo-ros2", "params": "$W/params.yaml", "scene": "$scene", "namespace": "/lingo_check",
 "requests": $requests}
JSON

echo "-- lingo-ros2, the rclpy node and the cyclonedds perception node in a loopback-only network namespace (domain $ROS_DOMAIN_ID)"
unshare -n bash -c 'ip link set lo up && exec "$0" scripts/ros2/check.py "$1"' "$py" "$W"
