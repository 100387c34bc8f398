"""``relbeh report DIR``: regenerate an experiment's Markdown report and PNG plots
from its stored results (manifest + Parquet), without rerunning a single trial.

Exit codes: 0 written; 2 ``DIR`` holds no readable results, or an I/O problem.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from relbeh_cli.common import EXIT_OK, OutputFormat, emit_json, usage_error


def report(
    directory: Annotated[Path, typer.Argument(help="A results directory of `relbeh experiment`.")],
    dest: Annotated[
        Path | None, typer.Option("--dest", "-d", help="Write the report here (default: DIR).")
    ] = None,
    experiment: Annotated[
        Path | None,
        typer.Option(
            "--experiment",
            "-e",
            help="Take title, description and [report] from this (edited) experiment file.",
        ),
    ] = None,
    output_format: Annotated[
        OutputFormat, typer.Option("--output-format", help="text or json.")
    ] = OutputFormat.text,
) -> None:
    """Rebuild report.md and the plots of a results directory."""
    from runtime.sweep.report import build_report
    from runtime.sweep.spec import SpecError, load_spec
    from runtime.sweep.store import StoreError

    spec = None
    if experiment is not None:
        try:
            spec = load_spec(experiment)
        except SpecError as exc:
            raise typer.Exit(usage_error("; ".join(exc.messages), output_format)) from None
        except OSError as exc:
            raise typer.Exit(
                usage_error(f"cannot read {experiment}: {exc}", output_format)
            ) from None
    try:
        built = build_report(directory, dest, spec)
    except StoreError as exc:
        raise typer.Exit(usage_error(str(exc), output_format)) from None
    except OSError as exc:
        raise typer.Exit(usage_error(f"I/O error: {exc}", output_format)) from None
    except (KeyError, ValueError) as exc:  # a manifest from another version, a hand-edited table
        raise typer.Exit(
            usage_error(f"{directory}: results do not match their manifest ({exc})", output_format)
        ) from None
    if output_format is OutputFormat.json:
        emit_json(
            {
                "ok": True,
                "report": str(built.files[-1]),
                "files": [str(p) for p in built.files],
                "summary": built.summary,
            }
        )
    else:
        for path in built.files:
            sys.stdout.write(f"wrote {path}\n")
    raise typer.Exit(EXIT_OK)


def register(app: typer.Typer) -> None:
    app.command("report")(report)
