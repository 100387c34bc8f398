"""``relbeh compile FILE --format json|dot|mermaid|promela [-o OUT]``.

Promela takes the options of ``relbeh check`` (``--loss``, ``--dup``, ``--reorder``,
``--crash``, ``--tick``) so the exported model is the one the checker explores with
the same options, for any number of roles.

Importing this module costs nothing beyond the standard library: typer is imported by
:func:`register` only, so that a plain ``relbeh compile FILE`` runs :func:`run` without
it (:mod:`relbeh_cli.plain`).
"""

from __future__ import annotations

import sys
from enum import Enum
from pathlib import Path

from relbeh_cli.common import (
    EXIT_OK,
    EXIT_PROBLEMS,
    OutputFormat,
    output_problem,
    usage_error,
    write_atomic,
)
from relbeh_cli.plain import PlainSpec, plain_float, plain_int, plain_text

TYPE_CHECKING = False  # typing is not imported at run time: it costs a cold start
if TYPE_CHECKING:
    import typer


class ExportFormat(str, Enum):
    json = "json"
    dot = "dot"
    mermaid = "mermaid"
    promela = "promela"


#: The command line of :func:`register`'s ``compile`` as the typer-free path takes it
#: (long option names only: ``-f``, ``-o``, ``-c`` go through typer).
PLAIN = PlainSpec(
    arguments="file",
    single=plain_text,
    flags={
        "--dup": "dup",
        "--reorder": "reorder",
        "--crash": "crash",
        "--imports-anywhere": "imports_anywhere",
    },
    choices={
        "--format": ("format", ExportFormat),
        "--output-format": ("output_format", OutputFormat),
    },
    values={
        "--output": ("output", plain_text),
        "--commitment": ("commitment", plain_text),
        "--loss": ("loss", plain_int),
        "--tick": ("tick", plain_float),
    },
)


def register(app: typer.Typer) -> None:
    import typer

    from relbeh_cli.files import IMPORTS_ANYWHERE_HELP

    @app.command("compile")
    def compile_(
        file: str = typer.Argument(..., help="the .rb file"),
        format: ExportFormat = typer.Option(
            ExportFormat.json, "--format", "-f", help="json, dot, mermaid or promela"
        ),
        output: str | None = typer.Option(
            None, "--output", "-o", help="write here (atomically) instead of stdout"
        ),
        commitment: str | None = typer.Option(
            None, "--commitment", "-c", help="only this commitment"
        ),
        loss: int = typer.Option(1, "--loss", help="promela: the loss budget L"),
        dup: bool = typer.Option(False, "--dup", help="promela: messages may be duplicated"),
        reorder: bool = typer.Option(
            False, "--reorder", help="promela: messages may arrive late / out of order"
        ),
        crash: bool = typer.Option(False, "--crash", help="promela: one robot may crash"),
        tick: float = typer.Option(0.1, "--tick", help="promela: decision period in seconds"),
        output_format: OutputFormat = typer.Option(
            OutputFormat.text, "--output-format", help="diagnostics: text or json"
        ),
        imports_anywhere: bool = typer.Option(
            False, "--imports-anywhere", help=IMPORTS_ANYWHERE_HELP
        ),
    ) -> None:
        """Compile a .rb file to its IR (JSON) or a drawing of each commitment (DOT, Mermaid)."""
        raise typer.Exit(
            run(
                file,
                format,
                output,
                commitment,
                loss,
                dup,
                reorder,
                crash,
                tick,
                output_format,
                imports_anywhere,
            )
        )


def run(
    file: str,
    format: ExportFormat = ExportFormat.json,
    output: str | None = None,
    commitment: str | None = None,
    loss: int = 1,
    dup: bool = False,
    reorder: bool = False,
    crash: bool = False,
    tick: float = 0.1,
    output_format: OutputFormat = OutputFormat.text,
    imports_anywhere: bool = False,
) -> int:
    """Compile ``file`` and write its IR or drawings; the exit status (0, 1 or 2)."""
    from relbeh_cli.files import compile_paths, report

    if format is ExportFormat.promela:
        if loss < 0:
            return usage_error("--loss must be >= 0", output_format)
        if not tick > 0:
            return usage_error("--tick must be > 0", output_format)
    outcomes = compile_paths([file], imports_anywhere)
    outcome = outcomes[0]
    if outcome.result is None or not outcome.result.ok:
        return report(outcomes, output_format, strict=False)
    module = outcome.result.module
    assert module is not None
    warnings = [d.to_json() for d in outcome.result.diagnostics]
    if outcome.result.diagnostics and (output_format is OutputFormat.text or not output):
        # warnings only (errors stopped above); stdout holds the result, so they go
        # to stderr, as text or as one JSON document
        from relbeh_cli.files import print_diagnostics

        if output_format is OutputFormat.text:
            print_diagnostics(outcomes)
        else:
            import json

            sys.stderr.write(json.dumps({"diagnostics": warnings}, indent=2) + "\n")
    commitments = module.commitments
    if commitment is not None:
        commitments = tuple(c for c in commitments if c.name == commitment)
        if not commitments:
            names = ", ".join(c.name for c in module.commitments) or "none"
            return usage_error(
                f"no commitment '{commitment}' in {file} (it has: {names})", output_format
            )
    try:
        text = _export(module, commitments, format, (loss, dup, reorder, crash, tick))
    except _CannotExport as exc:
        return usage_error(f"cannot export {file}: {exc}", output_format)
    if text is None:
        return usage_error(f"{file} defines no commitment to draw", output_format)
    if output:
        problem = output_problem(output, outcome.result.sources)
        if problem is not None:
            return usage_error(problem, output_format)
        try:
            write_atomic(Path(output), text)
        except OSError as exc:
            return usage_error(f"cannot write {output}: {exc.strerror or exc}", output_format)
    else:
        sys.stdout.write(text)
    if output_format is OutputFormat.json and output:
        from relbeh_cli.common import emit_json

        emit_json({"ok": True, "output": output, "format": format.value, "diagnostics": warnings})
    return EXIT_OK if outcome.result.ok else EXIT_PROBLEMS


class _CannotExport(Exception):
    """The commitment is outside what the Promela model covers (the verifier's
    ``ModelError``, which only the Promela export imports)."""


def _export(module, commitments, format: ExportFormat, options) -> str | None:
    if format is ExportFormat.json:
        from relbeh_dsl.export.json_ir import module_json

        if len(commitments) != len(module.commitments):
            module = module.model_copy(update={"commitments": commitments})
        return module_json(module)
    if not commitments:
        return None
    if format is ExportFormat.promela:
        from relbeh_dsl.export.promela import to_promela
        from relbeh_dsl.verify import CheckOptions, ModelError

        loss, dup, reorder, crash, tick = options
        opts = CheckOptions(loss=loss, dup=dup, reorder=reorder, crash=crash, tick=tick)
        try:
            return "\n".join(to_promela(c, opts) for c in commitments)
        except ModelError as exc:
            raise _CannotExport(str(exc)) from None
    from relbeh_dsl.export.graph import to_dot, to_mermaid

    render = to_dot if format is ExportFormat.dot else to_mermaid
    return "\n".join(render(c) for c in commitments)
