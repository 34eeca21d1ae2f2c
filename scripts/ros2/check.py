"""scripts/check-ros2.sh's checks, run inside its loopback-only network namespace: lingo-ros2
against a real rclpy node (Fast DDS) and a cyclonedds perception node. Every goal is compared
bit for bit with `lingo ground --json` on the same scene and parse; every bad input gets a
status with its code and reason while the node keeps serving; then N requests in a row with
none lost and none misattributed.
Usage: check.py WORK_DIR (WORK_DIR holds config.json, written by the shell script)"""
import json
import os
import struct
import sys
import threading
import time

import rclpy
from geometry_msgs.msg import PoseStamped

from client import Client, Process, detections, detections_spec, fail, markers, qos

W = sys.argv[1]
C = json.load(open(os.path.join(W, "config.json")))
SCENE = json.load(open(C["scene"]))
REFS = json.load(open(os.path.join(W, "refs.json")))  # instruction -> lingo ground --json
NS = C["namespace"]
OK, INVALID_SCENE, INVALID_REQUEST, STALE, INVALID_TEXT, UNKNOWN_PRED, UNKNOWN_LABEL, FAILED, NO_SCENE = \
    0, 3, 6, 2, 9, 10, 11, 8, 1


def bits(v):
    return "0x%08x" % struct.unpack("<I", struct.pack("<f", v))[0]


def request(instruction, **extra):
    p = REFS[instruction]["parse"]
    return {"source": p["source"], "target": p["target"], **extra}


def same_goal(s, instruction, what):
    """The status's goal, candidates, density, entropy and success probability equal lingo
    ground's, bit for bit."""
    ref = REFS[instruction]
    if s["code"] != OK:
        fail(f"{what}: {s}")
    want = [bits(ref["goal"][0]), bits(ref["goal"][1])]
    if s["goal_bits"] != want:
        fail(f"{what}: goal {s['goal_bits']} != lingo ground's {want} ({instruction!r})")
    pairs = [(bits(s["log_density"]), bits(ref["log_density"])), (bits(s["entropy"]), bits(ref["entropy"]))]
    for a, b in zip(s["top_k"], ref["top_k"]):
        pairs += [(bits(a["point"][0]), bits(b["point"][0])), (bits(a["point"][1]), bits(b["point"][1])),
                  (bits(a["mass_share"]), bits(b["mass_share"]))]
    if len(s["top_k"]) != len(ref["top_k"]) or any(a != b for a, b in pairs):
        fail(f"{what}: candidates, density or entropy differ from lingo ground's: {s} vs {ref['top_k']}")
    if s.get("confidence") is None or bits(s["confidence"]) != bits(ref["confidence"]):
        fail(f"{what}: success probability {s.get('confidence')} != lingo ground's {ref.get('confidence')}")


def start_node(log="node.log"):
    argv = [C["node"], "--params-file", C["params"], "--ros-args", "-r", f"__ns:={NS}"]
    return Process("lingo-ros2", argv, os.path.join(W, log)).start(ready="lingo-ros2: ready")


def perception(spec, name, rate=5.0):
    path = os.path.join(W, f"{name}.json")
    json.dump(spec, open(path, "w"))
    argv = [sys.executable, os.path.join(os.path.dirname(__file__), "perception.py"), path, NS, str(rate)]
    return Process("perception", argv, os.path.join(W, f"{name}.log")).start(ready="perception: publishing")


def expect(c, body, code, reason, what):
    s = c.ask(body)
    if s["code"] != code or reason not in s.get("reason", ""):
        fail(f"{what}: expected code {code} with {reason!r}, got {s}")
    if "goal" in s:
        fail(f"{what}: a refusal carried a goal: {s}")
    print(f"   {what}: {s['status']} ({s['code']}): {s['reason'][:150]}", flush=True)


