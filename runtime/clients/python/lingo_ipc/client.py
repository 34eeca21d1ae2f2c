"""The three ports of lingo's IPC services: ScenePublisher, GroundClient, GoalSubscriber.

Every service is opened (or created) with exactly the settings of the layout descriptor, so a
Python process may start before or after ``lingo-runtime serve`` (docs/contracts/ipc.md, "The
start-order rule"). Waiting is event-driven: a scene is followed by a notification on
``PREFIX/scene/event``, a request by one on ``PREFIX/ground/request-event``, and a client sleeps
on ``PREFIX/ground/response-event`` until its reply arrives or its timeout passes.
"""

from __future__ import annotations

import ctypes
import math
import os
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, List, Mapping, Optional, Sequence, Tuple, Union

import iceoryx2 as iox2

from .codes import CONSTANTS, SERVICES, ErrorCode, Predicate, service_names
from .layouts import GroundReply, GroundRequest, SceneGraph

__all__ = [
    "Endpoint",
    "SceneObject",
    "Alternative",
    "Goal",
    "GroundingError",
    "IpcError",
    "ScenePublisher",
    "GroundClient",
    "GoalSubscriber",
    "load_scene_file",
]

MAX_OBJECTS = CONSTANTS["MAX_OBJECTS"]
MAX_RELATIONS = CONSTANTS["MAX_RELATIONS"]
MAX_ALTERNATIVES = CONSTANTS["MAX_ALTERNATIVES"]
MAX_FEATURE_DIM = CONSTANTS["MAX_FEATURE_DIM"]
LABEL_LEN = CONSTANTS["LABEL_LEN"]
PHRASE_LEN = CONSTANTS["PHRASE_LEN"]
ENCODER_ID_LEN = CONSTANTS["ENCODER_ID_LEN"]

Point = Tuple[float, float]
PredicateLike = Union[str, int, Predicate]


class IpcError(RuntimeError):
    """An iceoryx2 call failed (a service that cannot be opened, a port that cannot be made)."""


class GroundingError(Exception):
    """The daemon answered with an error reply.

    ``code`` is an :class:`ErrorCode` (or the raw number when the descriptor does not know it),
    ``message`` the daemon's explanation, ``reply`` the raw :data:`GroundReply`.
    """

    def __init__(self, code: Union[ErrorCode, int], message: str, reply: Any = None) -> None:
        super().__init__(f"{getattr(code, 'wire_name', code)}: {message}")
        self.code = code
        self.message = message
        self.reply = reply


def _setup(what: str, f: Callable[[], Any]) -> Any:
    try:
        return f()
    except Exception as e:  # the bindings raise one exception class per failure kind
        raise IpcError(f"{what}: {type(e).__name__}: {e}") from e


# --- checks and writers -------------------------------------------------------------------


def _finite(name: str, v: Any) -> float:
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: {v!r} is not a number") from None
    if not math.isfinite(x):
        raise ValueError(f"{name}: {x} is not finite")
    return x


def _point(name: str, v: Any) -> Point:
    try:
        x, y = v
    except (TypeError, ValueError):
        raise ValueError(f"{name}: {v!r} is not a pair of numbers") from None
    return _finite(f"{name}[0]", x), _finite(f"{name}[1]", y)


def _uint(name: str, v: Any, bits: int = 32) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or not 0 <= v < (1 << bits):
        raise ValueError(f"{name}: {v!r} is not an integer in 0..{(1 << bits) - 1}")
    return v


def _text(name: str, s: Any, capacity: int, allow_empty: bool = False) -> bytes:
    if not isinstance(s, str):
        raise ValueError(f"{name}: {s!r} is not a string")
    b = s.encode("utf-8")
    if len(b) > capacity:
        raise ValueError(f"{name}: {len(b)} bytes of UTF-8 is over the capacity of {capacity} ({s!r})")
    if not allow_empty and not s.strip():
        raise ValueError(f"{name}: empty or only spaces")
    return b


def _truncate(s: str, capacity: int) -> bytes:
    """``s`` as UTF-8, cut at a character boundary to fit ``capacity`` bytes."""
    b = s.encode("utf-8")
    if len(b) <= capacity:
        return b
    return b[:capacity].decode("utf-8", errors="ignore").encode("utf-8")


def _write_str(fs: Any, b: bytes) -> None:
    fs.len = len(b)
    ctypes.memmove(ctypes.addressof(fs.bytes), b, len(b))


