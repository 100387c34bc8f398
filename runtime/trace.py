"""Tick records and the streamed, versioned JSON Lines trace.

Every decision tick of a :class:`runtime.engine.Simulation` yields one
:class:`TickRecord`; :class:`TraceWriter` writes it as one JSON line, right away, so
memory stays flat however long the run. The first line is a header naming the format
and its version. Nothing in a record depends on wall-clock time or object identity, so
the same seed gives the same bytes.

Line format (version 1)::

    {"trace":"relbeh","version":1,"meta":{...}}
    {"t":0.3,"robots":[{"id":"r1","commitment":"pass","instance":"r1#1","role":"kicker",
      "state":"preparing","primitive":"aimAndPass","status":"running",
      "events":["follow:accept","switch:pass.switch.0"],"sent":1,"lost":0,"delivered":1}]}

Events: ``request``/``request:<robot>``, ``accept``, ``partner:<role>=<robot>``,
``commit``, ``follow:<state>``, ``resend``, ``switch:<rule id>``, ``keepalive``,
``conflict:<rule id>,<rule id>...``, ``tiebreak:<state>``, ``end:<reason>:<outcome>``,
``down`` (robot crashed this tick). Ends also appear as objects under ``"ended"``.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any, NamedTuple

from runtime.commitment import Ended

TRACE_FORMAT = "relbeh"
TRACE_VERSION = 1


class RobotTick(NamedTuple):
    """One robot's part of a tick record."""

    id: str
    commitment: str | None
    instance: str | None
    role: str | None
    state: str | None
    primitive: str | None
    status: str
    events: tuple[str, ...]
    sent: int
    lost: int
    delivered: int
    ended: tuple[Ended, ...] = ()
    up: bool = True

    def to_json(self) -> dict[str, Any]:
        d: dict[str, Any] = {
            "id": self.id,
            "commitment": self.commitment,
            "instance": self.instance,
            "role": self.role,
            "state": self.state,
            "primitive": self.primitive,
            "status": self.status,
            "events": list(self.events),
            "sent": self.sent,
            "lost": self.lost,
            "delivered": self.delivered,
        }
        if self.ended:
            d["ended"] = [e._asdict() for e in self.ended]
        if not self.up:
            d["up"] = False
        return d


@dataclass(frozen=True, slots=True)
class TickRecord:
    """What happened in one decision tick at time ``t`` (before the world advanced)."""

    t: float
    robots: tuple[RobotTick, ...]

    def robot(self, robot_id: str) -> RobotTick:
        for r in self.robots:
            if r.id == robot_id:
                return r
        raise KeyError(robot_id)

    def to_json(self) -> dict[str, Any]:
        return {"t": self.t, "robots": [r.to_json() for r in self.robots]}


_DUMPS = json.JSONEncoder(separators=(",", ":"), ensure_ascii=False, allow_nan=True).encode


class TraceWriter:
    """Streams tick records as JSON Lines to an open text stream.

    Use :meth:`open` to write a file atomically (a temporary file renamed into place on
    :meth:`close`, so readers never see a torn trace). Callable, so it can be passed as
    the ``sink`` of :meth:`runtime.engine.Simulation.run`.
    """

    def __init__(self, stream: IO[str], meta: dict[str, Any] | None = None) -> None:
        self._stream = stream
        self._final: tuple[str, str] | None = None
        self.records = 0
        stream.write(_DUMPS({"trace": TRACE_FORMAT, "version": TRACE_VERSION, "meta": meta or {}}))
        stream.write("\n")

    @classmethod
    def open(cls, path: str | Path, meta: dict[str, Any] | None = None) -> TraceWriter:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
        stream = os.fdopen(fd, "w", encoding="utf-8", newline="\n")
        w = cls(stream, meta)
        w._final = (tmp, str(path))
        return w

    def write(self, record: TickRecord) -> None:
        self.write_json(record.to_json())

    def write_json(self, record: dict[str, Any]) -> None:
        """One tick record in its JSON form (as :func:`read_trace` gives it back)."""
        self._stream.write(_DUMPS(record))
        self._stream.write("\n")
        self.records += 1

    __call__ = write

    def close(self) -> None:
        if self._final is None:
            self._stream.flush()
            return
        tmp, final = self._final
        self._final = None
        self._stream.close()
        os.replace(tmp, final)

    def abort(self) -> None:
        """Drop a file trace being written (nothing replaces the target)."""
        if self._final is not None:
            tmp, _ = self._final
            self._final = None
            self._stream.close()
            Path(tmp).unlink(missing_ok=True)

    def __enter__(self) -> TraceWriter:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()


class TraceError(ValueError):
    """A file is not a relbeh trace of a version this code reads."""


def read_trace(path: str | Path) -> tuple[dict[str, Any], Iterator[dict[str, Any]]]:
    """The header of a trace file and a lazy iterator over its tick records (dicts).

    Raises :class:`TraceError` (naming the file and line) for a file that is not a trace,
    and the iterator raises it for a line that is not a tick record."""
    fh = open(path, encoding="utf-8")  # noqa: SIM115 - closed by the iterator
    try:
        first = fh.readline(_MAX_LINE)
        header = json.loads(first)
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        fh.close()
        raise TraceError(f"{path}: not a JSON Lines trace ({exc})") from None
    if not isinstance(header, dict) or header.get("trace") != TRACE_FORMAT:
        fh.close()
        raise TraceError(f"{path}: missing relbeh trace header")
    if header.get("version") != TRACE_VERSION:
        fh.close()
        raise TraceError(
            f"{path}: trace version {header.get('version')!r}, expected {TRACE_VERSION}"
        )
    if not isinstance(header.get("meta", {}), dict):
        fh.close()
        raise TraceError(f"{path}:1: the header's meta is not an object")

    def records() -> Iterator[dict[str, Any]]:
        with fh:
            lineno = 1
            while True:
                try:
                    line = fh.readline(_MAX_LINE)
                except UnicodeDecodeError:
                    raise TraceError(f"{path}:{lineno + 1}: not UTF-8 text") from None
                if not line:
                    return
                lineno += 1
                if not line.strip():
                    continue
                if not line.endswith("\n") and len(line) >= _MAX_LINE:
                    raise TraceError(f"{path}:{lineno}: line longer than {_MAX_LINE} characters")
                try:
                    rec = json.loads(line)
                except json.JSONDecodeError as exc:
                    raise TraceError(f"{path}:{lineno}: not JSON ({exc.msg})") from None
                problem = _record_problem(rec)
                if problem:
                    raise TraceError(f"{path}:{lineno}: not a tick record: {problem}")
                yield rec

    return header, records()


#: the longest line a trace reader accepts (a tick of many robots is a few kB)
_MAX_LINE = 1 << 22


def _record_problem(rec: Any) -> str | None:
    if not isinstance(rec, dict):
        return "not an object"
    t = rec.get("t")
    if isinstance(t, bool) or not isinstance(t, (int, float)) or t != t:
        return "'t' is not a number"
    robots = rec.get("robots")
    if not isinstance(robots, list):
        return "'robots' is not a list"
    for r in robots:
        if not isinstance(r, dict) or not isinstance(r.get("id"), str):
            return "a robot without a string 'id'"
    return None
