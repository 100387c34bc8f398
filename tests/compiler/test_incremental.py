"""The item-by-item parser an editor uses must give exactly the whole-file compile."""

from __future__ import annotations

from pathlib import Path

from hypothesis import given, settings
from hypothesis import strategies as st

from relbeh_dsl.compiler import compile_source
from relbeh_dsl.incremental import ItemParser, pieces

ROOT = Path(__file__).resolve().parents[2]
FILES = sorted((ROOT / "behaviours").glob("*.rb"))
PASS = (ROOT / "behaviours" / "pass.rb").read_text(encoding="utf-8")
#: three behaviours, an import, a policy and a vocabulary: several pieces
MANY = (
    'import "pass.rb"\n'
    + PASS.replace("behaviour pass", "behaviour one")
    + "\n"
    + (ROOT / "behaviours" / "soccer_policies.rb").read_text(encoding="utf-8")
    + "\n"
    + PASS.replace("behaviour pass", "behaviour two")
)


def _same(text: str, parser: ItemParser) -> None:
    base = ROOT / "behaviours"
    whole = compile_source(text, str(base / "x.rb"), base_dir=base)
    items = compile_source(text, str(base / "x.rb"), base_dir=base, parser=parser)
    assert items.diagnostics == whole.diagnostics
    assert items.syntax == whole.syntax
    assert items.module == whole.module


def test_every_shipped_file_compiles_the_same():
    parser = ItemParser()
    for f in FILES:
        _same(f.read_text(encoding="utf-8"), parser)


def test_pieces_cut_before_items_only_at_depth_zero():
    cut = pieces(MANY)
    assert "".join(p[2] for p in cut) == MANY
    assert [p[2].split(None, 1)[0] for p in cut][:2] == ["import", "behaviour"]
    assert len(cut) >= 4
    for line, offset, text in cut:
        assert MANY[offset:].startswith(text)
        assert MANY.count("\n", 0, offset) + 1 == line
    # a keyword inside braces or a string does not cut
    tricky = 'behaviour b {\nbehaviour "x {"\n}\nuse soccer\n'
    assert [p[2] for p in pieces(tricky)] == ['behaviour b {\nbehaviour "x {"\n}\n', "use soccer\n"]


def test_edits_reparse_only_the_item_they_touch():
    parser = ItemParser()
    _same(MANY, parser)
    parsed = parser.parsed
    edited = MANY.replace("has_ball and on_own_half", "has_bal and\n\n on_own_half", 1)
    _same(edited, parser)
    assert parser.parsed == parsed + 1  # the other items moved, not reparsed
    _same(MANY, parser)
    assert parser.parsed == parsed + 1


@settings(max_examples=25, deadline=None)
@given(
    at=st.integers(0, len(MANY)),
    cut=st.integers(0, 12),
    insert=st.sampled_from(["", "\n", "}", "{", "behaviour", "\nbehaviour x {\n", '"', "#", "x"]),
)
def test_any_edit_compiles_the_same(at, cut, insert):
    """Inserting or deleting text anywhere: the same diagnostics, syntax and IR."""
    parser = ItemParser()
    _same(MANY, parser)
    _same(MANY[:at] + insert + MANY[at + cut :], parser)
