"""Read a relbeh MCAP log back: its header and its tick records, as a JSON Lines trace
holds them (so a log converts to the very trace it was written from)."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from relbeh_cli.mcaplog import schemas as S
from runtime.trace import TRACE_FORMAT, TRACE_VERSION, TraceError

MAGIC = b"\x89MCAP0\r\n"


def is_mcap(path: str | Path) -> bool:
    """Whether the file at ``path`` starts with the MCAP magic bytes."""
    with open(path, "rb") as fh:
        return fh.read(len(MAGIC)) == MAGIC


def read_mcap(path: str | Path) -> tuple[dict[str, Any], Iterator[dict[str, Any]]]:
    """The trace header and a lazy iterator over the tick records of a relbeh MCAP log.

    Raises :class:`runtime.trace.TraceError` for a file that is not one (another profile,
    another major version, a corrupt file), naming the file."""
    from mcap.exceptions import McapError
    from mcap.reader import make_reader

    fh = open(path, "rb")  # noqa: SIM115 - closed by the iterator
    try:
        reader = make_reader(fh)
        info = next((m.metadata for m in reader.iter_metadata() if m.name == "relbeh"), None)
    except (McapError, ValueError, EOFError, KeyError, OSError) as exc:
        fh.close()
        raise TraceError(f"{path}: not a readable MCAP file ({exc})") from None
    if info is None or info.get("format") != S.LOG_FORMAT:
        fh.close()
        raise TraceError(f"{path}: not a relbeh MCAP log (no 'relbeh' metadata record)")
    major = str(info.get("version", "")).split(".")[0]
    if major != S.LOG_VERSION.split(".")[0]:
        fh.close()
        raise TraceError(
            f"{path}: relbeh MCAP log version {info.get('version')!r}, expected {S.LOG_VERSION}"
        )
    try:
        meta = json.loads(info.get("meta", "{}"))
        robots = json.loads(info.get("robots", "[]"))
    except json.JSONDecodeError as exc:
        fh.close()
        raise TraceError(f"{path}: bad 'relbeh' metadata ({exc.msg})") from None
    if not isinstance(meta, dict) or not (
        isinstance(robots, list) and all(isinstance(r, str) for r in robots)
    ):
        fh.close()
        raise TraceError(f"{path}: bad 'relbeh' metadata (meta or robots)")
    header = {"trace": TRACE_FORMAT, "version": TRACE_VERSION, "meta": meta}

    def records() -> Iterator[dict[str, Any]]:
        with fh:
            try:
                yield from _ticks(path, reader, robots)
            except (McapError, ValueError, EOFError, KeyError, OSError) as exc:
                if isinstance(exc, TraceError):
                    raise
                raise TraceError(f"{path}: corrupt MCAP log ({exc})") from None

    return header, records()


#: a robot's radio in a tick without a radio message (the writer skips quiet ticks)
_QUIET = {"sent": 0, "lost": 0, "delivered": 0}
_ROBOT_KEYS = ("commitment", "instance", "role", "state", "primitive", "status", "events")


def _ticks(path: Any, reader: Any, robots: list[str]) -> Iterator[dict[str, Any]]:
    """Tick records from the ``/ticks``, state and radio channels: a robot's state holds
    from its message to the next (its events and ends only in the message's tick)."""
    topics = [S.topic(S.TICKS), S.topic(S.RADIO)] + [S.topic(S.STATE, r) for r in robots]
    state: dict[str, dict[str, Any]] = {}
    parts: dict[tuple[str, str | None], dict[str, Any]] = {}
    t_now: float | None = None
    for _schema, channel, message in reader.iter_messages(topics=topics, log_time_order=True):
        kind, rid = channel.metadata.get("kind"), channel.metadata.get("robot")
        msg = json.loads(message.data)
        if not isinstance(msg, dict) or not isinstance(msg.get("t"), (int, float)):
            raise TraceError(f"{path}: a {kind} message of {rid!r} without a time")
        if t_now is not None and msg["t"] != t_now:
            if (S.TICKS, None) in parts:
                yield _record(path, t_now, parts, state, robots)
            parts = {}
        t_now = msg["t"]
        parts[(kind, rid)] = msg
    if t_now is not None and (S.TICKS, None) in parts:
        yield _record(path, t_now, parts, state, robots)


def _record(
    path: Any,
    t: float,
    parts: dict[tuple[str, str | None], dict[str, Any]],
    state: dict[str, dict[str, Any]],
    robots: list[str],
) -> dict[str, Any]:
    out = []
    radios = {r.get("id"): r for r in parts.get((S.RADIO, None), {}).get("robots", ())}
    present = parts[(S.TICKS, None)].get("robots")  # absent: every robot ran the tick
    if present is not None and not (
        isinstance(present, list) and all(isinstance(r, str) and r in robots for r in present)
    ):
        raise TraceError(f"{path}: tick t = {t} names robots that are not in the log")
    for rid in robots if present is None else present:
        now = parts.get((S.STATE, rid))
        if now is not None:
            state[rid] = now
        held = state.get(rid)
        if held is None:
            raise TraceError(f"{path}: tick t = {t} comes before any state of {rid!r}")
        radio = radios.get(rid, _QUIET)
        r: dict[str, Any] = {"id": rid, **{k: held[k] for k in _ROBOT_KEYS}}
        if now is None:
            r["events"] = []
        r.update(sent=radio["sent"], lost=radio["lost"], delivered=radio["delivered"])
        if now is not None and now.get("ended"):
            r["ended"] = now["ended"]
        if held.get("up", True) is False:
            r["up"] = False
        out.append(r)
    return {"t": t, "robots": out}


def open_trace(path: str | Path) -> tuple[dict[str, Any], Iterator[dict[str, Any]]]:
    """The header and tick records of a trace file, MCAP or JSON Lines (by its magic)."""
    from runtime.trace import read_trace

    return read_mcap(path) if is_mcap(path) else read_trace(path)