def goals_from_markers(c, node, instructions, stamp):
    print("-- MarkerArray scene from rclpy: each goal equals lingo ground's, bit for bit", flush=True)
    c.publish_scene(markers(SCENE, stamp), OK)
    for ins in instructions:
        before = len(c.poses)
        s = c.ask(request(ins, scene_stamp={"sec": stamp[0], "nanosec": stamp[1]}, frame_id="table"))
        same_goal(s, ins, "markers")
        deadline = time.monotonic() + 10
        while len(c.poses) == before and time.monotonic() < deadline:
            time.sleep(0.01)
        pose = c.poses[-1][1] if len(c.poses) > before else fail("no PoseStamped for the goal")
        if [bits(pose.pose.position.x), bits(pose.pose.position.y)] != s["goal_bits"]:
            fail(f"the PoseStamped {pose.pose.position} is not the status's goal {s['goal_bits']}")
        if pose.header.frame_id != "table" or (pose.header.stamp.sec, pose.header.stamp.nanosec) != stamp:
            fail(f"the PoseStamped's header {pose.header} is not the scene's")
        print(f"   {ins!r}: goal {s['goal']} = lingo ground's; PoseStamped in 'table' at the scene's stamp", flush=True)
    if not c.goal_markers or len(c.goal_markers[-1].markers) != 2 + len(REFS[instructions[-1]]["top_k"]):
        fail("no rviz MarkerArray with DELETEALL, the goal and its candidates")
    # A planner that subscribes later still gets the last goal (transient-local). RustDDS
    # prunes a writer's history on a timer (every 6 s), so a late subscriber may first get a few
    # older goals: what it gets must be the latest goals in their order, ending with the last.
    late = []
    c.create_subscription(PoseStamped, "goal", late.append, qos(1, latched=True))
    deadline = time.monotonic() + 10
    while not late and time.monotonic() < deadline:
        time.sleep(0.01)
    time.sleep(1.5)
    xy = lambda p: (bits(p.pose.position.x), bits(p.pose.position.y))
    sent = [xy(p) for _, p in c.poses]
    got = [xy(p) for p in late]
    if not got or got != sent[-len(got):] or list(got[-1]) != s["goal_bits"]:
        fail(f"a late subscriber did not end with the last goal: got {got}, published {sent}")
    print(f"   a subscriber started after the goals gets the last one (transient-local; {len(got)} of the latest)", flush=True)


def goals_from_rclpy_detections(c, instructions, stamp):
    print("-- Detection3DArray scene from rclpy: the same goals", flush=True)
    st = c.publish_scene(detections(SCENE, stamp), OK, what="rclpy Detection3DArray")
    if st.get("objects") not in (None, len(SCENE["objects"])):
        fail(f"the rclpy Detection3DArray scene's status counts {st.get('objects')} objects: {st}")
    for ins in instructions:
        s = c.ask(request(ins, scene_stamp={"sec": stamp[0], "nanosec": stamp[1]}))
        same_goal(s, ins, "rclpy detections")
        print(f"   {ins!r}: goal {s['goal']} = lingo ground's", flush=True)


def goals_from_detections(c, instructions, stamp):
    print("-- Detection3DArray scene from cyclonedds: the same goals", flush=True)
    p = perception(detections_spec(SCENE, stamp), "perception-a")
    for ins in instructions:
        s = c.ask(request(ins, scene_stamp={"sec": stamp[0], "nanosec": stamp[1]}), retry=(STALE, NO_SCENE))
        same_goal(s, ins, "detections")
        print(f"   {ins!r}: goal {s['goal']} = lingo ground's", flush=True)
    print("-- the instructions' text, parsed by the node: the same goals", flush=True)
    for ins in instructions:
        s = c.ask({"instruction": ins, "scene_stamp": {"sec": stamp[0], "nanosec": stamp[1]}})
        same_goal(s, ins, "instruction text")
        print(f"   {ins!r} as text: goal {s['goal']} = lingo ground's", flush=True)
    return p


def serving(c, ins, what):
    """The node still answers a good request with the right goal."""
    # Until the good scene replaces the bad one as the latest.
    same_goal(c.ask(request(ins), retry=tuple(range(1, 14))), ins, f"after {what}")


def scene_refused(c, p, spec, name, code, reason, ins, good, rate=5.0):
    """A perception node publishing `spec`: the scene status and a request both say why."""
    p.stop()
    since = len(c.statuses)
    bad = perception(spec, name, rate)
    s = c.wait(lambda s: s["kind"] == "scene" and s["code"] == code, 60, name, since)
    if s is None or reason not in s["reason"]:
        fail(f"{name}: no scene status {code} with {reason!r}: {s}")
    expect(c, request(ins), code, reason, f"{name}: a request against it")
    bad.stop()
    p = perception(good, "perception-good")
    serving(c, ins, name)
    return p


