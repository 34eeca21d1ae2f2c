"""ctypes mirrors of lingo's ``#[repr(C)]`` IPC messages, built from the layout descriptor.

Each structure is built at import from the generated descriptor (``_descriptor.py``, made from
``runtime/clients/ipc-layout.json``). Its iceoryx2 type name is then *computed from the ctypes
layout itself* (sizes, alignments, field offsets and element types as ctypes laid them out),
with the same hash as the Rust side (``runtime/src/ipc/layout.rs``): FNV-1a, 32 bits, over the
canonical text ``Name{size,align:field@offset:type*count;...}`` with nested layouts spelled out
in braces. Import fails when a computed offset, size, alignment or type name differs from the
descriptor, so a Python mirror can never open a service with a layout the daemon does not use.
"""

from __future__ import annotations

import ctypes
from typing import Any, Dict, List, Sequence, Tuple, Type

from ._descriptor import DESCRIPTOR

__all__ = [
    "LAYOUT_VERSION",
    "LayoutError",
    "Structures",
    "FixedStr48",
    "FixedStr64",
    "FixedStr160",
    "ObjectEntry",
    "SceneGraph",
    "RelationEntry",
    "GroundRequest",
    "AlternativeEntry",
    "GroundReply",
    "build_structure",
    "canonical",
    "fnv1a32",
    "layout_hash",
    "computed_type_name",
    "describe",
]

#: The layout version every message name carries (``/2``).
LAYOUT_VERSION: int = int(DESCRIPTOR["layout_version"])

_SCALARS: Dict[str, Any] = {
    "u8": ctypes.c_uint8,
    "u32": ctypes.c_uint32,
    "u64": ctypes.c_uint64,
    "f32": ctypes.c_float,
}


class LayoutError(ImportError):
    """The ctypes layout disagrees with the descriptor (offset, size, alignment or name)."""


class _Layout(ctypes.Structure):
    """Base of every generated structure: carries the layout name and the iceoryx2 type name."""

    _layout_name_: str = ""
    _type_name_: str = ""

    @classmethod
    def type_name(cls) -> str:
        """The iceoryx2 type name (``lingo::SceneGraph/2-34915184``), computed from the layout.

        ``iceoryx2.get_type_name`` calls this, so a service opened with this structure as its
        payload carries the same name as the Rust message. Nested layouts (no message of their
        own) return their layout name.
        """
        return cls._type_name_ or cls._layout_name_


def _scalar_name(t: Any) -> str:
    for name, ct in _SCALARS.items():
        if t is ct:
            return name
    raise LayoutError(f"ctypes type {t!r} has no lingo spelling (u8, u32, u64, f32 or a layout)")


def _element(t: Any) -> Tuple[Any, int]:
    """(element type, count) of a ctypes field type."""
    if isinstance(t, type) and issubclass(t, ctypes.Array):
        return t._type_, t._length_
    return t, 1


def _type_text(t: Any) -> str:
    if isinstance(t, type) and issubclass(t, _Layout):
        return canonical(t)
    return _scalar_name(t)


def canonical(cls: Type[ctypes.Structure]) -> str:
    """The canonical text of a ctypes structure's layout, read off ctypes (not the descriptor).

    ``Name{size,align:field@offset:type*count;...}``, nested layouts spelled out in braces: the
    input of :func:`layout_hash`, identical to Rust's ``layout::canonical``.
    """
    name = getattr(cls, "_layout_name_", "") or cls.__name__
    parts = [f"{name}{{{ctypes.sizeof(cls)},{ctypes.alignment(cls)}:"]
    for fname, ftype in cls._fields_:  # type: ignore[attr-defined]
        elem, count = _element(ftype)
        offset = getattr(cls, fname).offset
        parts.append(f"{fname}@{offset}:{_type_text(elem)}*{count};")
    parts.append("}")
    return "".join(parts)


def fnv1a32(data: bytes) -> int:
    """FNV-1a, 32 bits."""
    h = 0x811C9DC5
    for b in data:
        h = ((h ^ b) * 0x01000193) & 0xFFFFFFFF
    return h


