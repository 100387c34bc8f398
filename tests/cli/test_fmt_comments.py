"""`relbeh fmt` keeps every comment where the author put it, including at block ends."""

from __future__ import annotations

from relbeh_dsl.build import build
from relbeh_dsl.fmt import format_file
from relbeh_dsl.parse import comments, parse


def fmt(src: str) -> str:
    tree, diags = parse(src, "x.rb")
    assert tree is not None, diags
    syn, diags = build(tree, "x.rb", comments(src))
    assert not diags
    return format_file(syn, src)


def test_comment_closing_a_block_stays_inside_it() -> None:
    src = (
        "behaviour x {\n"
        "  switch {\n"
        "    a when b\n"
        "    # the last word of the switch block\n"
        "  }\n"
        "\n"
        "  table {\n"
        "    states: a\n"
        "    r: standBy\n"
        "    # the last word of the table\n"
        "  }\n"
        "}\n"
    )
    out = fmt(src)
    lines = out.splitlines()
    i = lines.index("    # the last word of the switch block")
    assert lines[i + 1] == "  }"
    assert "    # the last word of the table" in lines
    assert fmt(out) == out


def test_trailing_and_leading_comments_survive_a_round_trip() -> None:
    src = (
        "# file header\n"
        "\n"
        "behaviour x {  # the behaviour\n"
        "  roles a, b  # two roles\n"
        "  # before the initiator\n"
        "  initiator a\n"
        "}\n"
    )
    out = fmt(src)
    for text in ("# file header", "# the behaviour", "# two roles", "# before the initiator"):
        assert text in out
    assert out.index("# before the initiator") < out.index("initiator a")
    assert fmt(out) == out