def _read_str(fs: Any) -> str:
    n = min(int(fs.len), len(fs.bytes))
    return bytes(fs.bytes[:n]).decode("utf-8", errors="replace")


def _vector(name: str, v: Any) -> List[float]:
    try:
        vals = list(v)
    except TypeError:
        raise ValueError(f"{name}: not a sequence of numbers") from None
    if not 0 < len(vals) <= MAX_FEATURE_DIM:
        raise ValueError(f"{name}: {len(vals)} values, must be 1..={MAX_FEATURE_DIM}")
    return [_finite(f"{name}[{i}]", x) for i, x in enumerate(vals)]


def _timeout(v: Any) -> float:
    t = _finite("timeout", v)
    if t <= 0:
        raise ValueError(f"timeout: {t} must be positive")
    return t


def _predicate(name: str, p: PredicateLike) -> int:
    if isinstance(p, Predicate):
        return int(p)
    if isinstance(p, str):
        try:
            return int(Predicate.from_name(p))  # type: ignore[attr-defined]
        except ValueError as e:
            raise ValueError(f"{name}: {e}") from None
    if isinstance(p, int) and not isinstance(p, bool):
        try:
            return int(Predicate(p))
        except ValueError:
            raise ValueError(f"{name}: unknown predicate code {p}") from None
    raise ValueError(f"{name}: {p!r} is not a predicate name")


# --- data ---------------------------------------------------------------------------------


@dataclass
class SceneObject:
    """One detected object: its id, label (text mode), centre and size in metres, an optional
    visual feature (then the scene's ``encoder_id`` must name its encoder) and an optional
    detector score in [0, 1] (below 0.3 the daemon takes the object as an obstacle only)."""

    id: int
    center: Point
    size: Point
    label: Optional[str] = None
    feature: Optional[Sequence[float]] = None
    score: Optional[float] = None

    @classmethod
    def from_mapping(cls, m: Mapping[str, Any]) -> "SceneObject":
        """From a scene-file object (``{"id", "label", "center", "size", "feature"?, "score"?}``)."""
        return cls(id=m["id"], center=tuple(m["center"]), size=tuple(m["size"]), label=m.get("label"), feature=m.get("feature"), score=m.get("score"))  # type: ignore[arg-type]


def load_scene_file(path: Union[str, "os.PathLike[str]"]) -> Tuple[List[SceneObject], Tuple[Point, Point]]:
    """Reads a scene file (docs/contracts/scene-file.md) as (objects, workspace) for :meth:`ScenePublisher.publish`."""
    import json

    with open(path, encoding="utf-8") as f:
        d = json.load(f)
    ws = d.get("workspace", {"min": [0.0, 0.0], "max": [1.0, 0.5]})
    return [SceneObject.from_mapping(o) for o in d["objects"]], (tuple(ws["min"]), tuple(ws["max"]))  # type: ignore[return-value]


@dataclass
class Alternative:
    """One ranked alternative goal."""

    xy: Point
    log_density: float
    mass_share: float


@dataclass
class Goal:
    """A successful reply: the goal in scene-frame metres and what came with it."""

    goal: Point
    log_density: float
    entropy: Optional[float]
    cell: Tuple[int, int]
    alternatives: List[Alternative]
    request_sequence: int
    scene_sequence: int
    step_count: int
    compute_us: int
    source_id: Optional[int]
    contained: bool
    #: The probability that the goal satisfies the instruction (``REPLY_CONFIDENCE``), or None
    #: when the daemon's model has no confidence file or the request asked for no entropy.
    confidence: Optional[float] = None
    raw: Any = field(repr=False, default=None)

    @classmethod
    def from_reply(cls, r: Any) -> "Goal":
        """From a :data:`GroundReply` (counts clamped to the capacities)."""
        n = min(int(r.alternative_count), MAX_ALTERNATIVES)
        return cls(
            goal=(r.goal[0], r.goal[1]),
            log_density=r.log_density,
            entropy=None if r.flags & CONSTANTS["REPLY_NO_ENTROPY"] else r.entropy,
            cell=(r.cell[0], r.cell[1]),
            alternatives=[
                Alternative((a.xy[0], a.xy[1]), a.log_density, a.mass_share) for a in list(r.alternatives)[:n]
            ],
            request_sequence=r.request_sequence,
            scene_sequence=r.scene_sequence,
            step_count=r.step_count,
            compute_us=r.compute_us,
            source_id=r.source_id if r.flags & CONSTANTS["REPLY_SOURCE"] else None,
            contained=bool(r.flags & CONSTANTS["REPLY_CONTAINED"]),
            confidence=(r.flags >> CONSTANTS["REPLY_CONFIDENCE_SHIFT"]) / 65535.0
            if r.flags & CONSTANTS["REPLY_CONFIDENCE"]
            else None,
            raw=r,
        )


