"""Offline checks of the installed lingo_ipc package against the committed layout descriptor.

    python tests/check_layouts.py runtime/clients/ipc-layout.json

Compares every ctypes structure (size, alignment, field offsets, element types and counts)
and every computed type name and hash with the descriptor, the service settings, predicates,
error codes and constants, checks that a mirror with two fields swapped gets another name, and
that bad input is refused locally with a ValueError naming the field.
"""

from __future__ import annotations

import ctypes
import json
import math
import sys

import lingo_ipc as L
from lingo_ipc import layouts


def swapped_reply() -> type:
    """GroundReply with ``error`` and ``step_count`` swapped: same size, another layout."""
    d = next(x for x in L.layouts.DESCRIPTOR["layouts"] if x["name"] == "GroundReply")
    fields = [(f["name"], f["type"], f["count"]) for f in d["fields"]]
    i = [f[0] for f in fields].index("error")
    j = [f[0] for f in fields].index("step_count")
    fields[i], fields[j] = fields[j], fields[i]
    return layouts.build_structure("GroundReply", fields, layouts.Structures, message=True)


def main() -> int:
    desc = json.load(open(sys.argv[1], encoding="utf-8"))
    fails = []

    def check(ok: bool, what: str) -> None:
        print(("ok   " if ok else "FAIL ") + what)
        if not ok:
            fails.append(what)

    for lay in desc["layouts"]:
        cls = layouts.Structures[lay["name"]]
        got = layouts.describe(cls)
        want = {k: lay[k] for k in ("name", "size", "align", "fields")}
        check(got == want, f"{lay['name']}: ctypes size {ctypes.sizeof(cls)}, align {ctypes.alignment(cls)}, {len(got['fields'])} fields match the descriptor")
        if lay["type_name"] is not None:
            tn = cls.type_name()
            check(tn == lay["type_name"], f"{lay['name']}: type name computed from ctypes {tn} == descriptor {lay['type_name']}")
            check(L.layouts.layout_hash(cls) == lay["hash"], f"{lay['name']}: hash {lay['hash']}")
            import iceoryx2
            check(iceoryx2.get_type_name(cls) == lay["type_name"], f"{lay['name']}: iceoryx2.get_type_name uses it")
    check(L.SERVICES == desc["services"], "service settings equal the descriptor's")
    check(L.CONSTANTS == desc["constants"], "constants equal the descriptor's")
    check([(int(c), c.wire_name) for c in L.ErrorCode] == [(e["code"], e["name"]) for e in desc["error_codes"]], "ErrorCode equals the descriptor's error codes")
    check([(int(p), p.wire_name) for p in L.Predicate] == [(e["code"], e["name"]) for e in desc["predicates"]], "Predicate equals the descriptor's predicates")
    check(L.LAYOUT_VERSION == desc["layout_version"], "layout version")

    sw = swapped_reply()
    check(ctypes.sizeof(sw) == ctypes.sizeof(L.GroundReply) and sw.type_name() != L.GroundReply.type_name(),
          f"a mirror with error/step_count swapped is named {sw.type_name()}, not {L.GroundReply.type_name()}")

    # Bad input is refused locally, before anything is sent.
    class NoSend(L.GroundClient):
        def __init__(self) -> None:  # no ports: the checks run before any IPC
            self._sequence = 0

        def request_raw(self, fill, timeout=5.0):  # type: ignore[override]
            raise AssertionError("bad input reached the wire")

    c = NoSend()
    cases = [
        ("relations", lambda: c.ground([("a", "left")] * 9)),
        ("relations", lambda: c.ground([])),
        ("relations[0].reference", lambda: c.ground([("x" * 65, "left")])),
        ("relations[0].reference", lambda: c.ground([("é" * 33, "left")])),
        ("relations[0].reference", lambda: c.ground([("  ", "left")])),
        ("relations[1].predicate", lambda: c.ground([("a", "left"), ("b", "sideways")])),
        ("source_label", lambda: c.ground([("a", "left")], source_label="y" * 65)),
        ("source_label", lambda: c.ground([("a", "left")], source_label="a", source_id=1)),
        ("top_k", lambda: c.ground([("a", "left")], top_k=9)),
        ("entropy", lambda: c.ground([("a", "left")], entropy=0)),
        ("source_size[0]", lambda: c.ground([("a", "left")], source_size=(math.nan, 1.0))),
        ("timeout", lambda: c.ground([("a", "left")], timeout=math.inf)),
        ("relations[0].ref_emb[1]", lambda: c.ground_embedded([("a", "left", [0.0, math.inf], [0.0, 0.0])], "enc")),
        ("relations[0]", lambda: c.ground_embedded([("a", "left", [0.0, 1.0], [0.0])], "enc")),
    ]
    for field, f in cases:
        try:
            f()
            check(False, f"refused locally: {field}")
        except ValueError as e:
            check(str(e).startswith(field), f"ValueError names {field}: {e}")

    class NoScene(L.ScenePublisher):
        def __init__(self) -> None:
            self._sequence = 0

    sp = NoScene()
    obj = {"id": 1, "label": "cup", "center": (0.5, 0.25), "size": (0.1, 0.1)}
    scene_cases = [
        ("objects", lambda: sp.publish([dict(obj, id=i) for i in range(33)])),
        ("objects[0].label", lambda: sp.publish([dict(obj, label="z" * 65)])),
        ("objects[0].center[1]", lambda: sp.publish([dict(obj, center=(0.5, math.nan))])),
        ("objects[1].id", lambda: sp.publish([obj, obj])),
        ("workspace.max[0]", lambda: sp.publish([obj], workspace=((0, 0), (math.inf, 1)))),
        ("encoder_id", lambda: sp.publish([dict(obj, feature=[1.0, 0.0])])),
    ]
    for field, f in scene_cases:
        try:
            f()
            check(False, f"refused locally: {field}")
        except ValueError as e:
            check(str(e).startswith(field), f"ValueError names {field}: {e}")

    print(f"{len(fails)} failures")
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