def bad_scenes(c, p, instructions, stamp):
    """Long because it is the table of bad scenes, one entry each with its expected status."""
    print("-- bad scenes: each a status with its reason, the node serving on", flush=True)
    ins = instructions[0]
    good = detections_spec(SCENE, stamp)

    def edited(field, value, i=0):
        spec = json.loads(json.dumps(good))
        spec["detections"][i][field] = value
        return spec
    many = json.loads(json.dumps(good))
    many["count"] = 10_000
    for name, spec, code, reason, rate in [
        ("detection-nan", edited("center", [float("nan"), 0.1, 0.0]), INVALID_SCENE, "not a finite number", 5),
        ("detection-inf", edited("size", [float("inf"), 0.1, 0.1]), INVALID_SCENE, "not a finite number", 5),
        ("detection-huge", edited("center", [1e300, 0.1, 0.0]), INVALID_SCENE, "beyond the", 5),
        ("detection-empty", {**good, "detections": []}, INVALID_SCENE, "no detections", 5),
        ("detections-10000", many, INVALID_SCENE, "10000 detections", 0.5),
        ("label-10kB", edited("class_id", "x" * 10_000), INVALID_TEXT, "10000 bytes", 5),
        ("unknown-class-id", edited("class_id", "17"), INVALID_SCENE, "class id \"17\"", 5),
        ("detection-other-frame", edited("frame_id", "camera", 2), INVALID_SCENE, "in frame \"camera\"", 5),
    ]:
        p = scene_refused(c, p, spec, name, code, reason, ins, good, rate)
    p.stop()
    print("-- bad MarkerArray scenes from rclpy", flush=True)
    for name, msg, code, reason in [
        ("markers-nan", markers(SCENE, stamp, edit=lambda i, m: setattr(m.pose.position, "y", float("nan")) if i == 1 else None),
         INVALID_SCENE, "not a finite number"),
        ("markers-empty", markers({"objects": []}, stamp), INVALID_SCENE, "no markers"),
        ("markers-label-10kB", markers(SCENE, stamp, edit=lambda i, m: setattr(m, "text", "y" * 10_000)),
         INVALID_TEXT, "10000 bytes"),
    ]:
        s = c.publish_scene(msg, code, what=name)
        if reason not in s["reason"]:
            fail(f"{name}: {s}")
        expect(c, request(ins), code, reason, f"{name}: a request against it")
        c.publish_scene(markers(SCENE, stamp), OK)
        serving(c, ins, name)


def bad_requests(c, instructions, stamp):
    """Long because it is the table of bad requests, one entry each with its expected status."""
    print("-- bad requests: each a status with its id and reason, the node serving on", flush=True)
    ins = instructions[0]
    c.publish_scene(markers(SCENE, stamp), OK)
    p = REFS[ins]["parse"]
    for name, body, code, reason in [
        ("instruction-1MB", {"source": "x" * (1 << 20), "target": p["target"]}, INVALID_REQUEST, "16384-byte limit"),
        ("frame-mismatch", request(ins, frame_id="camera"), INVALID_REQUEST, "in frame \"camera\""),
        ("scene-superseded", request(ins, scene_stamp={"sec": 1, "nanosec": 0}), STALE, "superseded"),
        ("scene-not-yet", request(ins, scene_stamp={"sec": 999, "nanosec": 0}), STALE, "not received yet"),
        ("absent-reference", {"source": p["source"], "target": [["purple elephant", "left"]]}, INVALID_REQUEST,
         "purple elephant"),
        ("absent-source", {"source": "purple elephant", "target": p["target"]}, UNKNOWN_LABEL, "purple elephant"),
        ("unknown-predicate", {"source": p["source"], "target": [["green mug", "sideways"]]}, UNKNOWN_PRED, "sideways"),
        ("label-10kB", {"source": "z" * 10_000, "target": p["target"]}, INVALID_TEXT, "10000 bytes"),
        ("no-relations", {"source": p["source"], "target": []}, INVALID_REQUEST, "no relation"),
        ("unknown-field", {**request(ins), "colour": "red"}, INVALID_REQUEST, "colour"),
        ("instruction-unreadable", {"instruction": "dance with the green mug"}, INVALID_REQUEST, "could not parse"),
        ("instruction-and-parse", {**request(ins), "instruction": ins}, INVALID_REQUEST, "both"),
        ("instruction-text-1MB", {"instruction": "put " * (1 << 18)}, INVALID_REQUEST, "16384-byte limit"),
        ("instruction-absent-object", {"instruction": "put the purple elephant left of the green mug"}, UNKNOWN_LABEL,
         "purple elephant"),
    ]:
        expect(c, body, code, reason, name)
        serving(c, ins, name)
    # Not JSON at all: a status with no id.
    since = len(c.statuses)
    c.send("this is not json")
    s = c.wait(lambda s: s["kind"] == "request" and s["id"] is None, 10, "not-json", since)
    if s is None or s["code"] != INVALID_REQUEST:
        fail(f"not-json: {s}")
    print(f"   not-json: {s['status']} ({s['code']}), id null: {s['reason'][:100]}", flush=True)
    # No free space: the moved object wider than the table.
    big = markers(SCENE, stamp, edit=lambda i, m: setattr(m.scale, "x", 1.5) if i == 0 else None)
    c.publish_scene(big, OK, what="no-free-space scene")
    expect(c, request(ins), FAILED, "", "no-free-space")
    c.publish_scene(markers(SCENE, stamp), OK)
    serving(c, ins, "no-free-space")


