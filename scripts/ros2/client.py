"""The rclpy side of scripts/check-ros2.sh and scripts/bench-ros2.sh: a ROS 2 node on Fast DDS
that publishes MarkerArray and Detection3DArray scenes (vision_msgs generated for rclpy by
scripts/check-ros2.sh) and requests to lingo-ros2 and reads its statuses, goals and
markers; and the processes around it (lingo-ros2 itself, the cyclonedds perception node),
started, stopped and restarted by the checks."""
import json
import os
import signal
import subprocess
import sys
import threading
import time

import rclpy
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Header, String
from vision_msgs.msg import Detection3D, Detection3DArray, ObjectHypothesisWithPose
from visualization_msgs.msg import Marker, MarkerArray

HERE = os.path.dirname(os.path.abspath(__file__))


def fail(msg):
    print(f"FAIL: {msg}", flush=True)
    sys.exit(1)


def qos(depth, latched=False, reliable=True):
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


def markers(scene, stamp, frame_id="table", edit=None):
    """The scene file's objects as a MarkerArray (`text` the label); `edit(i, marker)` may
    change marker i before it is added."""
    out = MarkerArray()
    for i, o in enumerate(scene["objects"]):
        m = Marker()
        m.header = Header(stamp=Time(sec=stamp[0], nanosec=stamp[1]), frame_id=frame_id)
        m.ns, m.id, m.type, m.action = "objects", o["id"], Marker.CUBE, Marker.ADD
        m.pose.position.x, m.pose.position.y, m.pose.position.z = o["center"][0], o["center"][1], 0.025
        m.scale.x, m.scale.y, m.scale.z = o["size"][0], o["size"][1], 0.05
        m.color.a, m.color.g = 1.0, 0.5
        m.text = o["label"]
        if edit:
            edit(i, m)
        out.markers.append(m)
    return out


def detections(scene, stamp, frame_id="table", score=0.9):
    """The scene file's objects as an rclpy Detection3DArray: `class_id` the label, the box's
    centre and full extents in `bbox`."""
    out = Detection3DArray()
    out.header = Header(stamp=Time(sec=stamp[0], nanosec=stamp[1]), frame_id=frame_id)
    for o in scene["objects"]:
        d = Detection3D()
        hyp = ObjectHypothesisWithPose()
        hyp.hypothesis.class_id, hyp.hypothesis.score = o["label"], score
        d.results.append(hyp)
        d.bbox.center.position.x, d.bbox.center.position.y, d.bbox.center.position.z = o["center"][0], o["center"][1], 0.025
        d.bbox.size.x, d.bbox.size.y, d.bbox.size.z = o["size"][0], o["size"][1], 0.05
        out.detections.append(d)
    return out


def detections_spec(scene, stamp, frame_id="table"):
    """The scene file's objects as perception.py's scene spec (Detection3DArray)."""
    return {"frame_id": frame_id, "stamp": list(stamp), "detections": [
        {"class_id": o["label"], "score": 0.9, "center": [o["center"][0], o["center"][1], 0.025],
         "size": [o["size"][0], o["size"][1], 0.05]} for o in scene["objects"]]}


class Process:
    """A child process with its output in a log file."""

    def __init__(self, name, argv, log, env=None):
        self.name, self.argv, self.log, self.env = name, argv, log, env
        self.proc = None

    def start(self, ready=None, timeout=120):
        self.out = open(self.log, "a")
        self.proc = subprocess.Popen(self.argv, stdout=self.out, stderr=subprocess.STDOUT, env=self.env)
        if ready:
            deadline = time.time() + timeout
            while ready not in open(self.log).read():
                if self.proc.poll() is not None:
                    fail(f"{self.name} exited {self.proc.returncode}: {open(self.log).read()[-2000:]}")
                if time.time() > deadline:
                    fail(f"{self.name} not ready after {timeout} s")
                time.sleep(0.05)
        return self

    def alive(self):
        return self.proc is not None and self.proc.poll() is None

    def stop(self):
        if self.alive():
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.proc = None


