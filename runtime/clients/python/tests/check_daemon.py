"""End-to-end checks of lingo_ipc against a running ``lingo-runtime serve`` (see
scripts/check-python-client.sh, which starts the daemon and passes the paths).

    python check_daemon.py before PREFIX            # no daemon yet: open everything, time out, exit
    python check_daemon.py crash PREFIX             # open everything, die without closing
    python check_daemon.py main PREFIX SCENE GROUND_JSON READY_FILE [N]
"""

from __future__ import annotations

import ctypes
import dataclasses
import json
import math
import os
import struct
import sys
import time
from typing import Any, List

import lingo_ipc as L
from lingo_ipc import layouts

RELATIONS = [("chocolate", "above"), ("silver spoon", "left")]
SOURCE = "cyan bowl"


def f32(*xs: float) -> bytes:
    return struct.pack(f"<{len(xs)}f", *xs)


def open_all(prefix: str) -> tuple:
    ep = L.Endpoint(prefix)
    return L.ScenePublisher(prefix, ep), L.GroundClient(prefix, ep), L.GoalSubscriber(prefix, ep)


def before(prefix: str) -> int:
    _, client, _ = open_all(prefix)
    t = time.monotonic()
    try:
        client.ground(RELATIONS, source_label=SOURCE, timeout=0.5)
        print("FAIL a request with no daemon got a reply")
        return 1
    except TimeoutError as e:
        took = time.monotonic() - t
        print(f"ok   no daemon: TimeoutError after {took:.2f} s ({e})")
        return 0 if took < 3.0 else 1


def crash(prefix: str) -> int:
    open_all(prefix)
    print("ok   opened every service, exiting without closing")
    sys.stdout.flush()
    os._exit(0)


def percentile(xs: List[float], p: float) -> float:
    s = sorted(xs)
    k = (len(s) - 1) * p / 100.0
    lo = int(k)
    hi = min(lo + 1, len(s) - 1)
    return s[lo] + (s[hi] - s[lo]) * (k - lo)