def _error_of(r: Any) -> GroundingError:
    try:
        code: Union[ErrorCode, int] = ErrorCode(r.error)
    except ValueError:
        code = int(r.error)
    return GroundingError(code, _read_str(r.message), r)


def _copy(ptr: Any, cls: Any) -> Any:
    """A private copy of the payload behind a ``ctypes.POINTER``."""
    out = cls()
    ctypes.memmove(ctypes.addressof(out), ptr, ctypes.sizeof(cls))
    return out


# --- the node and the services ------------------------------------------------------------

_NODE_COUNTER = 0


class Endpoint:
    """One iceoryx2 node and the service names under a prefix.

    Creating one removes what dead processes left behind (``try_cleanup_dead_nodes``), so that
    a restarted process finds its dead predecessor's port slots free. Several ports may share
    one endpoint; each port class makes its own when none is given.
    """

    def __init__(self, prefix: str = SERVICES["default_prefix"], node_name: Optional[str] = None) -> None:
        global _NODE_COUNTER
        self.prefix = prefix
        self.names = service_names(prefix)
        _NODE_COUNTER += 1
        name = node_name or f"lingo-py-{os.getpid()}-{_NODE_COUNTER}"
        self.node = _setup(
            "the iceoryx2 node",
            lambda: iox2.NodeBuilder.new().name(iox2.NodeName.new(name)).create(iox2.ServiceType.Ipc),
        )
        self.cleanup_dead_nodes()

    def cleanup_dead_nodes(self) -> Any:
        """Removes the resources of nodes whose process died."""
        return self.node.try_cleanup_dead_nodes()

    def _builder(self, name: str) -> Any:
        return self.node.service_builder(iox2.ServiceName.new(name))

    def scene_service(self, payload: Any = SceneGraph) -> Any:
        """``PREFIX/scene`` with the descriptor's settings (``payload`` only for tests)."""
        return self._pubsub(self.names["scene"], payload, SERVICES["scene"]["settings"], "the scene service")

    def goal_service(self, payload: Any = GroundReply) -> Any:
        """``PREFIX/goal`` with the descriptor's settings."""
        return self._pubsub(self.names["goal"], payload, SERVICES["goal"]["settings"], "the goal service")

    def _pubsub(self, name: str, payload: Any, c: Mapping[str, Any], what: str) -> Any:
        def make() -> Any:
            return (
                self._builder(name)
                .publish_subscribe(payload)
                .history_size(c["history_size"])
                .subscriber_max_buffer_size(c["subscriber_max_buffer_size"])
                .subscriber_max_borrowed_samples(c["subscriber_max_borrowed_samples"])
                .enable_safe_overflow(c["enable_safe_overflow"])
                .max_publishers(c["max_publishers"])
                .max_subscribers(c["max_subscribers"])
                .max_nodes(c["max_nodes"])
                .open_or_create()
            )

        return _setup(f"{what} {name}", make)

    def ground_service(self, request: Any = GroundRequest, response: Any = GroundReply) -> Any:
        """``PREFIX/ground`` with the descriptor's settings (the types only for tests)."""
        c = SERVICES["ground"]["settings"]
        name = self.names["ground"]

        def make() -> Any:
            return (
                self._builder(name)
                .request_response(request, response)
                .max_servers(c["max_servers"])
                .max_clients(c["max_clients"])
                .max_active_requests_per_client(c["max_active_requests_per_client"])
                .max_response_buffer_size(c["max_response_buffer_size"])
                .max_nodes(c["max_nodes"])
                .open_or_create()
            )

        return _setup(f"the grounding service {name}", make)

    def event_service(self, name: str) -> Any:
        """An event service with the descriptor's event settings."""
        c = SERVICES["event_settings"]
        return _setup(
            f"the event service {name}",
            lambda: self._builder(name)
            .event()
            .max_notifiers(c["max_notifiers"])
            .max_listeners(c["max_listeners"])
            .max_nodes(c["max_nodes"])
            .open_or_create(),
        )

    def notifier(self, name: str) -> Any:
        """A notifier on the event service ``name``."""
        svc = self.event_service(name)
        return _setup(f"a notifier on {name}", lambda: svc.notifier_builder().create())

    def listener(self, name: str) -> Any:
        """A listener on the event service ``name``."""
        svc = self.event_service(name)
        return _setup(f"a listener on {name}", lambda: svc.listener_builder().create())


