"""The grader's channel to the sandboxed child: frames, and what the grader accepts in them.

A frame is b"LDG1", the header's and the payload's lengths (uint32, big endian), a JSON
header and a payload (raw little-endian float64 for arrays). Everything the child sends is
untrusted: the student's code shares the child's process and can write any bytes to the
channel. Each frame type has a schema below (field -> reader); a frame with a missing,
unknown or out-of-range field is a protocol failure, never an exception in the grader.
"""
from __future__ import annotations

import json
import math
import struct
from dataclasses import dataclass

import numpy as np

from . import messages
from .failures import SandboxFailure

MAGIC = b"LDG1"
HEAD = struct.Struct(">II")
MAX_HEADER = 64 * 1024
MAX_PAYLOAD = 8 * 1024 * 1024
MAX_DIMS, MAX_DIM = 4, 100_000
MAX_SECONDS = 1e6                 # a duration the child reports: never more than 11 days
CALL_KINDS = ("exception", "memory", "wrong_type", "blocked_import")
LOAD_KINDS = ("exception", "memory", "blocked_import")


@dataclass
class CallResult:
    index: int
    ok: bool
    value: np.ndarray | None = None
    kind: str = ""              # when not ok: exception, memory, wrong_type, blocked_import
    message: str = ""
    where: str | None = None
    seconds: float = 0.0


@dataclass
class Ready:
    found: dict
    errors: list
    notes: list
    isolation: dict
    blocked: list
    seconds: float


def encode(header: dict, payload: bytes = b"") -> bytes:
    h = json.dumps(header).encode()
    return MAGIC + HEAD.pack(len(h), len(payload)) + h + payload


def lengths(head: bytes) -> tuple[int, int]:
    """(header length, payload length) from the 12 bytes that open a frame."""
    if head[:4] != MAGIC:
        raise SandboxFailure("protocol", messages.text("sandbox.wrote_to_channel"))
    hlen, plen = HEAD.unpack(head[4:])
    if hlen > MAX_HEADER or plen > MAX_PAYLOAD:
        raise SandboxFailure("protocol", messages.text("sandbox.oversized"))
    return hlen, plen


def decode(raw: bytes) -> dict:
    """The JSON header, a mapping with a string `type`."""
    try:
        header = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError):
        raise SandboxFailure("protocol", messages.text("sandbox.unreadable")) from None
    if not isinstance(header, dict) or not isinstance(header.get("type"), str):
        raise SandboxFailure("protocol", messages.text("sandbox.unreadable"))
    return header


# -- field readers: each returns the clean value or raises _Bad ------------------------------
class _Bad(Exception):
    pass


def text(v, limit, keep_newlines=False) -> str:
    """A string from the child, cut to `limit` characters, without control characters (which
    could rewrite a terminal) and without lone surrogates (which no file can hold)."""
    if not isinstance(v, str):
        raise _Bad
    keep = "\n\t" if keep_newlines else ""
    return "".join(c if (c.isprintable() or c in keep) else "?" for c in v[:limit])


def _text(limit, keep_newlines=False):
    return lambda v: text(v, limit, keep_newlines)


def _optional(read):
    return lambda v: None if v is None else (read(v) or None)


def _boolean(v) -> bool:
    if not isinstance(v, bool):
        raise _Bad
    return v


def _count(v) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or not 0 <= v <= 1_000_000:
        raise _Bad
    return v


def _seconds(v) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise _Bad
    if not (isinstance(v, float) and math.isfinite(v)) and not isinstance(v, int):
        raise _Bad
    if not 0 <= v <= MAX_SECONDS:
        raise _Bad
    return float(v)


def _uid(v):
    if v is None:
        return None
    if isinstance(v, bool) or not isinstance(v, int) or not 0 <= v < 2**32:
        raise _Bad
    return v


def _list_of(read, limit):
    def inner(v):
        if not isinstance(v, list) or len(v) > limit:
            raise _Bad
        return [read(x) for x in v]
    return inner


def _choice(options):
    def inner(v):
        if v not in options or not isinstance(v, str):
            raise _Bad
        return v
    return inner


def _mapping(schema, required=()):
    """A dict with only the schema's keys (those in `required` present), each read."""
    def inner(v):
        if not isinstance(v, dict) or not set(v) <= set(schema) or not set(required) <= set(v):
            raise _Bad
        return {k: schema[k](x) for k, x in v.items()}
    return inner


