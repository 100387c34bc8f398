"""The ``relbeh`` command line: where the compiler and the runtime meet.

Each command lives in its own module ``relbeh_cli.cmd_<name>`` exposing
``register(app)``; heavy imports happen inside the command bodies so that every
command loads only what it needs (cold start matters: ``relbeh validate`` is run by
editors and CI hooks). Three things keep the start cheap:

* a plain ``relbeh validate``, ``relbeh fmt`` or ``relbeh run`` command line runs without typer at all
  (:mod:`relbeh_cli.plain`); every other command line goes to typer;
* typer gets only the command that was named (all of them for ``relbeh --help``, an
  unknown name or no name), so no other command module is imported and no other
  command's parameters are converted;
* typer itself is imported only when it is needed.

``tests/cli/test_cold_start.py`` keeps these promises.
"""

from __future__ import annotations

import importlib
import os
import signal
import sys
import time
from collections.abc import Sequence

from relbeh_cli.common import EXIT_OK, EXIT_USAGE, OutputFormat, emit_json, fail
from relbeh_cli.plain import plain_command

TYPE_CHECKING = False  # typing is not imported at run time: it costs a cold start
if TYPE_CHECKING:
    from typing import Any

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
    "robot",
    "team",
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
        help=(
            "Relational behaviours for cooperative robots: validate, compile, verify and run"
            " .rb commitments. 'relbeh --version' prints the version."
        ),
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


class Terminated(BaseException):
    """SIGTERM, raised in the main thread so that ``finally`` blocks (temporary files,
    pool workers) run before the process ends, as for SIGINT's KeyboardInterrupt."""


def _swallowing(frame: Any) -> bool:
    """Whether an exception raised in ``frame`` may be lost: it runs, or is called
    from, an import or pymunk's callbacks (called from C through cffi)."""
    while frame is not None:
        name = frame.f_code.co_filename
        if name.startswith("<frozen importlib") or f"{os.sep}pymunk{os.sep}" in name:
            return True
        frame = frame.f_back
    return False


class _Interrupts:
    """SIGINT and SIGTERM for one run of :func:`main`: each raises an exception in the
    main thread (KeyboardInterrupt, :class:`Terminated`).

    Code called from C can swallow such an exception: a pymunk callback (cffi prints
    it and goes on), an import (numpy's lazy ``numpy.random``). A signal that arrives
    there is held instead, and a daemon thread sends it again every 50 ms until it
    lands where it can be raised. A forked worker that inherited the handler dies of
    the signal as if none were installed.
    """

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self) -> None:
        self.pid = os.getpid()
        self.pending: int | None = None
        self.previous = {s: signal.getsignal(s) for s in self.SIGNALS}
        for s in self.SIGNALS:
            if self.previous[s] is not signal.SIG_IGN:  # keep `nohup`'s choice
                signal.signal(s, self._handler)

    def _handler(self, signum: int, frame: object) -> None:
        if os.getpid() != self.pid:
            signal.signal(signum, signal.SIG_DFL)
            os.kill(os.getpid(), signum)
            return
        if _swallowing(frame):
            if self.pending is None:
                self.pending = signum
                import threading  # rarely needed, and it costs a cold start

                threading.Thread(target=self._resend, daemon=True).start()
            return
        self.pending = None
        raise Terminated if signum == signal.SIGTERM else KeyboardInterrupt

    def _resend(self) -> None:
        while True:
            time.sleep(0.05)
            signum = self.pending
            if signum is None:
                return
            os.kill(self.pid, signum)

    def caught(self) -> None:
        """The interrupt reached ``main``: ignore any further one while it is reported."""
        for s in self.SIGNALS:
            if self.previous[s] is not signal.SIG_IGN:
                signal.signal(s, signal.SIG_IGN)
        self.pending = None

    def restore(self) -> None:
        self.pending = None
        for s, handler in self.previous.items():
            signal.signal(s, handler)


def main(argv: list[str] | None = None) -> None:
    """Console entry point: exit 0 clean, 1 problems found, 2 usage or I/O error.

    An interrupt (SIGINT, SIGTERM) and an internal error exit 2 too, after removing any
    temporary file; with ``--output-format json`` every one of these is a JSON document
    ``{"ok": false, "error": {"kind": ..., "message": ...}}``. No traceback ever reaches
    the user.
    """
    args = sys.argv[1:] if argv is None else argv
    fmt = OutputFormat.json if _wants_json(args) else OutputFormat.text
    interrupts = _Interrupts()
    try:
        if args[:1] in (["--version"], ["-V"]):
            code = _version(fmt)
        else:
            plain = plain_command(args)
            code = plain() if plain is not None else _typer_main(args)
    except KeyboardInterrupt:
        interrupts.caught()
        code = fail("interrupted", "interrupted (SIGINT)", fmt)
    except Terminated:
        interrupts.caught()
        code = fail("interrupted", "terminated (SIGTERM)", fmt)
    except BrokenPipeError:  # `relbeh ... | head`: the reader left; not an error of ours
        _silence_stdout()
        code = EXIT_OK
    except Exception as exc:  # last line of defence: never a traceback for users
        code = fail("internal", f"{type(exc).__name__}: {exc}", fmt)
    finally:
        interrupts.restore()
    if code != EXIT_OK:
        # an exception's traceback holds the frames of the failed command in a cycle;
        # free them now, while every extension module (pymunk's Chipmunk space) still
        # works, rather than during interpreter shutdown, where freeing a space crashed
        import gc

        gc.collect()
    try:
        sys.stdout.flush()
    except BrokenPipeError:
        _silence_stdout()
    except ValueError:  # stdout already closed (the language server closes it on exit)
        pass
    sys.exit(code if isinstance(code, int) else 0)


def _version(fmt: OutputFormat) -> int:
    from importlib.metadata import PackageNotFoundError, version

    try:
        number = version("relbeh")
    except PackageNotFoundError:  # run from a source tree that was never installed
        number = "unknown"
    if fmt is OutputFormat.json:
        emit_json({"ok": True, "version": number})
    else:
        sys.stdout.write(f"relbeh {number}\n")
    return EXIT_OK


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
            emit_json({"ok": False, "error": {"kind": "usage", "message": exc.format_message()}})
        else:
            exc.show()
        return EXIT_USAGE
    except click.exceptions.ClickException as exc:
        if _wants_json(args):
            emit_json({"ok": False, "error": {"kind": "usage", "message": exc.format_message()}})
        else:
            exc.show()
        return exc.exit_code if exc.exit_code in (EXIT_OK, 1, EXIT_USAGE) else EXIT_USAGE
    if code == 130:  # typer's rendering of a KeyboardInterrupt; report it as ours
        raise KeyboardInterrupt
    return code if isinstance(code, int) else EXIT_OK


def _silence_stdout() -> None:
    """After a closed pipe, point stdout at /dev/null so the interpreter's final flush
    does not print a BrokenPipeError of its own."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except OSError:
        pass
