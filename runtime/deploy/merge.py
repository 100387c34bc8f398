"""One team trace from the robot processes' traces: :func:`merge_traces`.

Each robot process writes the records of its own ticks (``t = k * period`` on the
team's tick grid); the merged trace has one record per tick with the row of every
robot that ran it, in the scenario's robot order. A robot that died has no rows after
its last tick; a robot that skipped a tick (late) has none for that tick. The format is
the ordinary trace (runtime/trace.py, version 1); the header's meta says where it came
from (``transport``, ``robots``, ``merged_from``).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from runtime.commitment import Ended
from runtime.trace import RobotTick, TickRecord, TraceError, TraceWriter, read_trace


def _row(d: dict[str, Any]) -> RobotTick:
    ended = tuple(Ended(**e) for e in d.get("ended", ()))
    return RobotTick(
        d["id"],
        d.get("commitment"),
        d.get("instance"),
        d.get("role"),
        d.get("state"),
        d.get("primitive"),
        d.get("status", "invalid"),
        tuple(d.get("events", ())),
        int(d.get("sent", 0)),
        int(d.get("lost", 0)),
        int(d.get("delivered", 0)),
        ended,
        bool(d.get("up", True)),
    )


def read_rows(path: Path, period: float) -> dict[int, RobotTick]:
    """A robot trace's rows by tick index; a torn last line (a killed process) is
    skipped."""
    out: dict[int, RobotTick] = {}
    _header, records = read_trace(path)
    try:
        for rec in records:
            k = round(float(rec["t"]) / period)
            for d in rec["robots"]:
                out[k] = _row(d)
    except (ValueError, KeyError, TypeError):
        pass  # the line a kill -9 cut short
    return out


def merge_traces(
    paths: Sequence[Path], robots: Sequence[str], period: float, out: Path, meta: dict[str, Any]
) -> list[TickRecord]:
    """Write the merged trace of ``paths`` to ``out``; returns its records."""
    rows: dict[str, dict[int, RobotTick]] = {}
    for p in paths:
        try:
            got = read_rows(p, period)
        except (OSError, TraceError):
            continue
        for _k, row in got.items():
            rows.setdefault(row.id, {})
        for k, row in got.items():
            rows[row.id][k] = row
    ticks = sorted({k for r in rows.values() for k in r})
    records = [
        TickRecord(round(k * period, 9), tuple(rows[r][k] for r in robots if k in rows.get(r, {})))
        for k in ticks
    ]
    with TraceWriter.open(out, {**meta, "merged_from": [p.name for p in paths]}) as w:
        for rec in records:
            w.write(rec)
    return records
