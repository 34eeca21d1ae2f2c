#!/usr/bin/env bash
# The ROS 2 node's figures (docs/measurements/ros2.md): instruction-to-goal latency p50/p99
# through ROS 2 (lingo-ros2 and an rclpy node on Fast DDS, loopback only, in a network namespace)
# beside the daemon's over iceoryx2 (runtime/examples/bench_ipc.rs, its shipped workload), on the
# same machine in the same run, both release builds on the shipped model with the same scene,
# request, grid (640 x 320) and top 3 with the entropy. Not in CI (release builds); needs root.
set -euo pipefail
cd "$(dirname "$0")/.."
root="$PWD"
runs="${LINGO_ROS2_BENCH_RUNS:-1000}"
source scripts/ros2/venv.sh
cargo build --quiet --release -p lingo-ros2 --bin lingo-ros2
cargo build --quiet --release -p lingo-runtime --features daemon --bin lingo-runtime --example bench_ipc
out=target/bench-ros2
mkdir -p "$out"
echo "-- the daemon over iceoryx2 (bench_ipc e2e-shipped)"
target/release/examples/bench_ipc prepare "$out" > /dev/null
target/release/examples/bench_ipc e2e-shipped "$out" target/release/lingo-runtime > /dev/null
echo "-- lingo-ros2 over ROS 2 (Fast DDS, loopback, $runs requests one at a time)"
export RMW_IMPLEMENTATION=rmw_fastrtps_cpp ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-43}" PYTHONPATH="$root/scripts/ros2"
export ROS_LOG_DIR="$root/$out/roslog"
unshare -n bash -c 'ip link set lo up && exec "$0" scripts/ros2/bench.py "$@"' "$root/$venv/bin/python" \
    "$root/target/release/lingo-ros2" "$root/examples/scene.json" "$root/$out/ros2.json" "$runs" > /dev/null
python3 - "$out" <<'PY'
import json, sys
d = sys.argv[1]
ipc = json.load(open(f"{d}/e2e-shipped.json"))
ros = json.load(open(f"{d}/ros2.json"))
print(f"| path | latency p50 (us) | latency p99 (us) | compute p50 (us) |")
print(f"|---|---|---|---|")
print(f"| daemon, iceoryx2 (bench_ipc e2e-shipped, goal received) | {ipc['p50_us']:.1f} | {ipc['p99_us']:.1f} | {ipc['compute_p50_us']:.1f} |")
print(f"| lingo-ros2, ROS 2 Fast DDS (PoseStamped received) | {ros['pose_p50_us']:.1f} | {ros['pose_p99_us']:.1f} | {ros['compute_p50_us']:.1f} |")
print(f"| lingo-ros2, ROS 2 Fast DDS (status received) | {ros['status_p50_us']:.1f} | {ros['status_p99_us']:.1f} | |")
PY
