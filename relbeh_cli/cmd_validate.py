"""``relbeh validate FILE...``: parse and check, report diagnostics.

Importing this module costs nothing beyond the standard library: typer is imported by
:func:`register` only, so that a plain ``relbeh validate`` runs :func:`run` without it
(:mod:`relbeh_cli.plain`).
"""

from __future__ import annotations

import sys

from relbeh_cli.common import EXIT_OK, OutputFormat
from relbeh_cli.plain import PlainSpec

TYPE_CHECKING = False  # typing is not imported at run time: it costs a cold start
if TYPE_CHECKING:
    import typer

#: The command line of :func:`register`'s ``validate`` as the typer-free path takes it.
PLAIN = PlainSpec(
    arguments="files",
    flags={"--strict": "strict", "--imports-anywhere": "imports_anywhere"},
    choices={"--output-format": ("output_format", OutputFormat)},
)


def run(
    files: list[str],
    strict: bool = False,
    output_format: OutputFormat = OutputFormat.text,
    imports_anywhere: bool = False,
) -> int:
    """Compile and check ``files``, report what was found; the exit status (0, 1 or 2)."""
    from relbeh_cli.files import compile_paths, report, summary_counts

    outcomes = compile_paths(files, imports_anywhere, to_ir=False)
    code = report(outcomes, output_format, strict)
    if output_format is OutputFormat.text:
        errors, warnings = summary_counts(outcomes)
        if code == EXIT_OK:
            sys.stdout.write(
                f"{len(files)} file(s) ok" + (f", {warnings} warning(s)" if warnings else "") + "\n"
            )
        else:
            sys.stdout.write(f"{errors} error(s), {warnings} warning(s) in {len(files)} file(s)\n")
    return code


def register(app: typer.Typer) -> None:
    import typer

    from relbeh_cli.files import IMPORTS_ANYWHERE_HELP

    @app.command()
    def validate(
        files: list[str] = typer.Argument(..., help=".rb files to check"),
        strict: bool = typer.Option(False, "--strict", help="fail (exit 1) on warnings too"),
        output_format: OutputFormat = typer.Option(
            OutputFormat.text, "--output-format", help="text or json"
        ),
        imports_anywhere: bool = typer.Option(
            False, "--imports-anywhere", help=IMPORTS_ANYWHERE_HELP
        ),
    ) -> None:
        """Check .rb files: syntax, names, types, units, table, state graph, rules.

        Exit 0 when clean, 1 when problems were found, 2 when a path cannot be read.
        """
        raise typer.Exit(run(files, strict, output_format, imports_anywhere))
