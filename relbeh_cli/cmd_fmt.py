"""``relbeh fmt FILE... [--check]``: canonical formatting, comments kept.

A file is rewritten through :class:`relbeh_cli.common.AtomicFile`: a symlink is followed
(the file it names is rewritten, the link stays a link) and the file keeps its permission
bits. A file with several hard links is refused (exit 2, the file untouched): replacing
it atomically would cut it off from its other names, and rewriting it in place is not
atomic. Line ends become ``\n``.

Importing this module costs nothing beyond the standard library: typer is imported by
:func:`register` only, so that a plain ``relbeh fmt`` runs :func:`run` without it
(:mod:`relbeh_cli.plain`).
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import TYPE_CHECKING

from relbeh_cli.common import (
    EXIT_OK,
    EXIT_PROBLEMS,
    EXIT_USAGE,
    OutputFormat,
    emit_json,
    output_problem,
    write_atomic,
)
from relbeh_cli.plain import PlainSpec

if TYPE_CHECKING:
    import typer

#: The command line of :func:`register`'s ``fmt`` as the typer-free path takes it.
PLAIN = PlainSpec(
    arguments="files",
    flags={"--check": "check"},
    choices={"--output-format": ("output_format", OutputFormat)},
)


def run(
    files: list[str], check: bool = False, output_format: OutputFormat = OutputFormat.text
) -> int:
    """Rewrite ``files`` in the canonical layout, or with ``check`` only say which would
    change; the exit status (0, 1 or 2)."""
    from relbeh_dsl.build import build
    from relbeh_dsl.compiler import SourceError, read_source
    from relbeh_dsl.diagnostics import error, render_text
    from relbeh_dsl.fmt import format_file
    from relbeh_dsl.parse import comments, decode, parse

    changed, diags, unreadable = [], [], False
    sources: dict[str, str] = {}
    for f in files:
        try:
            data = read_source(f)
        except SourceError as exc:
            diags.append(error("RB000", str(exc).split(": ", 1)[-1], f))
            unreadable = True
            continue
        text, d = decode(data, f)
        if text is None:
            diags += d
            continue
        sources[f] = text
        tree, d = parse(text, f)
        if tree is None:
            diags += d
            continue
        syn, d = build(tree, f, comments(text))
        if d:
            diags += d
            continue
        new = format_file(syn, text)
        if new.encode("utf-8") == data:  # CRLF, CR-only line ends or a BOM count as changes
            continue
        if not check:
            problem = output_problem(f)
            if problem is not None:  # e.g. a file with other hard links
                diags.append(error("RB000", problem.split(": ", 1)[-1], f))
                unreadable = True
                continue
            try:
                write_atomic(Path(f), new)
            except OSError as exc:
                diags.append(error("RB000", f"cannot write: {exc.strerror or exc}", f))
                unreadable = True
                continue
        changed.append(f)
    code = EXIT_USAGE if unreadable else EXIT_PROBLEMS if diags or (check and changed) else EXIT_OK
    if output_format is OutputFormat.json:
        emit_json(
            {
                "ok": code == EXIT_OK,
                "check": check,
                "changed": changed,
                "diagnostics": [d.to_json() for d in diags],
            }
        )
    else:
        for diag in diags:
            sys.stderr.write(render_text(diag, sources.get(diag.file)) + "\n")
        verb = "would reformat" if check else "reformatted"
        for f in changed:
            sys.stdout.write(f"{verb} {f}\n")
        if not changed and not diags:
            sys.stdout.write(f"{len(files)} file(s) already formatted\n")
    return code


def register(app: typer.Typer) -> None:
    import typer

    @app.command()
    def fmt(
        files: list[str] = typer.Argument(..., help=".rb files to format in place"),
        check: bool = typer.Option(
            False, "--check", help="change nothing; exit 1 if a file is not formatted"
        ),
        output_format: OutputFormat = typer.Option(
            OutputFormat.text, "--output-format", help="text or json"
        ),
    ) -> None:
        """Rewrite .rb files in the canonical layout (idempotent; comments are kept)."""
        raise typer.Exit(run(files, check, output_format))