def _found(v) -> dict:
    if not isinstance(v, dict) or len(v) > 100:
        raise _Bad
    return {text(k, 100): _boolean(x) for k, x in v.items()}


LOAD_ERROR = _mapping({"type": _text(100), "message": _text(600), "where": _optional(_text(100)),
                       "traceback": _text(1500, keep_newlines=True), "kind": _choice(LOAD_KINDS),
                       "cell": _optional(_text(50))},
                      required=("type", "message", "kind"))
ISOLATION = _mapping({"hidden": _count, "errors": _list_of(_text(200), 10),
                      "read_only_fs": _boolean, "private_tmp": _boolean, "limits": _boolean,
                      "network_interfaces": _list_of(_text(20), 20), "uid": _uid,
                      "capabilities_dropped": _boolean, "allow_list": _boolean,
                      "fresh_keyrings": _boolean, "own_user_namespace": _boolean,
                      "no_kernel_keys": _boolean})
FRAMES = {
    "progress": _mapping({"type": str, "cell": _text(80)}, required=("type", "cell")),
    "fatal": _mapping({"type": str, "message": _text(300), "isolation": ISOLATION},
                      required=("type", "message")),
    "ready": _mapping({"type": str, "found": _found, "errors": _list_of(LOAD_ERROR, 20),
                       "notes": _list_of(_text(200), 50), "isolation": ISOLATION,
                       "blocked": _list_of(_text(100), 20), "t": _seconds},
                      required=("type", "found", "errors", "notes", "isolation", "blocked", "t")),
    "result": _mapping({"type": str, "i": _count, "ok": _boolean, "shape": _list_of(_count, MAX_DIMS),
                        "t": _seconds, "kind": _choice(CALL_KINDS), "type_name": _text(100),
                        "message": _text(600), "where": _optional(_text(100)),
                        "traceback": _text(1500, keep_newlines=True)},
                       required=("type", "i", "ok", "t")),
}


def read(header: dict, expected: tuple[str, ...]) -> dict:
    """The header checked against its frame type's schema; the type must be `expected`."""
    kind = header.get("type")
    if kind not in expected:
        raise SandboxFailure("protocol", messages.text("sandbox.unexpected"))
    try:
        return FRAMES[kind](header)
    except _Bad:
        raise SandboxFailure("protocol", messages.text("sandbox.malformed_frame",
                                                       kind=kind)) from None


# -- the two answers the grader acts on ---------------------------------------------------
def ready(h: dict, functions, level: str) -> Ready:
    found = h["found"]
    return Ready(found={n: found.get(n) is True for n in functions}, errors=h["errors"],
                 notes=h["notes"], isolation=isolation_report(h["isolation"], level),
                 blocked=h["blocked"], seconds=h["t"])


def result(h: dict, payload: bytes, index: int) -> CallResult:
    """One sample's answer: float64 values of a consistent shape, or why there are none."""
    if h["i"] != index:
        raise SandboxFailure("protocol", messages.text("sandbox.out_of_order"))
    if h["ok"]:
        shape = h.get("shape")
        if shape is None or any(d > MAX_DIM for d in shape) or \
                math.prod(shape) * 8 != len(payload) or set(h) - {"type", "i", "ok", "shape", "t"}:
            raise SandboxFailure("protocol", messages.text("sandbox.inconsistent_shape"))
        value = np.frombuffer(payload, dtype="<f8").reshape(shape).astype(float)
        return CallResult(index=index, ok=True, value=value, seconds=h["t"])
    if "kind" not in h or "message" not in h or "shape" in h or payload:
        raise SandboxFailure("protocol", messages.text("sandbox.malformed_answer"))
    name, msg = h.get("type_name", ""), h["message"]
    return CallResult(index=index, ok=False, kind=h["kind"], message=f"{name}: {msg}" if name else msg,
                      where=h.get("where"), seconds=h["t"])


def isolation_report(v: dict, level: str) -> dict:
    """What the child says it set up, next to the level the grader chose."""
    out = {"level": level}
    for k in ("read_only_fs", "private_tmp", "limits", "capabilities_dropped", "allow_list",
              "fresh_keyrings", "own_user_namespace", "no_kernel_keys"):
        out[k] = v.get(k) is True
    out["uid"] = v.get("uid")
    nets = v.get("network_interfaces")
    out["network"] = "none" if nets == ["lo"] else ("shared" if level == "plain" else "unknown")
    out["hidden_paths"] = v.get("hidden", 0)
    out["errors"] = v.get("errors", [])
    return out