def _endpoint(prefix: str, endpoint: Optional[Endpoint]) -> Endpoint:
    if endpoint is not None:
        if endpoint.prefix != prefix and prefix != SERVICES["default_prefix"]:
            raise ValueError(f"prefix: {prefix!r} differs from the endpoint's {endpoint.prefix!r}")
        return endpoint
    return Endpoint(prefix)


class ScenePublisher:
    """Perception's port: publishes scene graphs on ``PREFIX/scene`` (latest wins) and wakes
    the daemon on ``PREFIX/scene/event``."""

    def __init__(self, prefix: str = SERVICES["default_prefix"], endpoint: Optional[Endpoint] = None) -> None:
        self.endpoint = _endpoint(prefix, endpoint)
        self._service = self.endpoint.scene_service()
        self._publisher = _setup("the scene publisher", lambda: self._service.publisher_builder().create())
        self._notifier = self.endpoint.notifier(self.endpoint.names["scene_event"])
        self._sequence = 0

    def publish(
        self,
        objects: Iterable[Union[SceneObject, Mapping[str, Any]]],
        workspace: Tuple[Point, Point] = ((0.0, 0.0), (1.0, 0.5)),
        sequence: Optional[int] = None,
        encoder_id: Optional[str] = None,
        timestamp_ns: Optional[int] = None,
    ) -> int:
        """Publishes one scene and returns its sequence number.

        ``objects``: :class:`SceneObject` or scene-file mappings, in node order. Text mode (no
        object has a ``feature``) sends labels only and the daemon embeds them; otherwise every
        feature must have the same length and ``encoder_id`` must name their encoder (the
        model's). ``sequence`` defaults to one more than the last; ``timestamp_ns`` to now
        (CLOCK_REALTIME). Bad input raises ValueError naming the field; nothing is sent then.
        """
        objs = [o if isinstance(o, SceneObject) else SceneObject.from_mapping(o) for o in objects]
        if not 0 < len(objs) <= MAX_OBJECTS:
            raise ValueError(f"objects: {len(objs)} objects, must be 1..={MAX_OBJECTS}")
        try:
            wmin, wmax = workspace
        except (TypeError, ValueError):
            raise ValueError("workspace: not a pair (min, max)") from None
        wmin = _point("workspace.min", wmin)
        wmax = _point("workspace.max", wmax)
        if not (wmin[0] < wmax[0] and wmin[1] < wmax[1]):
            raise ValueError(f"workspace: empty ({wmin} .. {wmax})")
        seq = self._sequence + 1 if sequence is None else _uint("sequence", sequence, 64)
        ts = time.time_ns() if timestamp_ns is None else _uint("timestamp_ns", timestamp_ns, 64)
        checked = []
        ids = set()
        dim = 0
        for i, o in enumerate(objs):
            oid = _uint(f"objects[{i}].id", o.id)
            if oid in ids:
                raise ValueError(f"objects[{i}].id: {oid} is repeated")
            ids.add(oid)
            center = _point(f"objects[{i}].center", o.center)
            size = _point(f"objects[{i}].size", o.size)
            if size[0] <= 0 or size[1] <= 0:
                raise ValueError(f"objects[{i}].size: {size} must be positive")
            label = None if o.label is None else _text(f"objects[{i}].label", o.label, LABEL_LEN)
            feature = None if o.feature is None else _vector(f"objects[{i}].feature", o.feature)
            if label is None and feature is None:
                raise ValueError(f"objects[{i}]: neither a label nor a feature")
            if feature is not None:
                if dim and len(feature) != dim:
                    raise ValueError(f"objects[{i}].feature: {len(feature)} values, the others have {dim}")
                dim = len(feature)
            score = None
            if o.score is not None:
                score = _finite(f"objects[{i}].score", o.score)
                if not 0.0 <= score <= 1.0:
                    raise ValueError(f"objects[{i}].score: {score} is not within [0, 1]")
            checked.append((oid, center, size, label, feature, score))
        enc = b""
        if dim:
            if encoder_id is None:
                raise ValueError("encoder_id: objects have features, name their encoder")
            enc = _text("encoder_id", encoder_id, ENCODER_ID_LEN)

        sample = _setup("loaning a scene", lambda: self._publisher.loan_uninit())
        ctypes.memset(sample.payload_ptr, 0, ctypes.sizeof(SceneGraph))
        s = sample.payload().contents
        s.sequence = seq
        s.timestamp_ns = ts
        s.workspace_min[0], s.workspace_min[1] = wmin
        s.workspace_max[0], s.workspace_max[1] = wmax
        s.object_count = len(checked)
        s.feature_dim = dim
        _write_str(s.encoder_id, enc)
        for e, (oid, center, size, label, feature, score) in zip(s.objects, checked):
            e.id = oid
            e.center[0], e.center[1] = center
            e.size[0], e.size[1] = size
            flags = 0
            if feature is not None:
                flags |= CONSTANTS["OBJECT_FEATURE"]
                e.feature[: len(feature)] = feature
            if label is not None:
                flags |= CONSTANTS["OBJECT_LABEL"]
                _write_str(e.label, label)
            if score is not None:
                flags |= CONSTANTS["OBJECT_SCORE"] | (round(score * 65535) << CONSTANTS["OBJECT_SCORE_SHIFT"])
            e.flags = flags
        del s
        _setup("sending a scene", lambda: sample.assume_init().send())
        _setup("the scene event", lambda: self._notifier.notify())
        self._sequence = seq
        return seq

    def close(self) -> None:
        """Drops the ports (the daemon keeps its copy of the last scene)."""
        for attr in ("_notifier", "_publisher"):
            p = getattr(self, attr, None)
            if p is not None:
                p.delete()
                setattr(self, attr, None)


