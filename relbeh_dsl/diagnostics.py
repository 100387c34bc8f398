"""One diagnostic type for every user-facing problem, and its renderings.

Text: ``file:line:col: error[RB123]: message``, then the source line with carets under
the span, then notes (``= help: did you mean 'has_ball'?``). JSON: a stable object per
diagnostic (see :meth:`Diagnostic.to_json`). The codes are listed in
:mod:`relbeh_dsl.codes` and in ``docs/diagnostics.md``.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from enum import Enum

from relbeh_dsl.codes import CODES
from relbeh_dsl.frozen import Frozen, set_field

TYPE_CHECKING = False  # typing is not imported at run time: it costs a cold start
if TYPE_CHECKING:
    from typing import Any

#: the widest source excerpt shown under a diagnostic
MAX_SHOWN = 120


class Severity(str, Enum):
    ERROR = "error"
    WARNING = "warning"
    NOTE = "note"


class Location(Frozen):
    """A span in a source file: 1-based line/column, end exclusive."""

    __slots__ = ("line", "column", "end_line", "end_column", "file")
    field_names = __slots__

    line: int
    column: int
    end_line: int
    end_column: int
    #: the file this span is in, when it may differ from the diagnostic's (a variant's
    #: inherited rule points into its base's file)
    file: str | None

    def __init__(
        self, line: int, column: int, end_line: int, end_column: int, file: str | None = None
    ) -> None:
        set_field(self, "line", line)
        set_field(self, "column", column)
        set_field(self, "end_line", end_line)
        set_field(self, "end_column", end_column)
        set_field(self, "file", file)

    @classmethod
    def point(cls, line: int, column: int) -> Location:
        return cls(line, column, line, column + 1)


class Diagnostic(Frozen):
    __slots__ = ("code", "severity", "message", "file", "location", "notes")
    field_names = __slots__
    code: str
    severity: Severity
    message: str
    file: str
    location: Location | None
    notes: tuple[str, ...]

    def __init__(
        self,
        code: str,
        severity: Severity,
        message: str,
        file: str,
        location: Location | None = None,
        notes: tuple[str, ...] = (),
    ) -> None:
        set_field(self, "code", code)
        set_field(self, "severity", severity)
        set_field(self, "message", message)
        set_field(self, "file", file)
        set_field(self, "location", location)
        set_field(self, "notes", notes)

    def to_json(self) -> dict[str, Any]:
        loc = self.location
        return {
            "code": self.code,
            "severity": self.severity.value,
            "message": self.message,
            "file": self.file,
            "line": loc.line if loc else None,
            "column": loc.column if loc else None,
            "end_line": loc.end_line if loc else None,
            "end_column": loc.end_column if loc else None,
            "notes": list(self.notes),
        }


def _make(
    severity: Severity,
    code: str,
    message: str,
    file: str,
    location: Location | None,
    notes: tuple[str, ...],
) -> Diagnostic:
    known = CODES.get(code)
    if known is None or known[0] != severity.value:
        raise ValueError(f"{code} is not a {severity.value} code of relbeh_dsl.codes")
    if location is not None and location.file:
        file = location.file
    return Diagnostic(code, severity, message, file, location, tuple(n for n in notes if n))


def error(
    code: str, message: str, file: str, location: Location | None = None, *notes: str
) -> Diagnostic:
    return _make(Severity.ERROR, code, message, file, location, notes)


def warning(
    code: str, message: str, file: str, location: Location | None = None, *notes: str
) -> Diagnostic:
    return _make(Severity.WARNING, code, message, file, location, notes)


def sort_key(d: Diagnostic) -> tuple[str, int, int, str]:
    loc = d.location
    return (d.file, loc.line if loc else 0, loc.column if loc else 0, d.code)


#: C0 and C1 control characters (tab and newline excepted), DEL, and the Unicode
#: bidirectional controls that can make a terminal show text other than it is
_UNPRINTABLE = re.compile("[\x00-\x08\x0b-\x1f\x7f-\x9f\u200e\u200f\u202a-\u202e\u2066-\u2069]")


def printable(text: str) -> str:
    """``text`` safe for a terminal: control characters and escape sequences escaped
    (``\x1b[31m`` is shown as the eight characters ``\\x1b[31m``)."""
    return _UNPRINTABLE.sub(lambda m: m.group().encode("unicode_escape").decode("ascii"), text)


def shows_source(file: str) -> bool:
    """Whether a diagnostic may quote lines of ``file`` (a ``.rb`` source, or ``<...>``)."""
    return file.endswith(".rb") or file.startswith("<")


def render_text(diag: Diagnostic, source: str | None = None) -> str:
    """Render one diagnostic as text, with the source line and carets when known.

    Everything that came from the user (file name, message, source line, notes) is
    passed through :func:`printable`. Lines are quoted only from ``.rb`` sources (and
    text given directly, ``<string>``): never from some other file that was named by
    mistake or malice (``import "/etc/shadow"``, ``relbeh check ir.json``)."""
    return printable(_render_text(diag, source))


def _render_text(diag: Diagnostic, source: str | None) -> str:
    loc = diag.location
    where = f"{diag.file}:{loc.line}:{loc.column}" if loc else diag.file
    out = [f"{where}: {diag.severity.value}[{diag.code}]: {diag.message}"]
    if loc is not None and source is not None and shows_source(diag.file):
        lines = source.splitlines()
        if 1 <= loc.line <= len(lines):
            text = lines[loc.line - 1].expandtabs(4)
            start = max(loc.column - 1, 0)
            end = loc.end_column - 1 if loc.end_line == loc.line else len(text)
            if len(text) > MAX_SHOWN:  # show a window around the span, not 10 MB of one line
                lo = max(0, start - MAX_SHOWN // 2)
                hi = lo + MAX_SHOWN
                text = ("..." if lo else "") + text[lo:hi] + ("..." if hi < len(text) else "")
                shift = lo - (3 if lo else 0)
                start, end = start - shift, min(end - shift, len(text))
            gutter = f"{loc.line:>4} | "
            out.append(gutter + text)
            width = max(1, min(end, len(text) + 1) - start)
            out.append(" " * (len(gutter) - 2) + "| " + " " * start + "^" * min(width, MAX_SHOWN))
    for note in diag.notes:
        out.append(f"     = {note}")
    return "\n".join(out)


def render_all_text(diags: Iterable[Diagnostic], sources: dict[str, str]) -> str:
    return "\n".join(render_text(d, sources.get(d.file)) for d in diags)


def render_json(diags: Iterable[Diagnostic], **extra: Any) -> str:
    """A JSON document ``{"diagnostics": [...], **extra}`` (one per CLI invocation)."""
    import json

    return json.dumps({"diagnostics": [d.to_json() for d in diags], **extra}, indent=2)


def has_errors(diags: Iterable[Diagnostic], strict: bool = False) -> bool:
    bad = {Severity.ERROR, Severity.WARNING} if strict else {Severity.ERROR}
    return any(d.severity in bad for d in diags)
