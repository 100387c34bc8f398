"""The wire encoding of what robots send each other, authenticated per team.

Every message is one frame::

    header  "RB" | version u8 | kind u8 | boot u64 | counter u64      (20 bytes)
    body    kind-specific fields (below)
    tag     HMAC-SHA256(team key, team name + header + body), first 16 bytes

* kinds: 1 a protocol :class:`~runtime.commitment.SyncMsg`, 2 a global blackboard
  variable (:class:`~runtime.engine.VarMsg`), 3 what the world tells a robot it senses
  (JSON object), 4 a robot's command to the world (JSON object).
* strings: u8 length + UTF-8 (at most :data:`MAX_STRING` bytes); an optional string has
  length 255 for None; floats: IEEE 754 f64, big-endian, finite and bounded.
* sync body: commitment, instance, sender, sender_role, state, to (optional), roles
  (u8 count, each optional), seq u32, stamp f64.
* var body: sender, key, value (tagged: 0 None, 1 bool, 2 int i64, 3 float, 4 string,
  5 tuple of up to 8 floats), stamp f64.

``boot`` (the sender's start time in ms) and ``counter`` (per boot, from 1) make every
frame unique: a receiver (:class:`Verifier`) accepts a counter once, within a window of
:data:`WINDOW` behind the highest seen, and a boot only if it is not older than the
sender's current one, so a replayed or duplicated frame gets nothing. Stamps are the
sender's clock (docs/deploy.md, "Clocks"). Anything malformed, truncated, oversized, of
another version, failing the tag, replayed or from a robot not in the team raises
:class:`WireError` with its reason; nothing in a frame is trusted before the tag holds.
"""

from __future__ import annotations

import hmac
import json
import math
import struct
from dataclasses import dataclass, field
from typing import Any, Literal, overload

from runtime.commitment import SyncMsg
from runtime.engine import VarMsg

VERSION = 1
MAGIC = b"RB"
KIND_SYNC, KIND_VAR, KIND_OBS, KIND_CMD = 1, 2, 3, 4
_HEADER = struct.Struct("!2sBBQQ")
HEADER_SIZE = _HEADER.size  # 20
TAG_SIZE = 16
MAX_STRING = 64
MAX_ROLES = 16
MAX_FRAME = 512  # sync and var frames
MAX_JSON_FRAME = 65536  # world <-> robot frames
WINDOW = 64
MAX_ABS = 1e9  # every number on the wire is finite and within this bound
_NONE = 255
_F64 = struct.Struct("!d")
_U32 = struct.Struct("!I")
_I64 = struct.Struct("!q")

REASONS = (
    "oversized",
    "truncated",
    "malformed",
    "version",
    "auth",
    "replay",
    "stranger",
)


class WireError(ValueError):
    """A frame that is dropped; ``reason`` is one of :data:`REASONS`."""

    def __init__(self, reason: str, detail: str = "") -> None:
        self.reason = reason
        super().__init__(f"{reason}: {detail}" if detail else reason)


# --------------------------------------------------------------------------- encoding


def _s(out: bytearray, s: str | None) -> None:
    if s is None:
        out.append(_NONE)
        return
    b = s.encode("utf-8")
    if len(b) > MAX_STRING:
        raise ValueError(f"string too long for the wire ({len(b)} > {MAX_STRING} bytes)")
    out.append(len(b))
    out += b


def _f(out: bytearray, x: float) -> None:
    x = float(x)
    if not math.isfinite(x) or abs(x) > MAX_ABS:
        raise ValueError(f"number out of range for the wire: {x}")
    out += _F64.pack(x)


def _value(out: bytearray, v: Any) -> None:
    if v is None:
        out.append(0)
    elif isinstance(v, bool):
        out += bytes((1, int(v)))
    elif isinstance(v, int):
        out.append(2)
        out += _I64.pack(v)
    elif isinstance(v, float):
        out.append(3)
        _f(out, v)
    elif isinstance(v, str):
        out.append(4)
        _s(out, v)
    elif (
        isinstance(v, (tuple, list))
        and len(v) <= 8
        and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v)
    ):
        out += bytes((5, len(v)))
        for x in v:
            _f(out, x)
    else:
        raise ValueError(f"cannot put a {type(v).__name__} on the wire")