class GroundClient:
    """A client of ``PREFIX/ground``: sends a request, wakes the daemon, waits for the reply."""

    def __init__(self, prefix: str = SERVICES["default_prefix"], endpoint: Optional[Endpoint] = None) -> None:
        self.endpoint = _endpoint(prefix, endpoint)
        self._service = self.endpoint.ground_service()
        self._client = _setup("the grounding client", lambda: self._service.client_builder().create())
        self._notifier = self.endpoint.notifier(self.endpoint.names["request_event"])
        self._listener = self.endpoint.listener(self.endpoint.names["response_event"])
        self._sequence = time.time_ns() // 1000

    # -- the two modes --

    def ground(
        self,
        relations: Sequence[Tuple[str, PredicateLike]],
        source_label: Optional[str] = None,
        source_id: Optional[int] = None,
        top_k: int = 3,
        timeout: float = 5.0,
        min_scene_sequence: int = 0,
        source_size: Optional[Point] = None,
        sequence: Optional[int] = None,
        entropy: bool = True,
    ) -> Goal:
        """Text mode: ``relations`` as (reference phrase, predicate name) in instruction order;
        the daemon embeds the phrases with its model's encoder.

        ``source_label`` or ``source_id`` (not both) names the moved object, which leaves the
        reference mixtures and whose footprint the goal keeps clear. ``entropy=False`` asks for
        no entropy (the goal's ``entropy`` is then None); with ``top_k=0`` as well the daemon
        searches the goal alone, without a pass over the whole grid. Raises ValueError for bad
        input (nothing sent), :class:`GroundingError` for an error reply, TimeoutError when no
        reply came within ``timeout`` seconds (no daemon running, or it died).
        """
        rels = self._relations(relations)
        checked = [(ref, _text(f"relations[{i}].reference", ref, PHRASE_LEN), code) for i, (ref, code) in enumerate(rels)]

        def fill(r: Any) -> None:
            r.relation_count = len(checked)
            for e, (_, ref, code) in zip(r.relations, checked):
                e.predicate = code
                e.flags = 0
                _write_str(e.reference, ref)

        return self._ground(fill, source_label, source_id, source_size, top_k, timeout, min_scene_sequence, sequence, entropy)

    def ground_embedded(
        self,
        relations: Sequence[Tuple[str, PredicateLike, Sequence[float], Sequence[float]]],
        encoder_id: str,
        source_label: Optional[str] = None,
        source_id: Optional[int] = None,
        top_k: int = 3,
        timeout: float = 5.0,
        min_scene_sequence: int = 0,
        source_size: Optional[Point] = None,
        sequence: Optional[int] = None,
        entropy: bool = True,
    ) -> Goal:
        """Embedded mode: ``relations`` as (reference phrase, predicate, reference embedding,
        predicate embedding), every embedding of the same length, made by ``encoder_id`` (the
        model's; the predicate embedding is the encoding of its phrase, ``above left``). The
        phrase is only logged (cut to 64 bytes at a character boundary). Otherwise as
        :meth:`ground`."""
        if not isinstance(relations, (list, tuple)):
            raise ValueError("relations: not a list")
        if not 0 < len(relations) <= MAX_RELATIONS:
            raise ValueError(f"relations: {len(relations)} relations, must be 1..={MAX_RELATIONS}")
        enc = _text("encoder_id", encoder_id, ENCODER_ID_LEN)
        checked = []
        dim = 0
        for i, rel in enumerate(relations):
            try:
                ref, pred, ref_emb, pred_emb = rel
            except (TypeError, ValueError):
                raise ValueError(f"relations[{i}]: not (reference, predicate, ref_emb, pred_emb)") from None
            if not isinstance(ref, str):
                raise ValueError(f"relations[{i}].reference: {ref!r} is not a string")
            code = _predicate(f"relations[{i}].predicate", pred)
            re_ = _vector(f"relations[{i}].ref_emb", ref_emb)
            pe = _vector(f"relations[{i}].pred_emb", pred_emb)
            if len(re_) != len(pe) or (dim and len(re_) != dim):
                raise ValueError(f"relations[{i}]: embeddings of {len(re_)} and {len(pe)} values, all must have the same length")
            dim = len(re_)
            checked.append((_truncate(ref, PHRASE_LEN), code, re_, pe))

        def fill(r: Any) -> None:
            r.relation_count = len(checked)
            r.embedding_dim = dim
            _write_str(r.encoder_id, enc)
            for e, (ref, code, re_, pe) in zip(r.relations, checked):
                e.ref_emb[:dim] = re_
                e.pred_emb[:dim] = pe
                e.predicate = code
                e.flags = CONSTANTS["RELATION_EMBEDDED"]
                _write_str(e.reference, ref)

        return self._ground(fill, source_label, source_id, source_size, top_k, timeout, min_scene_sequence, sequence, entropy)

    # -- plumbing --

    @staticmethod
    def _relations(relations: Sequence[Tuple[str, PredicateLike]]) -> List[Tuple[str, int]]:
        if not isinstance(relations, (list, tuple)):
            raise ValueError("relations: not a list of (reference, predicate)")
        if not 0 < len(relations) <= MAX_RELATIONS:
            raise ValueError(f"relations: {len(relations)} relations, must be 1..={MAX_RELATIONS}")
        out = []
        for i, rel in enumerate(relations):
            try:
                ref, pred = rel
            except (TypeError, ValueError):
                raise ValueError(f"relations[{i}]: not a (reference, predicate) pair") from None
            out.append((ref, _predicate(f"relations[{i}].predicate", pred)))
        return out

    def _ground(
        self,
        fill_relations: Callable[[Any], None],
        source_label: Optional[str],
        source_id: Optional[int],
        source_size: Optional[Point],
        top_k: int,
        timeout: float,
        min_scene_sequence: int,
        sequence: Optional[int],
        entropy: bool,
    ) -> Goal:
        if not isinstance(entropy, bool):
            raise ValueError(f"entropy: {entropy!r} is not a bool")
        if source_label is not None and source_id is not None:
            raise ValueError("source_label: the moved object is named both by label and by id")
        label = None if source_label is None else _text("source_label", source_label, LABEL_LEN)
        sid = None if source_id is None else _uint("source_id", source_id)
        size = None
        if source_size is not None:
            size = _point("source_size", source_size)
            if size[0] <= 0 or size[1] <= 0:
                raise ValueError(f"source_size: {size} must be positive")
        if isinstance(top_k, bool) or not isinstance(top_k, int) or not 0 <= top_k <= MAX_ALTERNATIVES:
            raise ValueError(f"top_k: {top_k!r} must be 0..={MAX_ALTERNATIVES}")
        _uint("min_scene_sequence", min_scene_sequence, 64)
        _timeout(timeout)
        seq = sequence if sequence is not None else self._next_sequence()
        _uint("sequence", seq, 64)

        def fill(r: Any) -> None:
            r.sequence = seq
            r.min_scene_sequence = min_scene_sequence
            r.top_k = top_k
            r.options = 0 if entropy else CONSTANTS["REQUEST_NO_ENTROPY"]
            flags = 0
            if sid is not None:
                flags |= CONSTANTS["SOURCE_ID_KNOWN"]
                r.source_id = sid
            if label is not None:
                flags |= CONSTANTS["SOURCE_LABEL_KNOWN"]
                _write_str(r.source_label, label)
            if size is not None:
                flags |= CONSTANTS["SOURCE_SIZE_KNOWN"]
                r.source_size[0], r.source_size[1] = size
            r.source_flags = flags
            fill_relations(r)

        reply = self.request_raw(fill, timeout)
        if reply.error != 0:
            raise _error_of(reply)
        return Goal.from_reply(reply)

    def _next_sequence(self) -> int:
        self._sequence += 1
        return self._sequence

    def request_raw(self, fill: Callable[[Any], None], timeout: float = 5.0) -> Any:
        """Sends the request ``fill`` writes into a zeroed :data:`GroundRequest` (in shared
        memory, no checks: for tests and tools) and returns a copy of the :data:`GroundReply`,
        whatever its error code. TimeoutError when none came within ``timeout`` seconds."""
        t = _timeout(timeout)
        start = time.monotonic()
        # Wake-ups meant for earlier requests would only cost a spurious loop below.
        _setup("draining the response event", lambda: self._listener.try_wait())
        req = _setup("loaning a request", lambda: self._client.loan_uninit())
        ctypes.memset(req.payload_ptr, 0, ctypes.sizeof(GroundRequest))
        payload = req.payload().contents
        fill(payload)
        del payload
        pending = _setup("sending a request", lambda: req.assume_init().send())
        try:
            _setup("the request event", lambda: self._notifier.notify())
            while True:
                response = _setup("receiving a reply", lambda: pending.receive())
                if response is not None:
                    try:
                        return _copy(response.payload_ptr, GroundReply)
                    finally:
                        response.delete()
                left = t - (time.monotonic() - start)
                if left <= 0:
                    raise TimeoutError(f"no reply within {t:.1f} s (is lingo-runtime serve running?)")
                # One response event for all clients of the prefix: any wake-up means "look
                # again"; a notification between receive and this wait stays pending.
                _setup("waiting on the response event", lambda: self._listener.timed_wait(iox2.Duration.from_secs_f64(left)))
        finally:
            pending.delete()

    def close(self) -> None:
        """Drops the ports."""
        for attr in ("_listener", "_notifier", "_client"):
            p = getattr(self, attr, None)
            if p is not None:
                p.delete()
                setattr(self, attr, None)


