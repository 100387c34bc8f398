"""Shared CLI conventions: exit codes, ``--output-format``, escaping, writing outputs.

Every command exits :data:`EXIT_OK` (0, clean), :data:`EXIT_PROBLEMS` (1, problems
found) or :data:`EXIT_USAGE` (2, a usage or I/O error, an interrupt, or an internal
error). JSON goes out through :func:`emit_json` only, which never writes ``NaN`` or
``Infinity``; text that came from users goes through :func:`printable`, so a name with
terminal escape sequences is shown escaped, never obeyed. Outputs are written by
:func:`write_atomic` / :class:`AtomicFile` after :func:`output_problem` said yes.
"""

from __future__ import annotations

import contextlib
import math
import os
import stat
import sys
from collections.abc import Iterable
from enum import Enum
from pathlib import Path

from relbeh_dsl.diagnostics import printable

TYPE_CHECKING = False  # typing is not imported at run time: it costs a cold start
if TYPE_CHECKING:
    from typing import IO, Any

__all__ = [
    "EXIT_OK",
    "EXIT_PROBLEMS",
    "EXIT_USAGE",
    "AtomicFile",
    "OutputFormat",
    "dumps",
    "emit_json",
    "fail",
    "finite",
    "output_problem",
    "printable",
    "usage_error",
    "write_atomic",
]

EXIT_OK = 0
EXIT_PROBLEMS = 1
EXIT_USAGE = 2


class OutputFormat(str, Enum):
    text = "text"
    json = "json"


def finite(value: Any) -> Any:
    """``value`` with every NaN or infinite float (at any depth) replaced by None."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite(v) for v in value]
    return value


def dumps(payload: Any, indent: int | None = 2) -> str:
    """Strict JSON text of ``payload``: non-finite numbers become ``null``."""
    import json  # imported when used: only JSON output pays for it

    return json.dumps(finite(payload), indent=indent, allow_nan=False)


def emit_json(payload: dict[str, Any]) -> None:
    """Write one JSON document to stdout."""
    sys.stdout.write(dumps(payload) + "\n")


def usage_error(message: str, fmt: OutputFormat, **extra: Any) -> int:
    """Report a usage or I/O problem (exit 2) in the requested format."""
    return fail("usage", message, fmt, **extra)


def fail(kind: str, message: str, fmt: OutputFormat, **extra: Any) -> int:
    """Report a problem of ``kind`` (usage, internal, interrupted) that exits 2."""
    if fmt is OutputFormat.json:
        emit_json({"ok": False, "error": {"kind": kind, "message": message}, **extra})
    else:
        prefix = "internal error (a bug in relbeh): " if kind == "internal" else ""
        sys.stderr.write(f"relbeh: error: {prefix}{printable(message)}\n")
    return EXIT_USAGE


def output_problem(path: str | Path, inputs: Iterable[str | Path] = ()) -> str | None:
    """Why ``path`` may not be written as an output, or None when it may.

    Refused: a path that exists and is not a regular file (a directory, a device such as
    ``/dev/full``, a FIFO: replacing it would destroy it), and a path that is, after
    symlinks and hard links, one of ``inputs`` (``--trace scenarios/pass.toml``).
    """
    try:
        info = os.stat(path)
    except FileNotFoundError:
        return None  # a new file (or a dangling link) cannot be an input that was read
    except OSError as exc:
        return f"cannot write {path}: {exc.strerror or exc}"
    if not stat.S_ISREG(info.st_mode):
        return f"cannot write {path}: it exists and is not a regular file"
    for source in inputs:
        try:
            other = os.stat(source)
        except OSError:
            continue
        if (other.st_dev, other.st_ino) == (info.st_dev, info.st_ino):
            return f"cannot write {path}: it is an input of this command ({source})"
    return None


def _new_file_mode() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


class AtomicFile:
    """An output file written under a temporary name and renamed into place on
    :meth:`commit`, so that no reader ever sees a torn file.

    Every output gets the same permissions: a new file those a plain ``open()`` would
    give it (``0o666`` less the umask), an existing one keeps its own. A symlink is
    followed (its target is rewritten, the link stays). A file with other hard links is
    rewritten in place on commit, so that every link keeps seeing it. The temporary
    file is removed on any failure: an error, a full disk, SIGINT or SIGTERM (which
    :func:`relbeh_cli.main` turns into an exception).
    """

    def __init__(self, path: str | Path, binary: bool = False) -> None:
        self.path = Path(os.path.realpath(path))
        try:
            info = os.stat(self.path)
        except FileNotFoundError:
            info = None
        self._mode = stat.S_IMODE(info.st_mode) if info is not None else _new_file_mode()
        self._in_place = info is not None and info.st_nlink > 1
        self.path.parent.mkdir(parents=True, exist_ok=True)
        import tempfile  # imported when used: a command that writes nothing never does

        fd, self._tmp = tempfile.mkstemp(
            dir=self.path.parent, prefix=f".{self.path.name}.", suffix=".tmp"
        )
        try:
            if binary:
                self.stream: IO[Any] = os.fdopen(fd, "wb")
            else:
                self.stream = os.fdopen(fd, "w", encoding="utf-8", newline="\n")
        except BaseException:
            os.close(fd)
            Path(self._tmp).unlink(missing_ok=True)
            raise

    def commit(self) -> None:
        """Put the finished file in place."""
        try:
            self.stream.close()
            if self._in_place:
                with open(self._tmp, "rb") as src, open(self.path, "r+b") as dst:
                    while chunk := src.read(1 << 20):
                        dst.write(chunk)
                    dst.truncate()
                Path(self._tmp).unlink()
            else:
                os.chmod(self._tmp, self._mode)
                os.replace(self._tmp, self.path)
        except BaseException:
            self.abort()
            raise

    def abort(self) -> None:
        """Drop the temporary file; the target is left as it was."""
        with contextlib.suppress(OSError):
            self.stream.close()
        Path(self._tmp).unlink(missing_ok=True)

    def __enter__(self) -> AtomicFile:
        return self

    def __exit__(self, exc_type: Any, exc: Any, tb: Any) -> None:
        if exc_type is None:
            self.commit()
        else:
            self.abort()


def write_atomic(path: str | Path, data: str | bytes) -> None:
    """Write ``data`` to ``path`` through an :class:`AtomicFile` (no torn files)."""
    with AtomicFile(path, binary=isinstance(data, bytes)) as out:
        out.stream.write(data)
