"""Text -> parse tree, with every failure turned into a diagnostic.

The grammar is ``grammars/relbeh.lark`` (shipped inside the wheel as
``relbeh_dsl/_grammars/relbeh.lark``). The parser is LALR with a contextual lexer, run
from tables Lark generated at build time (:mod:`relbeh_dsl.lalr`), so no process pays
for importing Lark or analysing the grammar. Input is defended before the parser sees
it: bytes that are not UTF-8, binary files and absurd nesting get their own diagnostics
instead of crashing something downstream.
"""

from __future__ import annotations

import re
from functools import lru_cache

from relbeh_dsl.diagnostics import Diagnostic, Location, error
from relbeh_dsl.lalr import (
    Parser,
    Token,
    Tree,
    UnexpectedCharacters,
    UnexpectedInput,
    UnexpectedToken,
)
from relbeh_dsl.syntax import Comment

#: Deepest parenthesis nesting accepted. Deeper input is rejected with RB005 before
#: parsing, so no later recursive pass can hit Python's recursion limit.
MAX_NESTING = 100

_TERMINAL_NAMES = {
    "NAME": "a name",
    "QTY": "a number",
    "STRING": 'a string ("...")',
    "LBRACE": "'{'",
    "RBRACE": "'}'",
    "LPAR": "'('",
    "RPAR": "')'",
    "COMMA": "','",
    "COLON": "':'",
    "DOT": "'.'",
    "EQUAL": "'='",
    "VBAR": "'|'",
    "STAR": "'*'",
    "COMP_OP": "a comparison (==, !=, <, <=, >, >=)",
    "SETUP_KIND": "'request' or 'accept'",
    "NONE": "'none'",
    "TRUE": "'true'",
    "FALSE": "'false'",
    "PASSIVE": "'passive'",
    "EXCLUSIVE": "'exclusive'",
    "AGAIN": "'again'",
    "ALL": "'all'",
    "PRIORITY": "'priority'",
    "LSQB": "'['",
    "RSQB": "']'",
    "$END": "end of file",
}


#: Keywords that are never a name (the grammar's NAME excludes them), by terminal: what
#: each means, for RB121's help line.
RESERVED = {
    "AGAIN": "marks an edge that starts a new phase ('carrying again after resting')",
    "ALL": "starts a barrier ('carrying when all succeeded(lift)')",
    "PRIORITY": "orders the rules leaving a state ('lowering priority 1 when at_goal')",
}


@lru_cache(maxsize=1)
def parser() -> Parser:
    """The process-wide LALR parser, run from the generated tables (:mod:`relbeh_dsl.lalr`)."""
    return Parser()


def decode(data: bytes, file: str) -> tuple[str | None, list[Diagnostic]]:
    """Bytes -> text with ``\n`` line ends, or a diagnostic for binary or non-UTF-8
    input."""
    if b"\x00" in data:
        return None, [error("RB004", "this is a binary file, not a .rb text file", file)]
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        col = exc.start - (data.rfind(b"\n", 0, exc.start) + 1) + 1
        return None, [
            error(
                "RB004",
                f"the file is not valid UTF-8 (byte 0x{data[exc.start]:02x})",
                file,
                Location.point(line, col),
            )
        ]
    if text.startswith("\ufeff"):
        text = text[1:]
    if "\r" in text:  # CRLF (Windows) and CR-only (old Mac) line ends are line breaks too
        text = text.replace("\r\n", "\n").replace("\r", "\n")
    return text, []


_COMMENT_OR_STRING = re.compile(r'"(?:[^"\\\n]|\\.)*"|#[^\n]*')


def comments(text: str) -> tuple[Comment, ...]:
    """Every ``# ...`` comment with its position (strings may contain '#')."""
    out = []
    for lineno, line in enumerate(text.split("\n"), start=1):
        if "#" not in line:
            continue
        for m in _COMMENT_OR_STRING.finditer(line):
            if m.group().startswith("#"):
                out.append(Comment(m.group().rstrip(), lineno, m.start() + 1))
                break
    return tuple(out)


