"""The ``relbeh`` command line: where the compiler and the runtime meet.

Each command lives in its own module ``relbeh_cli.cmd_<name>`` exposing
``register(app)``; heavy imports happen inside the command bodies so that every
command loads only what it needs (cold start matters: ``relbeh validate`` is run by
editors and CI hooks). Three things keep the start cheap:

* a plain ``relbeh validate`` or ``relbeh fmt`` command line runs without typer at all
  (:mod:`relbeh_cli.plain`); every other command line goes to typer;
* typer gets only the command that was named (all of them for ``relbeh --help``, an
  unknown name or no name), so no other command module is imported and no other
  command's parameters are converted;
* typer itself is imported only when it is needed.

``tests/cli/test_cold_start.py`` keeps these promises.
"""

from __future__ import annotations

import importlib
import json
import sys
from collections.abc import Sequence
from typing import TYPE_CHECKING

from relbeh_cli.common import EXIT_OK, EXIT_USAGE
from relbeh_cli.plain import plain_command

if TYPE_CHECKING:
    import typer

#: Command modules, in the order ``relbeh --help`` lists them.
COMMANDS = (
    "validate",
    "compile",
    "fmt",
    "schema",
    "check",
    "run",
    "diff",
    "experiment",
    "report",
    "lsp",
    "trace",  # a group of commands: typer lists groups after commands
)


def build_app(argv: Sequence[str] = ()) -> typer.Typer:
    """The typer application for the command line ``argv``.

    When ``argv`` starts with a command's name, only that command is registered (with
    an empty group callback, so that typer still builds a group and the command keeps
    its name); otherwise, e.g. for ``relbeh --help``, every command is.
    """
    import typer

    named = argv[0] if argv and argv[0] in COMMANDS else None
    app = typer.Typer(
        name="relbeh",
        help="Relational behaviours for cooperative robots: validate, compile, verify and run .rb commitments.",
        no_args_is_help=True,
        add_completion=False,
        pretty_exceptions_enable=False,
        rich_markup_mode=None,
    )
    if named is not None:
        app.callback()(_group)
    for name in (named,) if named is not None else COMMANDS:
        try:
            module = importlib.import_module(f"relbeh_cli.cmd_{name}")
        except ModuleNotFoundError as exc:  # a command still being built
            if exc.name != f"relbeh_cli.cmd_{name}":
                raise
            continue
        module.register(app)
    return app


def _group() -> None:
    """The group callback of a one-command application: it does nothing."""


def _wants_json(argv: list[str]) -> bool:
    for i, arg in enumerate(argv):
        if arg == "--output-format=json" or (
            arg == "--output-format" and argv[i + 1 : i + 2] == ["json"]
        ):
            return True
    return False


def main(argv: list[str] | None = None) -> None:
    """Console entry point: exit 0 clean, 1 problems found, 2 usage or I/O error.

    Usage errors are reported by click in text, or as JSON when ``--output-format json``
    was asked for; no traceback ever reaches the user.
    """
    args = sys.argv[1:] if argv is None else argv
    try:
        plain = plain_command(args)
        code = plain() if plain is not None else _typer_main(args)
    except KeyboardInterrupt:
        sys.stderr.write("interrupted\n")
        sys.exit(130)
    except BrokenPipeError:  # `relbeh ... | head`: the reader left; not an error of ours
        _silence_stdout()
        sys.exit(EXIT_OK)
    except Exception as exc:  # last line of defence: never a traceback for users
        sys.stderr.write(f"relbeh: internal error: {type(exc).__name__}: {exc}\n")
        sys.exit(3)
    try:
        sys.stdout.flush()
    except BrokenPipeError:
        _silence_stdout()
    sys.exit(code if isinstance(code, int) else 0)


def _typer_main(args: list[str]) -> int:
    """Run ``args`` through typer (and click); usage errors become exit status 2."""
    try:  # typer >= 0.26 vendors click as typer._click
        from typer import _click as click
    except ImportError:  # pragma: no cover - older typer
        import click  # type: ignore[no-redef]

    try:
        code = build_app(args)(args=args, prog_name="relbeh", standalone_mode=False)
    except click.exceptions.UsageError as exc:
        if _wants_json(args):
            sys.stdout.write(
                json.dumps(
                    {"ok": False, "error": {"kind": "usage", "message": exc.format_message()}},
                    indent=2,
                )
                + "\n"
            )
        else:
            exc.show()
        return EXIT_USAGE
    except click.exceptions.ClickException as exc:
        exc.show()
        return exc.exit_code
    return code if isinstance(code, int) else EXIT_OK


def _silence_stdout() -> None:
    """After a closed pipe, point stdout at /dev/null so the interpreter's final flush
    does not print a BrokenPipeError of its own."""
    import os

    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except OSError:
        pass