def main(prefix: str, scene_file: str, ground_json: str, ready: str, n: int) -> int:
    fails: List[str] = []

    def check(ok: bool, what: str) -> None:
        print(("ok   " if ok else "FAIL ") + what, flush=True)
        if not ok:
            fails.append(what)

    scene, client, goals = open_all(prefix)
    objects, workspace = L.load_scene_file(scene_file)
    open(ready, "w").close()  # the daemon starts now, after this process created the services

    # Wait for the daemon: republish (fresh timestamps) until a request is answered.
    deadline = time.monotonic() + 90
    goal = None
    while goal is None:
        scene.publish(objects, workspace)
        try:
            goal = client.ground(RELATIONS, source_label=SOURCE, top_k=3, timeout=1.0)
        except (TimeoutError, L.GroundingError) as e:
            if time.monotonic() > deadline:
                print(f"FAIL the daemon never answered: {e}")
                return 1
            time.sleep(0.1)
    print(f"ok   daemon answered: goal {goal.goal}, {goal.step_count} steps, {goal.compute_us} us")

    # 1. The goal equals `lingo ground`'s, bit for bit (as float32).
    ref = json.load(open(ground_json, encoding="utf-8"))
    check(f32(*goal.goal) == f32(*ref["goal"]), f"goal {goal.goal} == lingo ground {ref['goal']} (float32 bits)")
    check([f32(*a.xy) for a in goal.alternatives] == [f32(*t["point"]) for t in ref["top_k"]],
          f"{len(goal.alternatives)} alternatives == lingo ground's top_k (float32 bits)")
    check(f32(goal.log_density) == f32(ref["log_density"]), "log density equals lingo ground's (float32 bits)")
    check(goal.source_id == ref["source"]["id"], f"source_label {SOURCE!r} resolved to id {goal.source_id}")
    published = goals.next(timeout=2.0)
    check(published is not None and f32(*published.goal) == f32(*goal.goal), "GoalSubscriber received the goal")

    # 2. Bad requests written raw get their documented codes; the daemon keeps serving.
    scene.publish(objects, workspace)

    def text_request(reference: bytes, predicate: int, count: int = 1):
        def fill(r: Any) -> None:
            r.sequence = 424242
            r.relation_count = count
            r.top_k = 3
            e = r.relations[0]
            e.predicate = predicate
            e.reference.len = len(reference)
            ctypes.memmove(ctypes.addressof(e.reference.bytes), reference, len(reference))
        return fill

    for what, fill, code in [
        ("unknown predicate code 99", text_request(b"chocolate", 99), L.ErrorCode.UNKNOWN_PREDICATE),
        ("empty reference", text_request(b"", 2), L.ErrorCode.INVALID_TEXT),
        ("reference not UTF-8", text_request(b"\xff\xfe", 2), L.ErrorCode.INVALID_TEXT),
        ("relation_count 0", text_request(b"chocolate", 2, count=0), L.ErrorCode.INVALID_REQUEST),
        ("relation_count 9", text_request(b"chocolate", 2, count=9), L.ErrorCode.INVALID_REQUEST),
    ]:
        r = client.request_raw(fill, timeout=5.0)
        check(r.error == code and r.request_sequence == 424242,
              f"{what} -> error {r.error} ({L.ErrorCode(r.error).wire_name}), expected {int(code)} ({code.wire_name}): {L.client._read_str(r.message)!r}")
    try:
        client.ground([("chocolate", "above")], source_label="flying saucer", timeout=5.0)
        check(False, "an unknown source label raises GroundingError")
    except L.GroundingError as e:
        check(e.code == L.ErrorCode.UNKNOWN_SOURCE_LABEL, f"GroundingError({e.code!r}, {e.message!r})")
    for what, enc, dim, code in [
        ("embedded mode, another encoder", "not-the-models-encoder", 192, L.ErrorCode.UNKNOWN_ENCODER),
        ("embedded mode, the model's encoder, 8 values", "static-v2-d192-c202dbf9", 8, L.ErrorCode.DIMENSION_MISMATCH),
    ]:
        try:
            client.ground_embedded([("chocolate", "above", [0.1] * dim, [0.2] * dim)], enc, source_label=SOURCE)
            check(False, f"{what} is refused")
        except L.GroundingError as e:
            check(e.code == code, f"{what} -> {e.code!r}: {e.message!r}")
    # Detector scores ride in the object flags (OBJECT_SCORE): every object at 0.9 grounds as
    # before; the moved object at 0.1 is an obstacle only, so nothing is named by its label; a
    # score outside [0, 1] is refused before anything is sent.
    seq = scene.publish([dataclasses.replace(o, score=0.9) for o in objects], workspace)
    scored = client.ground(RELATIONS, source_label=SOURCE, top_k=3, timeout=5.0, min_scene_sequence=seq)
    check(f32(*scored.goal) == f32(*goal.goal), f"scores of 0.9 give the same goal {scored.goal}")
    low = [dataclasses.replace(o, score=0.1) if o.label == SOURCE else o for o in objects]
    seq = scene.publish(low, workspace)
    try:
        client.ground(RELATIONS, source_label=SOURCE, timeout=5.0, min_scene_sequence=seq)
        check(False, "a moved object scored 0.1 is still named")
    except L.GroundingError as e:
        check(e.code == L.ErrorCode.UNKNOWN_SOURCE_LABEL, f"a moved object scored 0.1: {e.code!r}: {e.message!r}")
    try:
        scene.publish([dataclasses.replace(objects[0], score=1.5)] + list(objects[1:]), workspace)
        check(False, "a score of 1.5 is published")
    except ValueError as e:
        check("within [0, 1]" in str(e), f"a score of 1.5 is refused: {e}")
    scene.publish(objects, workspace)
    again = client.ground(RELATIONS, source_label=SOURCE, top_k=3, timeout=5.0)
    check(f32(*again.goal) == f32(*goal.goal), "after the bad requests a good one gets the same goal")
    check(goal.entropy is not None and math.isfinite(goal.entropy), f"the reply carries the entropy {goal.entropy}")
    only = client.ground(RELATIONS, source_label=SOURCE, top_k=0, entropy=False, timeout=5.0)
    check(f32(*only.goal) == f32(*goal.goal) and only.entropy is None and not only.alternatives,
          f"entropy=False, top_k=0: the goal alone, the same goal (entropy {only.entropy})")
    # The shipped model's confidence file: every full reply carries the success probability.
    check(goal.confidence is not None and 0.0 < goal.confidence < 1.0,
          f"the reply carries the goal's success probability {goal.confidence}")
    check(only.confidence is None, f"without alternatives and entropy, no success probability ({only.confidence})")

    # 3. A mirror with error/step_count swapped computes another name and cannot connect.
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    from check_layouts import swapped_reply

    sw = swapped_reply()
    check(sw.type_name() != L.GroundReply.type_name(), f"swapped mirror named {sw.type_name()}")
    probe = L.Endpoint(prefix)
    for what, open_ in [("ground", lambda: probe.ground_service(L.GroundRequest, sw)), ("goal", lambda: probe.goal_service(sw))]:
        try:
            open_()
            check(False, f"the swapped mirror opened the {what} service")
        except L.IpcError as e:
            check(True, f"the swapped mirror fails to open the {what} service: {e}")

    # 4. Round trip over n requests (the scene republished outside the timing, so it never goes stale).
    rtt: List[float] = []
    compute: List[float] = []
    last_pub = 0.0
    for _ in range(n):
        if time.monotonic() - last_pub > 0.5:
            scene.publish(objects, workspace)
            last_pub = time.monotonic()
        t = time.perf_counter()
        g = client.ground(RELATIONS, source_label=SOURCE, top_k=3, timeout=5.0)
        rtt.append((time.perf_counter() - t) * 1e6)
        compute.append(g.compute_us)
        if f32(*g.goal) != f32(*goal.goal):
            check(False, f"request {g.request_sequence} got another goal {g.goal}")
            break
    over = [a - b for a, b in zip(rtt, compute)]
    print(f"round trip over {len(rtt)} requests (Python client, text mode, 128x64 grid, {os.environ.get('PROFILE', 'debug')} daemon):")
    print(f"  round trip p50 {percentile(rtt, 50):.1f} us  p99 {percentile(rtt, 99):.1f} us")
    print(f"  daemon compute_us p50 {percentile(compute, 50):.1f} us  p99 {percentile(compute, 99):.1f} us")
    print(f"  round trip minus compute p50 {percentile(over, 50):.1f} us  p99 {percentile(over, 99):.1f} us")
    check(len(rtt) == n, f"{n} requests answered with the same goal")

    for p in (scene, client, goals):
        p.close()
    print(f"{len(fails)} failures")
    return 1 if fails else 0


if __name__ == "__main__":
    mode, prefix = sys.argv[1], sys.argv[2]
    if mode == "before":
        sys.exit(before(prefix))
    if mode == "crash":
        crash(prefix)
    if mode == "main":
        sys.exit(main(prefix, sys.argv[3], sys.argv[4], sys.argv[5], int(sys.argv[6]) if len(sys.argv) > 6 else 500))
    sys.exit(f"unknown mode {mode}")
