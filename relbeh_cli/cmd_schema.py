"""``relbeh schema [-o OUT] [--output-format text|json]``: the JSON Schema of the IR.

The schema is one JSON document in either format; ``--output-format`` decides how the
command reports itself: with ``-o`` (the schema written atomically to a file) it prints
``{"ok": true, "output": OUT}`` in JSON, and a problem (an output that cannot be
written) is a JSON error document, exit 2, like every command's.
"""

from __future__ import annotations

import sys

import typer

from relbeh_cli.common import (
    EXIT_OK,
    OutputFormat,
    emit_json,
    output_problem,
    printable,
    usage_error,
    write_atomic,
)


def register(app: typer.Typer) -> None:
    @app.command()
    def schema(
        output: str | None = typer.Option(
            None, "--output", "-o", help="write here (atomically) instead of stdout"
        ),
        output_format: OutputFormat = typer.Option(
            OutputFormat.text, "--output-format", help="how to report: text or json"
        ),
    ) -> None:
        """Print the JSON Schema of the compiled IR (what 'compile --format json' emits)."""
        from relbeh_dsl.export.json_ir import schema_json

        text = schema_json()
        if output is None:
            sys.stdout.write(text)
            raise typer.Exit(EXIT_OK)
        problem = output_problem(output)
        if problem is not None:
            raise typer.Exit(usage_error(problem, output_format))
        try:
            write_atomic(output, text)
        except OSError as exc:
            raise typer.Exit(
                usage_error(f"cannot write {output}: {exc.strerror or exc}", output_format)
            ) from None
        if output_format is OutputFormat.json:
            emit_json({"ok": True, "output": output})
        else:
            sys.stdout.write(printable(f"wrote the schema: {output}") + "\n")
        raise typer.Exit(EXIT_OK)
