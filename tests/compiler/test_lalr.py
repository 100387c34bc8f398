"""The shipped parser (``relbeh_dsl.lalr`` over the generated ``parse_tables``) against
Lark's own LALR parser of the same grammar and options.

The tables are generated at build time so that no process imports Lark (issue 10 §5);
these tests hold that it changes nothing: the tables are what the current grammar and
Lark give, and both parsers agree -- tree, every position, every token type, and on
failure the error, its position and what was expected and accepted -- on every shipped
and fixture file, on prefixes and mutations of them, and on programs generated from
the grammar.
"""

from __future__ import annotations

import random
from pathlib import Path
from typing import Any

import lark
import pytest
from comp_helpers import ROOT
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.lark import from_lark

from relbeh_dsl import generate, lalr
from relbeh_dsl.grammar import LARK_OPTIONS, grammar_text

LARK = lark.Lark(grammar_text(), **LARK_OPTIONS)
OURS = lalr.Parser()
FILES = sorted(
    {
        *ROOT.glob("behaviours/*.rb"),
        *ROOT.glob("examples/**/*.rb"),
        *ROOT.glob("tests/errors/*.rb"),
        *ROOT.glob("relbeh_dsl/vocabularies/*.rb"),
    }
)
#: what mutations insert: unicode digits and letters, quotes, comments, line ends,
#: braces, operators, numbers with exponents, keywords
INSERTS = [
    "é",
    "\u0663",
    '"',
    "#",
    "\n",
    "{",
    "}",
    "(",
    ")",
    "==",
    "1e5s",
    "all",
    "x.y",
    " none ",
    "\t",
    "\r",
]


def _tree(x: Any, tree: type, token: type) -> Any:
    if isinstance(x, tree):
        m = x.meta
        where = (
            None
            if m.empty
            else (m.line, m.column, m.end_line, m.end_column, m.start_pos, m.end_pos)
        )
        return ("tree", x.data, tuple(_tree(c, tree, token) for c in x.children), where)
    if isinstance(x, token):
        return (
            "token",
            x.type,
            str(x),
            x.start_pos,
            x.line,
            x.column,
            x.end_line,
            x.end_column,
            x.end_pos,
        )
    assert x is None
    return None


def _error(e: Any) -> dict[str, Any]:
    out = {"line": e.line, "column": e.column, "pos": e.pos_in_stream}
    if hasattr(e, "allowed"):
        out["allowed"] = set(e.allowed or ())
    if hasattr(e, "token"):
        t = e.token
        out["token"] = (t.type, str(t), t.line, t.column, t.end_line, t.end_column, t.start_pos)
        out["expected"] = set(e.expected)
        out["accepts"] = set(e.accepts or ())
    return out


def outcome_of_lark(text: str) -> tuple[str, Any]:
    try:
        return "tree", _tree(LARK.parse(text), lark.Tree, lark.Token)
    except lark.exceptions.UnexpectedCharacters as e:
        return "characters", _error(e)
    except lark.exceptions.UnexpectedToken as e:
        return "token", _error(e)


def outcome_of_ours(text: str) -> tuple[str, Any]:
    try:
        return "tree", _tree(OURS.parse(text), lalr.Tree, lalr.Token)
    except lalr.UnexpectedCharacters as e:
        return "characters", _error(e)
    except lalr.UnexpectedToken as e:
        return "token", _error(e)


def test_the_tables_are_generated_from_the_current_grammar():
    path = Path(generate.__file__).with_name("parse_tables.py")
    assert path.read_text("utf-8") == generate.parse_tables_source(), (
        "run python -m relbeh_dsl.generate"
    )


def _texts(path: Path) -> list[str]:
    try:
        text = path.read_text("utf-8")
    except UnicodeDecodeError:  # the non-UTF-8 fixture never reaches a parser
        return []
    rnd = random.Random(path.name)  # the same mutations on every run
    texts = [text, "", " \n"]
    texts += [text[:i] for i in range(0, len(text), 41)]
    for _ in range(20):
        i, j = rnd.randrange(len(text) + 1), rnd.randrange(len(text) + 1)
        texts.append(text[:i] + text[j : j + rnd.randrange(6)] + text[i:])
        texts.append(text[:i] + rnd.choice(INSERTS) + text[i:])
        texts.append(text[:i] + text[i + rnd.randrange(1, 4) :])
    return texts


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_both_parsers_agree_on_each_file_its_prefixes_and_mutations(path):
    for text in _texts(path):
        assert outcome_of_ours(text) == outcome_of_lark(text), repr(text)


PROGRAMS = from_lark(
    LARK,
    explicit={
        "NAME": st.from_regex(r"\A[a-z_][a-z0-9_]{0,6}\Z"),
        "QTY": st.sampled_from(["0", "1", "0.4s", "1.5s", "5", "2m", "-1", "1e3ms", ".5m/s"]),
        "STRING": st.sampled_from(['"pass.rb"', '"x"', '""', '"a \\" b"', '"\\\\"']),
        "WS": st.sampled_from([" ", "\n", "  \n  ", "\t"]),
        "COMMENT": st.sampled_from(["# c\n", "#\n", '# { ( " \n']),
    },
)


@settings(
    max_examples=50,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(PROGRAMS, st.integers(min_value=0, max_value=10**6))
def test_both_parsers_agree_on_generated_programs_and_their_cuts(program, cut):
    assert outcome_of_ours(program) == outcome_of_lark(program)
    i = cut % (len(program) + 1)
    assert outcome_of_ours(program[:i]) == outcome_of_lark(program[:i])