def layout_hash(cls: Type[ctypes.Structure]) -> str:
    """The layout hash of a ctypes structure, 8 lowercase hex digits."""
    return f"{fnv1a32(canonical(cls).encode('utf-8')):08x}"


def computed_type_name(cls: Type[ctypes.Structure], name: str | None = None) -> str:
    """``lingo::NAME/VERSION-HASH`` for a ctypes structure, from its own layout."""
    n = name or getattr(cls, "_layout_name_", "") or cls.__name__
    return f"lingo::{n}/{LAYOUT_VERSION}-{layout_hash(cls)}"


def build_structure(
    name: str,
    fields: Sequence[Tuple[str, str, int]],
    known: Dict[str, Type[ctypes.Structure]],
    message: bool = False,
) -> Type[ctypes.Structure]:
    """A ctypes structure named ``name`` with ``fields`` as (name, type, count) in this order.

    ``type`` is ``u8``, ``u32``, ``u64``, ``f32`` or a layout in ``known``. With ``message``
    the structure's ``type_name()`` is its computed ``lingo::`` name. Used for the descriptor's
    layouts and, in tests, for deliberately wrong mirrors (two fields swapped).
    """
    cfields: List[Tuple[str, Any]] = []
    for fname, ftype, count in fields:
        base = _SCALARS.get(ftype) or known.get(ftype)
        if base is None:
            raise LayoutError(f"{name}.{fname}: unknown type {ftype!r}")
        cfields.append((fname, base * count if count != 1 else base))
    cls = type(name, (_Layout,), {"_fields_": cfields, "_layout_name_": name, "__doc__": f"lingo's {name} (ctypes)."})
    if message:
        cls._type_name_ = computed_type_name(cls, name)
    return cls  # type: ignore[return-value]


def describe(cls: Type[ctypes.Structure]) -> Dict[str, Any]:
    """A ctypes structure as the descriptor spells a layout (name, size, align, fields)."""
    fields = []
    for fname, ftype in cls._fields_:  # type: ignore[attr-defined]
        elem, count = _element(ftype)
        tname = elem._layout_name_ if isinstance(elem, type) and issubclass(elem, _Layout) else _scalar_name(elem)
        fields.append({"name": fname, "offset": getattr(cls, fname).offset, "type": tname, "count": count})
    return {"name": cls._layout_name_, "size": ctypes.sizeof(cls), "align": ctypes.alignment(cls), "fields": fields}


def _build_all() -> Dict[str, Type[ctypes.Structure]]:
    known: Dict[str, Type[ctypes.Structure]] = {}
    for lay in DESCRIPTOR["layouts"]:
        fields = [(f["name"], f["type"], f["count"]) for f in sorted(lay["fields"], key=lambda f: f["offset"])]
        cls = build_structure(lay["name"], fields, known, message=lay["type_name"] is not None)
        got = describe(cls)
        want = {k: lay[k] for k in ("name", "size", "align")}
        want["fields"] = [{k: f[k] for k in ("name", "offset", "type", "count")} for f in lay["fields"]]
        if got != want:
            raise LayoutError(f"ctypes lays out {lay['name']} as {got}, the descriptor says {want}")
        if lay["type_name"] is not None:
            if cls.type_name() != lay["type_name"] or layout_hash(cls) != lay["hash"]:
                raise LayoutError(
                    f"{lay['name']}: the ctypes layout hashes to {cls.type_name()}, the descriptor names {lay['type_name']}"
                )
        known[lay["name"]] = cls
    return known


#: Every layout of the descriptor, by name.
Structures: Dict[str, Type[ctypes.Structure]] = _build_all()

FixedStr48: Any = Structures["FixedStr48"]
FixedStr64: Any = Structures["FixedStr64"]
FixedStr160: Any = Structures["FixedStr160"]
ObjectEntry: Any = Structures["ObjectEntry"]
SceneGraph: Any = Structures["SceneGraph"]
RelationEntry: Any = Structures["RelationEntry"]
GroundRequest: Any = Structures["GroundRequest"]
AlternativeEntry: Any = Structures["AlternativeEntry"]
GroundReply: Any = Structures["GroundReply"]
