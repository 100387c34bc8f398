"""The ``relbeh`` command line: where the compiler and the runtime meet.

Each command lives in its own module ``relbeh_dsl.cli.cmd_<name>`` exposing
``register(app)``; heavy imports happen inside the command bodies so that every
command loads only what it needs (cold start matters: ``relbeh validate`` is run by
editors and CI hooks).
"""

from __future__ import annotations

import importlib
import sys

import typer

from relbeh_dsl.cli.common import EXIT_USAGE

#: Command modules, in the order ``relbeh --help`` lists them.
COMMANDS = (
    "validate",
    "compile",
    "fmt",
    "schema",
    "check",
    "run",
    "experiment",
    "report",
)


def build_app() -> typer.Typer:
    app = typer.Typer(
        name="relbeh",
        help="Relational behaviours for cooperative robots: validate, compile, verify and run .rb commitments.",
        no_args_is_help=True,
        add_completion=False,
        pretty_exceptions_enable=False,
        rich_markup_mode=None,
    )
    for name in COMMANDS:
        try:
            module = importlib.import_module(f"relbeh_dsl.cli.cmd_{name}")
        except ModuleNotFoundError as exc:  # a command still being built
            if exc.name != f"relbeh_dsl.cli.cmd_{name}":
                raise
            continue
        module.register(app)
    return app


def main() -> None:
    """Console entry point. Usage errors exit 2 (click's convention matches ours)."""
    app = build_app()
    try:
        app(standalone_mode=True)
    except KeyboardInterrupt:
        sys.stderr.write("interrupted\n")
        sys.exit(130)
    except SystemExit:
        raise
    except BaseException as exc:  # last line of defence: never a traceback for users
        sys.stderr.write(f"relbeh: internal error: {type(exc).__name__}: {exc}\n")
        sys.exit(EXIT_USAGE if isinstance(exc, OSError) else 3)
