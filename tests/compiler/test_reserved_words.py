"""Reserved words (issue 12): ``again``, ``all`` and ``priority`` are never a name, and
say so (RB121 with a help line and a caret under the word) wherever a name is written;
a name that only starts with a keyword (``allowed``, ``true_north``) is an ordinary
name, in a condition too (the keyword matches only a whole word)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from relbeh_dsl.compiler import compile_source

ROOT = Path(__file__).resolve().parents[2]
CARRY = (ROOT / "behaviours" / "carry.rb").read_text(encoding="utf-8")


def _renamed(old: str, new: str) -> str:
    return re.sub(rf"\b{old}\b", new, CARRY)


#: (name in carry.rb, what it is)
PLACES = [
    ("resting", "a loop state"),
    ("back", "a role"),
    ("tired", "a predicate"),
    ("load_goal", "a symbol"),
    ("lift", "a primitive"),
]


@pytest.mark.parametrize("word", ["again", "all", "priority"])
@pytest.mark.parametrize("old,what", PLACES, ids=[w for _, w in PLACES])
def test_a_reserved_word_as_a_name_is_rb121(word, old, what):
    text = _renamed(old, word)
    res = compile_source(text, "carry.rb", base_dir=ROOT / "behaviours")
    (d,) = res.diagnostics
    assert d.code == "RB121", (what, d.code, d.message)
    assert d.message == f"'{word}' is a reserved word and cannot be a name"
    assert any(n.startswith(f"help: '{word}' ") for n in d.notes)
    line = text.split("\n")[d.location.line - 1]
    assert line[d.location.column - 1 : d.location.end_column - 1] == word  # the caret


@pytest.mark.parametrize(
    "name", ["allowed", "again_soon", "priority_high", "true_north", "requested"]
)
def test_a_name_that_starts_with_a_keyword_is_a_name(name):
    res = compile_source(_renamed("tired", name), "carry.rb", base_dir=ROOT / "behaviours")
    assert res.ok, [(d.code, d.message) for d in res.diagnostics]
