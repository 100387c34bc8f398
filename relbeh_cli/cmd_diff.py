"""``relbeh diff A B``: the first tick where two traces diverge, and what differs.

For comparing a run before and after a change: give two traces written by ``relbeh run
--trace`` (JSON Lines) or ``--mcap``. Exit 0 when the tick records agree (header meta
such as the seed may differ; it is reported), 1 when they diverge, 2 when a file cannot
be read or is not a trace.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Annotated, Any

import typer

from relbeh_cli.common import EXIT_OK, EXIT_PROBLEMS, OutputFormat, emit_json, usage_error


def shown(value: Any, width: int = 60) -> str:
    """A value as one short line of text (strings that are printable as they are)."""
    text = value if isinstance(value, str) and value.isprintable() else json.dumps(value)
    return text if len(text) <= width else text[: width - 3] + "..."


def diff_text(result: Any) -> str:
    """The text report of a :class:`runtime.trace_diff.TraceDiff`."""
    out = []
    ends = result.t_end

    def span(n: int, t: float | None) -> str:
        return f"{n} ticks" + ("" if t is None else f" to t = {t:.2f} s")

    if result.same:
        out.append(f"traces agree: {span(result.ticks_a, ends[0])}")
    else:
        head = f"traces differ at tick {result.tick}"
        if result.t is not None:
            head += f" (t = {result.t:.2f} s)"
        if result.last_same is not None:
            head += f"; the same up to tick {result.last_same[0]} (t = {result.last_same[1]:.2f} s)"
        out.append(head)
        for d in result.differences:
            if d.field == "ended":
                gone = "A" if d.a else "B"
                out.append(f"  {gone} ends here; the other goes on")
                continue
            who = "tick" if d.robot is None else shown(d.robot, 16)
            out.append(f"  {who:<16} {d.field:<10} A: {shown(d.a)}   B: {shown(d.b)}")
        out.append(f"A: {span(result.ticks_a, ends[0])}; B: {span(result.ticks_b, ends[1])}")
    for d in result.meta:
        out.append(f"meta {shown(d.field, 30)} differs: A {shown(d.a)}, B {shown(d.b)}")
    return "\n".join(out)


def diff(
    a: Annotated[Path, typer.Argument(help="The first trace (before).", show_default=False)],
    b: Annotated[Path, typer.Argument(help="The second trace (after).", show_default=False)],
    ignore: Annotated[
        list[str] | None,
        typer.Option("--ignore", help="A robot field not to compare, e.g. events (repeatable)."),
    ] = None,
    output_format: Annotated[
        OutputFormat, typer.Option("--output-format", help="text or json.")
    ] = OutputFormat.text,
) -> None:
    """Compare two traces: the first tick where they diverge and what differs there.

    Exit 0 when they agree, 1 when they differ, 2 when a file is not a readable trace.
    """
    raise typer.Exit(_diff(a, b, tuple(ignore or ()), output_format))


def _diff(a: Path, b: Path, ignore: tuple[str, ...], fmt: OutputFormat) -> int:
    from relbeh_cli.mcaplog.reader import open_trace
    from runtime.trace import TraceError
    from runtime.trace_diff import ROBOT_FIELDS, diff_traces

    unknown = [f for f in ignore if f not in (*ROBOT_FIELDS, "t")]
    if unknown:
        return usage_error(
            f"--ignore: no field {', '.join(map(repr, unknown))} "
            f"(fields: t, {', '.join(ROBOT_FIELDS)})",
            fmt,
        )
    try:
        ha, ra = open_trace(a)
        hb, rb = open_trace(b)
        result = diff_traces(ha.get("meta", {}), ra, hb.get("meta", {}), rb, ignore)
    except TraceError as exc:
        return usage_error(str(exc), fmt)
    except OSError as exc:
        return usage_error(f"cannot read a trace: {exc}", fmt)
    if fmt is OutputFormat.json:
        emit_json({"ok": result.same, **result.to_json()})
    else:
        sys.stdout.write(diff_text(result) + "\n")
    return EXIT_OK if result.same else EXIT_PROBLEMS


def register(app: typer.Typer) -> None:
    app.command("diff")(diff)
