"""The checks behind ``RELBEH_ISOLATION=1`` (tests/conftest.py): what came from outside
the virtual environment, and a bare ``python3`` from ``PATH``. Their own module, so that
tests/cli/test_cli_isolation.py imports them by a name no other conftest shares."""

from __future__ import annotations

import os
import re
import shlex
import sys
import sysconfig
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
_BARE_PYTHON = re.compile(r"python[0-9.]*")


def allowed_roots() -> tuple[Path, ...]:
    paths = sysconfig.get_paths()
    roots = {Path(sys.prefix), ROOT, Path(paths["stdlib"]), Path(paths["platstdlib"])}
    return tuple({q for p in roots for q in (Path(os.path.abspath(p)), p.resolve())})


def inside(path: Path, roots: tuple[Path, ...]) -> bool:
    """``path`` lies in one of ``roots``, where it was found or where it leads: Debian's
    standard library holds ``sitecustomize.py`` as a link into ``/etc``, and it is still
    the interpreter's own file."""
    found, real = Path(os.path.abspath(path)), path.resolve()
    return any(found.is_relative_to(r) or real.is_relative_to(r) for r in roots)


def outsiders() -> list[str]:
    """Loaded modules and ``sys.path`` entries from outside the venv, stdlib and repo."""
    roots = allowed_roots()
    bad = []
    for name, module in sorted(sys.modules.items()):
        file = getattr(module, "__file__", None)
        if file and not inside(Path(file), roots):
            bad.append(f"module {name} from {file}")
    for entry in sys.path:
        if entry and Path(entry).exists() and not inside(Path(entry), roots):
            bad.append(f"sys.path entry {entry}")
    return bad


def bare_python(args) -> str | None:
    """The bare ``python``/``python3`` a command line starts from ``PATH``, or None."""
    argv = shlex.split(args) if isinstance(args, str) else list(args or ())
    if argv and isinstance(argv[0], (str, os.PathLike)):
        first = os.fspath(argv[0])
        if os.sep not in first and _BARE_PYTHON.fullmatch(first):
            return first
    return None