_NESTING_MARKS = re.compile(r'[()"#\n]')


def _nesting(text: str, file: str) -> list[Diagnostic]:
    """RB005 where parentheses nest deeper than :data:`MAX_NESTING` (outside strings
    and comments; a string or comment ends at the end of its line)."""
    depth = 0
    line = 1
    col0 = 0
    in_string = in_comment = False
    for m in _NESTING_MARKS.finditer(text):  # only the characters that matter
        ch = m.group()
        i = m.start()
        if ch == "\n":
            line, col0, in_comment, in_string = line + 1, i + 1, False, False
        elif in_comment:
            continue
        elif in_string:
            if ch == '"':
                in_string = False
        elif ch == "#":
            in_comment = True
        elif ch == '"':
            in_string = True
        elif ch == "(":
            depth += 1
            if depth > MAX_NESTING:
                return [
                    error(
                        "RB005",
                        f"parentheses nested deeper than {MAX_NESTING} levels",
                        file,
                        Location.point(line, i - col0 + 1),
                        "help: split the condition into named predicates",
                    )
                ]
        elif ch == ")":
            depth = max(0, depth - 1)
    return []


def _expected(names: set[str] | frozenset[str]) -> str:
    shown = sorted(
        {_TERMINAL_NAMES.get(n, repr(n.lower()) if n.isupper() else repr(n)) for n in names}
    )
    if not shown:
        return ""
    if len(shown) > 12:  # 12: a behaviour's members and its closing '}' all fit
        shown = [*shown[:12], "..."]
    return "expected " + ", ".join(shown)


def _describe(token: Token) -> str:
    if token.type == "$END":
        return "end of file"
    text = str(token)
    if len(text) > 30:
        text = text[:30] + "..."
    return f"'{text}'"


def _syntax_diagnostic(exc: UnexpectedInput, text: str, file: str) -> Diagnostic:
    if isinstance(exc, UnexpectedToken) and exc.token.type == "$END":
        # point just after the last thing written, not at a line past the end
        lines = text.rstrip().split("\n")
        loc = Location.point(len(lines), len(lines[-1]) + 1)
        expected = _expected(set(exc.accepts or exc.expected))
        return error(
            "RB003",
            "unexpected end of file" + (f": {expected}" if expected else ""),
            file,
            loc,
            "help: a block may be missing its closing '}'",
        )
    if isinstance(exc, UnexpectedCharacters):
        pos = exc.pos_in_stream
        ch = text[pos] if pos is not None and 0 <= pos < len(text) else "?"
        allowed = _expected(set(exc.allowed or ()))
        return error(
            "RB002",
            f"unexpected character {ch!r}" + (f": {allowed}" if allowed else ""),
            file,
            Location.point(exc.line, exc.column),
        )
    assert isinstance(exc, UnexpectedToken)
    tok = exc.token
    end = (
        (tok.end_column or tok.column + len(str(tok)))
        if tok.end_line == tok.line
        else tok.column + 1
    )
    loc = Location(tok.line, tok.column, tok.line, end)
    if tok.type in RESERVED and "NAME" in (exc.accepts or exc.expected or ()):
        word = str(tok)
        return error(
            "RB121",
            f"'{word}' is a reserved word and cannot be a name",
            file,
            loc,
            f"help: '{word}' {RESERVED[tok.type]}; choose another name",
        )
    expected = _expected(exc.accepts or exc.expected)
    return error(
        "RB001", f"unexpected {_describe(tok)}" + (f": {expected}" if expected else ""), file, loc
    )


def parse(text: str, file: str) -> tuple[Tree | None, list[Diagnostic]]:
    """Parse ``text``; on failure return None and one syntax diagnostic."""
    diags = _nesting(text, file)
    if diags:
        return None, diags
    try:
        return parser().parse(text), []
    except UnexpectedInput as exc:
        return None, [_syntax_diagnostic(exc, text, file)]