def encode_body(msg: Any) -> tuple[int, bytes]:
    """``(kind, body)`` of a SyncMsg, a VarMsg or a JSON-ready ``(kind, dict)`` pair."""
    out = bytearray()
    if type(msg) is SyncMsg:
        for s in (msg.commitment, msg.instance, msg.sender, msg.sender_role, msg.state):
            _s(out, s)
        _s(out, msg.to)
        if len(msg.roles) > MAX_ROLES:
            raise ValueError("too many roles for the wire")
        out.append(len(msg.roles))
        for r in msg.roles:
            _s(out, r)
        out += _U32.pack(int(msg.seq))
        _f(out, msg.stamp)
        return KIND_SYNC, bytes(out)
    if type(msg) is VarMsg:
        _s(out, msg.sender)
        _s(out, msg.key)
        _value(out, msg.value)
        _f(out, msg.stamp)
        return KIND_VAR, bytes(out)
    kind, obj = msg
    if kind not in (KIND_OBS, KIND_CMD):
        raise ValueError(f"no wire kind {kind}")
    return kind, json.dumps(obj, separators=(",", ":"), allow_nan=False).encode()


class _Reader:
    __slots__ = ("b", "i")

    def __init__(self, b: bytes) -> None:
        self.b, self.i = b, 0

    def take(self, n: int) -> bytes:
        if self.i + n > len(self.b):
            raise WireError("truncated")
        out = self.b[self.i : self.i + n]
        self.i += n
        return out

    def u8(self) -> int:
        i = self.i
        if i >= len(self.b):
            raise WireError("truncated")
        self.i = i + 1
        return self.b[i]

    @overload
    def s(self, optional: Literal[False] = False) -> str: ...
    @overload
    def s(self, optional: bool) -> str | None: ...
    def s(self, optional: bool = False) -> str | None:
        """A string; ``None`` only when ``optional`` (else the none byte is too long)."""
        b, i = self.b, self.i
        if i >= len(b):
            raise WireError("truncated")
        n = b[i]
        if n == _NONE and optional:
            self.i = i + 1
            return None
        if n > MAX_STRING:
            raise WireError("malformed", "string length")
        j = i + 1 + n
        if j > len(b):
            raise WireError("truncated")
        self.i = j
        try:
            return b[i + 1 : j].decode("utf-8")
        except UnicodeDecodeError:
            raise WireError("malformed", "not UTF-8") from None

    def f(self) -> float:
        i = self.i
        if i + 8 > len(self.b):
            raise WireError("truncated")
        (x,) = _F64.unpack_from(self.b, i)
        self.i = i + 8
        if not math.isfinite(x) or abs(x) > MAX_ABS:
            raise WireError("malformed", "number out of range")
        return x

    def value(self) -> Any:
        tag = self.u8()
        if tag == 0:
            return None
        if tag == 1:
            b = self.u8()
            if b > 1:
                raise WireError("malformed", "boolean")
            return bool(b)
        if tag == 2:
            (v,) = _I64.unpack(self.take(8))
            return v
        if tag == 3:
            return self.f()
        if tag == 4:
            return self.s()
        if tag == 5:
            n = self.u8()
            if n > 8:
                raise WireError("malformed", "tuple length")
            return tuple(self.f() for _ in range(n))
        raise WireError("malformed", f"value tag {tag}")

    def done(self) -> None:
        if self.i != len(self.b):
            raise WireError("malformed", "trailing bytes")


def decode_body(kind: int, body: bytes) -> Any:
    """The message of a verified frame's body; :class:`WireError` when malformed."""
    r = _Reader(body)
    if kind == KIND_SYNC:
        s = r.s
        commitment, instance, sender, role, state = s(), s(), s(), s(), s()
        to = r.s(optional=True)
        n = r.u8()
        if n > MAX_ROLES:
            raise WireError("malformed", "role count")
        roles = tuple(r.s(optional=True) for _ in range(n))
        (seq,) = _U32.unpack(r.take(4))
        stamp = r.f()
        r.done()
        return SyncMsg(commitment, instance, sender, role, state, roles, to, seq, stamp)
    if kind == KIND_VAR:
        sender, key = r.s(), r.s()
        value = r.value()
        stamp = r.f()
        r.done()
        return VarMsg(sender, key, value, stamp)
    if kind in (KIND_OBS, KIND_CMD):
        try:
            obj = json.loads(body.decode("utf-8"), parse_constant=_no_constant)
        except (UnicodeDecodeError, ValueError, RecursionError):
            raise WireError("malformed", "not JSON") from None
        if not isinstance(obj, dict):
            raise WireError("malformed", "not a JSON object")
        return obj
    raise WireError("malformed", f"kind {kind}")


def _no_constant(name: str) -> Any:
    raise ValueError(f"{name} is not allowed")


# --------------------------------------------------------------------------- frames


def _tag(key: bytes, data: bytes) -> bytes:
    """HMAC-SHA256 of ``data`` under ``key``, cut to :data:`TAG_SIZE` (OpenSSL's one-shot
    HMAC: no Python-level hmac object per frame)."""
    return hmac.digest(key, data, "sha256")[:TAG_SIZE]


