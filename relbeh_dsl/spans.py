"""Source positions both ways: a diagnostic's :class:`Location` and the IR's ``Span``."""

from __future__ import annotations

from relbeh_dsl import ir_plain as ir
from relbeh_dsl.diagnostics import Location

TYPE_CHECKING = False  # typing is not imported at run time: it costs a cold start
if TYPE_CHECKING:
    from typing import Protocol

    class _SpanLike(Protocol):  # the plain IR's Span or the frozen pydantic one
        @property
        def line(self) -> int: ...
        @property
        def column(self) -> int: ...
        @property
        def end_line(self) -> int: ...
        @property
        def end_column(self) -> int: ...
        @property
        def file(self) -> str | None: ...


def span(loc: Location | None) -> ir.Span | None:
    """The IR span of a source location (None stays None)."""
    if loc is None:
        return None
    return ir.Span(
        line=loc.line,
        column=loc.column,
        end_line=loc.end_line,
        end_column=loc.end_column,
        file=loc.file,
    )


def location(sp: _SpanLike | None) -> Location | None:
    """The source location of an IR span, plain or pydantic (None stays None)."""
    if sp is None:
        return None
    return Location(sp.line, sp.column, sp.end_line, sp.end_column, sp.file)