class GoalSubscriber:
    """A planner's port: receives every goal the daemon publishes on ``PREFIX/goal``."""

    def __init__(self, prefix: str = SERVICES["default_prefix"], endpoint: Optional[Endpoint] = None) -> None:
        self.endpoint = _endpoint(prefix, endpoint)
        self._service = self.endpoint.goal_service()
        self._subscriber = _setup("the goal subscriber", lambda: self._service.subscriber_builder().create())
        self._listener = self.endpoint.listener(self.endpoint.names["goal_event"])

    def next(self, timeout: Optional[float] = None) -> Optional[Goal]:
        """The next goal, waiting up to ``timeout`` seconds (None: until one arrives or a
        signal interrupts the wait); None when none came."""
        start = time.monotonic()
        while True:
            sample = _setup("receiving a goal", lambda: self._subscriber.receive())
            if sample is not None:
                try:
                    return Goal.from_reply(_copy(sample.payload_ptr, GroundReply))
                finally:
                    sample.delete()
            if timeout is None:
                if not _setup("waiting on the goal event", lambda: self._listener.blocking_wait()):
                    return None
                continue
            left = _finite("timeout", timeout) - (time.monotonic() - start)
            if left <= 0:
                return None
            _setup("waiting on the goal event", lambda: self._listener.timed_wait(iox2.Duration.from_secs_f64(left)))

    def close(self) -> None:
        """Drops the ports."""
        for attr in ("_listener", "_subscriber"):
            p = getattr(self, attr, None)
            if p is not None:
                p.delete()
                setattr(self, attr, None)
