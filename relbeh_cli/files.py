"""Compiling the files named on a command line and reporting what was found."""

from __future__ import annotations

import sys

from relbeh_cli.common import EXIT_OK, EXIT_PROBLEMS, EXIT_USAGE, OutputFormat, emit_json
from relbeh_dsl.compiler import CompileResult, SourceError, compile_file
from relbeh_dsl.diagnostics import Diagnostic, Severity, error, render_text

TYPE_CHECKING = False  # typing is not imported at run time: it costs a cold start
if TYPE_CHECKING:
    from typing import Any


class FileOutcome:
    """One path of the command line: its compile result, or (None and) why it could
    not be read."""

    __slots__ = ("io_error", "path", "result")

    def __init__(
        self, path: str, result: CompileResult | None, io_error: Diagnostic | None = None
    ) -> None:
        self.path = path
        self.result = result
        self.io_error = io_error


#: help text of the ``--imports-anywhere`` option of every command that compiles
IMPORTS_ANYWHERE_HELP = (
    "allow imports from outside the project tree (the nearest directory above the "
    "file holding .git, pyproject.toml or relbeh.toml)"
)


def compile_paths(
    paths: list[str], imports_anywhere: bool = False, to_ir: bool = True
) -> list[FileOutcome]:
    """Compile each path; an unreadable one becomes an RB000 outcome (exit 2).

    ``to_ir=False`` only checks (no pydantic IR is built: ``relbeh validate``)."""
    out = []
    for p in paths:
        try:
            result = compile_file(p, imports_anywhere=imports_anywhere, pause_gc=True, to_ir=to_ir)
            out.append(FileOutcome(p, result))
        except SourceError as exc:
            out.append(FileOutcome(p, None, error("RB000", str(exc).split(": ", 1)[-1], p)))
    return out


def all_diagnostics(outcomes: list[FileOutcome]) -> list[Diagnostic]:
    diags: list[Diagnostic] = []
    for o in outcomes:
        if o.io_error is not None:
            diags.append(o.io_error)
        elif o.result is not None:
            diags.extend(o.result.diagnostics)
    return diags


def exit_code(outcomes: list[FileOutcome], strict: bool = False) -> int:
    if any(o.io_error is not None for o in outcomes):
        return EXIT_USAGE
    bad = {Severity.ERROR, Severity.WARNING} if strict else {Severity.ERROR}
    if any(d.severity in bad for d in all_diagnostics(outcomes)):
        return EXIT_PROBLEMS
    return EXIT_OK


def print_diagnostics(outcomes: list[FileOutcome]) -> None:
    """Text diagnostics on stderr, each with its source line and carets."""
    sources: dict[str, str] = {}
    for o in outcomes:
        if o.result is not None:
            sources.update(o.result.sources)
    for d in all_diagnostics(outcomes):
        sys.stderr.write(render_text(d, sources.get(d.file)) + "\n")


def summary_counts(outcomes: list[FileOutcome]) -> tuple[int, int]:
    diags = all_diagnostics(outcomes)
    errors = sum(1 for d in diags if d.severity is Severity.ERROR)
    warnings = sum(1 for d in diags if d.severity is Severity.WARNING)
    return errors, warnings


def report(outcomes: list[FileOutcome], fmt: OutputFormat, strict: bool, **extra: Any) -> int:
    code = exit_code(outcomes, strict)
    errors, warnings = summary_counts(outcomes)
    if fmt is OutputFormat.json:
        emit_json(
            {
                "ok": code == EXIT_OK,
                "files": [
                    {
                        "file": o.path,
                        "readable": o.io_error is None,
                        "ok": o.result is not None and o.result.ok,
                        "commitments": [c.name for c in o.result.checked.commitments]
                        if o.result is not None and o.result.checked is not None
                        else [],
                    }
                    for o in outcomes
                ],
                "errors": errors,
                "warnings": warnings,
                "diagnostics": [d.to_json() for d in all_diagnostics(outcomes)],
                **extra,
            }
        )
    else:
        print_diagnostics(outcomes)
    return code
