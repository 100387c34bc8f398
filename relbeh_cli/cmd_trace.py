"""``relbeh trace convert IN OUT``: a trace from JSON Lines to MCAP or back.

The input's format is read from its first bytes; the output's is ``--to`` or, by
default, OUT's suffix (``.mcap`` for MCAP, anything else JSON Lines). MCAP to JSON Lines
gives back the very trace the log was written from; JSON Lines to MCAP gives the state,
radio and tick channels (a trace holds no blackboards nor field, so no scene). Exit 0
when written, 2 when the input is not a trace or a file cannot be read or written.
"""

from __future__ import annotations

import sys
from enum import Enum
from pathlib import Path
from typing import Annotated

import typer

from relbeh_cli.common import (
    EXIT_OK,
    AtomicFile,
    OutputFormat,
    emit_json,
    output_problem,
    usage_error,
)


class TraceFormat(str, Enum):
    jsonl = "jsonl"
    mcap = "mcap"


def convert(
    source: Annotated[
        Path, typer.Argument(help="A trace (JSON Lines or MCAP).", show_default=False)
    ],
    target: Annotated[Path, typer.Argument(help="The file to write.", show_default=False)],
    to: Annotated[
        TraceFormat | None,
        typer.Option("--to", help="jsonl or mcap (default: by TARGET's suffix)."),
    ] = None,
    output_format: Annotated[
        OutputFormat, typer.Option("--output-format", help="text or json.")
    ] = OutputFormat.text,
) -> None:
    """Convert a trace between JSON Lines and MCAP (exit 0 written, 2 bad input)."""
    fmt = to or (TraceFormat.mcap if target.suffix.lower() == ".mcap" else TraceFormat.jsonl)
    raise typer.Exit(_convert(source, target, fmt, output_format))


def _convert(source: Path, target: Path, to: TraceFormat, fmt: OutputFormat) -> int:
    from relbeh_cli.mcaplog.reader import open_trace
    from runtime.trace import TraceError

    problem = output_problem(target, [source])
    if problem is not None:
        return usage_error(problem, fmt)
    try:
        header, records = open_trace(source)
        meta = header.get("meta", {})
        out = None
        n = 0
        try:
            for rec in records:
                if out is None:
                    out = _open(target, to, meta, [r["id"] for r in rec["robots"]])
                out.write(rec)
                n += 1
            if out is None:  # a trace without ticks
                out = _open(target, to, meta, [])
            out.commit()
            out = None
        finally:
            if out is not None:
                out.abort()
    except TraceError as exc:
        return usage_error(str(exc), fmt)
    except OSError as exc:
        return usage_error(f"cannot convert {source}: {exc}", fmt)
    if fmt is OutputFormat.json:
        emit_json(
            {"ok": True, "source": str(source), "target": str(target), "to": to.value, "ticks": n}
        )
    else:
        sys.stdout.write(f"wrote {to.value}: {target} ({n} ticks)\n")
    return EXIT_OK


class _JsonLines:
    """A JSON Lines trace written atomically from tick records in their JSON form."""

    def __init__(self, target: Path, meta: dict) -> None:
        from runtime.trace import TraceWriter

        self._out = AtomicFile(target)
        self.write = TraceWriter(self._out.stream, meta).write_json
        self.commit, self.abort = self._out.commit, self._out.abort


def _open(target: Path, to: TraceFormat, meta: dict, robots: list[str]):
    from relbeh_cli.mcaplog.writer import McapLog

    if to is TraceFormat.mcap:
        return McapLog.open(target, meta, robots)
    return _JsonLines(target, meta)


def register(app: typer.Typer) -> None:
    trace = typer.Typer(help="Work with trace files (JSON Lines and MCAP).", no_args_is_help=True)
    trace.command("convert")(convert)
    app.add_typer(trace, name="trace")
