"""Writes fuzz/seeds/ipc_validate/example-*-text: the README scene (text mode, labels) and a
two-relation text request as the daemon's SceneGraph / GroundRequest bytes, laid out by the
Python client's ctypes mirrors (runtime/clients/python/lingo_ipc/layouts.py, which check
themselves against the layout descriptor). Run from the repository root: python3 fuzz/make-ipc-seeds.py
"""

import ctypes
import json
import sys
import types
from pathlib import Path

root = Path(__file__).resolve().parent.parent
# The layouts alone: the package's __init__ would import iceoryx2.
pkg = types.ModuleType("lingo_ipc")
pkg.__path__ = [str(root / "runtime/clients/python/lingo_ipc")]
sys.modules["lingo_ipc"] = pkg
from lingo_ipc import codes, layouts  # noqa: E402

C = codes.CONSTANTS
out = root / "fuzz/seeds/ipc_validate"


def put(fs, s: str) -> None:
    b = s.encode()
    fs.len = len(b)
    for i, x in enumerate(b):
        fs.bytes[i] = x


scene = json.loads((root / "examples/scene.json").read_text())
sg = layouts.SceneGraph()
sg.sequence, sg.timestamp_ns = 1, 1
sg.workspace_min[0], sg.workspace_min[1] = scene["workspace"]["min"]
sg.workspace_max[0], sg.workspace_max[1] = scene["workspace"]["max"]
sg.object_count = len(scene["objects"])
for i, o in enumerate(scene["objects"]):
    e = sg.objects[i]
    e.id, e.flags = o["id"], C["OBJECT_LABEL"]
    e.center[0], e.center[1] = o["center"]
    e.size[0], e.size[1] = o["size"]
    put(e.label, o["label"])
end = layouts.SceneGraph.objects.offset + len(scene["objects"]) * ctypes.sizeof(layouts.ObjectEntry)
# The target's first byte selects the message: even a scene, odd a request.
(out / "example-scene-text").write_bytes(b"\x00" + bytes(sg)[:end])

gr = layouts.GroundRequest()
gr.sequence, gr.relation_count, gr.source_flags, gr.top_k = 1, 2, C["SOURCE_LABEL_KNOWN"], 3
put(gr.source_label, "red apple")
for i, (code, ref) in enumerate([(codes.Predicate.LEFT, "green mug"), (codes.Predicate.ABOVE, "silver spoon")]):
    gr.relations[i].predicate = int(code)
    put(gr.relations[i].reference, ref)
end = layouts.GroundRequest.relations.offset + 2 * ctypes.sizeof(layouts.RelationEntry)
(out / "example-request-text").write_bytes(b"\x01" + bytes(gr)[:end])
print(f"wrote {out}/example-scene-text and example-request-text")