class Client(Node):
    """The rclpy node: scene markers and requests out, statuses, goals and markers in."""

    def __init__(self, ns):
        super().__init__("lingo_check", namespace=ns)
        self.ns = ns
        self.cond = threading.Condition()
        self.statuses = []  # (receipt time, dict)
        self.poses = []
        self.goal_markers = []
        self.scene_pub = self.create_publisher(MarkerArray, "scene_markers", qos(1))
        self.detections_pub = self.create_publisher(Detection3DArray, "scene", qos(1))
        self.request_pub = self.create_publisher(String, "request", qos(100))
        self.create_subscription(String, "status", self.on_status, qos(1000))
        self.create_subscription(PoseStamped, "goal", self.on_pose, qos(1, latched=True))
        self.create_subscription(MarkerArray, "goal_markers", self.on_markers, qos(1, latched=True))
        self.executor_ = SingleThreadedExecutor()
        self.executor_.add_node(self)
        threading.Thread(target=self.executor_.spin, daemon=True).start()
        self.next_id = 1

    def on_status(self, msg):
        with self.cond:
            self.statuses.append((time.monotonic(), json.loads(msg.data)))
            self.cond.notify_all()

    def on_pose(self, msg):
        with self.cond:
            self.poses.append((time.monotonic(), msg))
            self.cond.notify_all()

    def on_markers(self, msg):
        with self.cond:
            self.goal_markers.append(msg)
            self.cond.notify_all()

    def wait_matched(self, timeout=60):
        """Until lingo-ros2's request reader and status writer are matched with ours."""
        deadline = time.time() + timeout
        while time.time() < deadline:
            if (self.count_subscribers(f"{self.ns}/request") > 0 and self.count_publishers(f"{self.ns}/status") > 0
                    and self.count_subscribers(f"{self.ns}/scene_markers") > 0):
                return time.time() - (deadline - timeout)
            time.sleep(0.02)
        fail("lingo-ros2's topics were never matched")

    def wait(self, pred, timeout, what, since=0):
        """The first status from index `since` on that satisfies `pred`."""
        deadline = time.monotonic() + timeout
        with self.cond:
            while True:
                for t, s in self.statuses[since:]:
                    if pred(s):
                        return s
                left = deadline - time.monotonic()
                if left <= 0:
                    return None
                self.cond.wait(left)

    def publish_scene(self, msg, want_code, timeout=20, what="scene"):
        """Publishes `msg` (a MarkerArray on `scene_markers` or a Detection3DArray on `scene`)
        until lingo-ros2's scene status for its stamp (or any scene status with `want_code` when
        the message is refused) arrives; returns that status."""
        if isinstance(msg, Detection3DArray):
            pub, source, stamp = self.detections_pub, "scene", msg.header.stamp
        else:
            pub, source = self.scene_pub, "scene_markers"
            stamp = msg.markers[0].header.stamp if msg.markers else None
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            since = len(self.statuses)
            pub.publish(msg)

            def ok(s):
                if s["kind"] != "scene" or s["code"] != want_code or s.get("source", "scene_markers") != source:
                    return False
                return want_code != 0 or (s["scene_stamp"]["sec"], s["scene_stamp"]["nanosec"]) == (stamp.sec, stamp.nanosec)
            s = self.wait(ok, 1.0, what, since)
            if s:
                return s
        fail(f"no scene status with code {want_code} for the {what}")

    def send(self, body, rid=None):
        """Publishes a request (a dict, or raw text); returns its id."""
        if rid is None:
            rid, self.next_id = self.next_id, self.next_id + 1
        if isinstance(body, dict):
            text = json.dumps({"id": rid, **body})
        else:
            text = body
        self.request_pub.publish(String(data=text))
        return rid

    def ask(self, body, timeout=60, retry=()):
        """Sends a request and waits for its status; resends it under the same id while the
        status is one of the codes in `retry`, or when none comes within 3 s (a node down)."""
        rid, self.next_id = self.next_id, self.next_id + 1
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            since = len(self.statuses)
            self.send(body, rid)
            s = self.wait(lambda s: s["kind"] == "request" and s["id"] == rid, 3.0, "status", since)
            if s is not None and s["code"] not in retry:
                return s
            time.sleep(0.1)
        fail(f"no status for request {rid} in {timeout} s")
