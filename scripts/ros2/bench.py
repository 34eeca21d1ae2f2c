"""scripts/bench-ros2.sh's ROS 2 side, inside its loopback-only network namespace: lingo-ros2
(release) on the shipped model, examples/scene.json as a MarkerArray from rclpy (Fast DDS), and
the daemon benchmark's shipped request (move the cyan bowl above the chocolate, left of the
silver spoon and below the green mug; 640 x 320 cells, top 3 and the entropy), asked one at a
time: WARMUP requests, then RUNS timed ones, each from the request's publish to the goal's
PoseStamped and to its status arriving in the rclpy node. Writes OUT.json.
Usage: bench.py NODE_BINARY SCENE.json OUT.json RUNS"""
import json
import os
import sys
import time

import rclpy

from client import Client, Process, fail, markers

WARMUP = 50
NS = "/lingo_bench"
REQUEST = {"source": "cyan bowl", "target": [["chocolate", "above"], ["silver spoon", "left"], ["green mug", "below"]]}


def pct(xs, q):
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(q * len(xs)))]


def main():
    node_bin, scene_path, out, runs = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
    scene = json.load(open(scene_path))
    rclpy.init()
    c = Client(NS)
    node = Process("lingo-ros2", [node_bin, "--ros-args", "-r", f"__ns:={NS}"], out + ".node.log")
    node.start(ready="lingo-ros2: ready")
    c.wait_matched()
    c.publish_scene(markers(scene, (1, 0)), 0)
    to_status, to_pose, compute = [], [], []
    for i in range(WARMUP + runs):
        poses = len(c.poses)
        since = len(c.statuses)
        t0 = time.monotonic()
        rid = c.send(REQUEST)
        s = c.wait(lambda s: s["kind"] == "request" and s["id"] == rid, 30, "status", since)
        if s is None or s["code"] != 0:
            fail(f"request {rid}: {s}")
        t_status = next(t for t, x in c.statuses[since:] if x.get("id") == rid)
        with c.cond:
            while len(c.poses) == poses:
                c.cond.wait(5)
            t_pose = c.poses[poses][0]
        if i >= WARMUP:
            to_status.append((t_status - t0) * 1e6)
            to_pose.append((t_pose - t0) * 1e6)
            compute.append(s["compute_ms"] * 1e3)
    node.stop()
    r = {"runs": runs, "grid": "640x320", "n": len(scene["objects"]), "m": 3,
         "pose_p50_us": pct(to_pose, 0.5), "pose_p99_us": pct(to_pose, 0.99),
         "status_p50_us": pct(to_status, 0.5), "status_p99_us": pct(to_status, 0.99),
         "compute_p50_us": pct(compute, 0.5), "goal": s["goal"]}
    json.dump(r, open(out, "w"))
    print(json.dumps(r), flush=True)
    os._exit(0)


if __name__ == "__main__":
    main()
