"""``relbeh validate FILE...``: parse and check, report diagnostics."""

from __future__ import annotations

import sys

import typer

from relbeh_dsl.cli.common import EXIT_OK, OutputFormat


def register(app: typer.Typer) -> None:
    @app.command()
    def validate(
        files: list[str] = typer.Argument(..., help=".rb files to check"),
        strict: bool = typer.Option(False, "--strict", help="fail (exit 1) on warnings too"),
        output_format: OutputFormat = typer.Option(
            OutputFormat.text, "--output-format", help="text or json"
        ),
    ) -> None:
        """Check .rb files: syntax, names, types, units, table, state graph, rules.

        Exit 0 when clean, 1 when problems were found, 2 when a path cannot be read.
        """
        from relbeh_dsl.cli.files import compile_paths, report, summary_counts

        outcomes = compile_paths(files)
        code = report(outcomes, output_format, strict)
        if output_format is OutputFormat.text:
            errors, warnings = summary_counts(outcomes)
            if code == EXIT_OK:
                sys.stdout.write(
                    f"{len(files)} file(s) ok"
                    + (f", {warnings} warning(s)" if warnings else "")
                    + "\n"
                )
            else:
                sys.stdout.write(
                    f"{errors} error(s), {warnings} warning(s) in {len(files)} file(s)\n"
                )
        raise typer.Exit(code)