@dataclass
class Codec:
    """Frames for one sender of one team: ``key`` (bytes, from a file or the
    environment, never a scenario), ``boot`` (ms), and the frame counter."""

    team: str
    key: bytes
    boot: int
    counter: int = 0

    def _tag(self, data: bytes) -> bytes:
        return _tag(self.key, self.team.encode() + data)

    def encode(self, msg: Any) -> bytes:
        """One authenticated frame of ``msg`` (raises ValueError if it cannot be sent)."""
        kind, body = encode_body(msg)
        self.counter += 1
        data = _HEADER.pack(MAGIC, VERSION, kind, self.boot, self.counter) + body
        frame = data + self._tag(data)
        limit = MAX_FRAME if kind in (KIND_SYNC, KIND_VAR) else MAX_JSON_FRAME
        if len(frame) > limit:
            raise ValueError(f"message too large for the wire ({len(frame)} > {limit} bytes)")
        return frame


@dataclass
class _Seen:
    boot: int
    top: int
    mask: int  # bit i: counter top - i was seen


@dataclass
class Verifier:
    """Checks frames for a receiver of ``team``: size, version, tag, sender in
    ``members`` (for sync and var frames), replay; counts drops per reason."""

    team: str
    key: bytes
    members: frozenset[str]
    dropped: dict[str, int] = field(default_factory=lambda: dict.fromkeys(REASONS, 0))
    accepted: int = 0
    _seen: dict[tuple[str, int], _Seen] = field(default_factory=dict)

    def open(self, frame: bytes, origin: str) -> Any:
        """The message of ``frame`` sent by ``origin`` (the transport's sender name, which
        must match the message's own); :class:`WireError` (counted) otherwise."""
        try:
            msg = self._open(frame, origin)
        except WireError as exc:
            self.dropped[exc.reason] += 1
            raise
        self.accepted += 1
        return msg

    def _open(self, frame: bytes, origin: str) -> Any:
        n = len(frame)
        if n > MAX_JSON_FRAME:
            raise WireError("oversized")
        if n < HEADER_SIZE + TAG_SIZE:
            raise WireError("truncated")
        magic, version, kind, boot, counter = _HEADER.unpack_from(frame)
        if magic != MAGIC:
            raise WireError("malformed", "magic")
        if version != VERSION:
            raise WireError("version", f"version {version}, this robot speaks {VERSION}")
        if kind in (KIND_SYNC, KIND_VAR) and n > MAX_FRAME:
            raise WireError("oversized")
        data, tag = frame[:-TAG_SIZE], frame[-TAG_SIZE:]
        if not hmac.compare_digest(tag, _tag(self.key, self.team.encode() + data)):
            raise WireError("auth")
        if origin not in self.members and origin != "world":
            raise WireError("stranger", origin)
        self._replay(origin, kind, boot, counter)
        msg = decode_body(kind, frame[HEADER_SIZE:-TAG_SIZE])
        if kind in (KIND_SYNC, KIND_VAR) and msg.sender != origin:
            raise WireError("stranger", f"{msg.sender!r} sent as {origin!r}")
        return msg

    def _replay(self, origin: str, kind: int, boot: int, counter: int) -> None:
        """Accept each (origin, boot, counter) once; a boot older than the newest known
        one of that origin is a replay of a past life."""
        key = (origin, kind)
        s = self._seen.get(key)
        if s is None or boot > s.boot:
            self._seen[key] = _Seen(boot, counter, 1)
            return
        if boot < s.boot:
            raise WireError("replay", "an earlier boot")
        if counter > s.top:
            shift = counter - s.top
            s.mask = ((s.mask << shift) | 1) & ((1 << WINDOW) - 1) if shift < WINDOW else 1
            s.top = counter
            return
        back = s.top - counter
        if back >= WINDOW or s.mask >> back & 1:
            raise WireError("replay")
        s.mask |= 1 << back


def read_key(path: str | None, environ: dict[str, str]) -> bytes:
    """The team key: the file's bytes (stripped), else ``RELBEH_TEAM_KEY`` (hex or text).
    At least 16 bytes; never taken from a scenario file."""
    if path:
        with open(path, "rb") as fh:
            key = fh.read().strip()
    else:
        text = environ.get("RELBEH_TEAM_KEY", "")
        try:
            key = bytes.fromhex(text)
        except ValueError:
            key = text.encode()
    if len(key) < 16:
        raise ValueError(
            "the team key must be at least 16 bytes (--key-file PATH or RELBEH_TEAM_KEY)"
        )
    return key