def restarts(c, node, instructions):
    """The perception node restarted with a new scene, and lingo-ros2 restarted while the rclpy
    node keeps publishing requests: every request is answered once the node is back, with the
    right goal, and none with another's."""
    print("-- the perception node restarted: the new scene is served, the old one superseded", flush=True)
    ins = instructions[0]
    a = perception(detections_spec(SCENE, (500, 1)), "perception-1")
    same_goal(c.ask(request(ins, scene_stamp={"sec": 500, "nanosec": 1}), retry=(STALE, NO_SCENE)), ins, "perception 1")
    a.stop()
    b = perception(detections_spec(SCENE, (500, 2)), "perception-2")
    same_goal(c.ask(request(ins, scene_stamp={"sec": 500, "nanosec": 2}), retry=(STALE,)), ins, "perception 2")
    expect(c, request(ins, scene_stamp={"sec": 500, "nanosec": 1}), STALE, "superseded", "the first perception's scene")
    print("-- lingo-ros2 restarted while the rclpy node publishes requests", flush=True)
    restarted = {}
    for k in range(12):
        if k == 4:
            node.stop()
            c.send(request(instructions[k % len(instructions)]))  # into the void: resent below
            th = threading.Thread(target=lambda: restarted.setdefault("node", start_node("node-2.log")))
            th.start()
        ins = instructions[k % len(instructions)]
        same_goal(c.ask(request(ins), timeout=120, retry=(NO_SCENE,)), ins, f"request {k} around the restart")
    th.join()
    ids = [s["id"] for _, s in c.statuses if s["kind"] == "request" and s["code"] == OK]
    print(f"   12 requests around the restart answered with their goals ({len(ids)} goals so far, none wrong)", flush=True)
    return b, restarted["node"]


def soak(c, instructions, n, window=4):
    """`n` requests in a row, `window` in flight: each answered once, with its own goal."""
    print(f"-- {n} requests in a row, {window} in flight", flush=True)
    sent, pending, answered, wrong = 0, {}, {}, []
    since = len(c.statuses)
    start = time.monotonic()
    while sent < n or pending:
        while len(pending) < window and sent < n:
            ins = instructions[sent % len(instructions)]
            pending[c.send(request(ins))] = ins
            sent += 1
        with c.cond:
            if len(c.statuses) == since:
                c.cond.wait(30)
            new, since = c.statuses[since:], len(c.statuses)
        if not new and time.monotonic() - start > 60 + n:
            break
        for _, s in new:
            if s["kind"] != "request":
                continue
            rid = s["id"]
            if rid in answered or (rid not in pending):
                wrong.append(s)
                continue
            ins = pending.pop(rid)
            answered[rid] = s
            try:
                same_goal(s, ins, f"request {rid}")
            except SystemExit:
                wrong.append(s)
    took = time.monotonic() - start
    lost = n - len(answered)
    print(f"   {n} requests in {took:.1f} s: {len(answered)} answered, {lost} lost, {len(wrong)} misattributed", flush=True)
    if lost or wrong:
        fail(f"lost {lost}, misattributed {wrong[:3]}")


def main():
    rclpy.init()
    c = Client(NS)
    node = start_node()
    t = c.wait_matched()
    print(f"-- lingo-ros2 and the rclpy node matched in {t:.2f} s (domain {os.environ['ROS_DOMAIN_ID']})", flush=True)
    instructions = list(REFS)
    s = c.ask(request(instructions[0]))
    if s["code"] != NO_SCENE:
        fail(f"a request before any scene: {s}")
    print(f"   before any scene: {s['status']}: {s['reason']}", flush=True)
    goals_from_markers(c, node, instructions, (100, 5))
    goals_from_rclpy_detections(c, instructions, (150, 3))
    p = goals_from_detections(c, instructions, (200, 7))
    bad_scenes(c, p, instructions, (200, 7))
    bad_requests(c, instructions, (300, 9))
    p, node = restarts(c, node, instructions)
    soak(c, instructions, C["requests"])
    p.stop()
    if not node.alive():
        fail("lingo-ros2 died")
    node.stop()
    print("ros2 check: passed", flush=True)
    os._exit(0)


if __name__ == "__main__":
    main()
