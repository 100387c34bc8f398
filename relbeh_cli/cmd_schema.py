"""``relbeh schema``: the JSON Schema of the IR."""

from __future__ import annotations

import sys

import typer


def register(app: typer.Typer) -> None:
    @app.command()
    def schema() -> None:
        """Print the JSON Schema of the compiled IR (what 'compile --format json' emits)."""
        from relbeh_dsl.export.json_ir import schema_json

        sys.stdout.write(schema_json())
