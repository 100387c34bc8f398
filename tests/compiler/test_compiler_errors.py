"""The error fixtures in tests/errors/: each broken file names, on the offending line,
the diagnostic it must produce (``# expect: RB123``, optionally followed by text a note
must contain, e.g. a did-you-mean). Every fixture must produce exactly the expected
(code, line) pairs for its own file — one problem each, no cascade — and every code the
compiler can emit has at least one fixture (the two exceptions are tested elsewhere:
RB000 is the CLI's unreadable path; RB165 is a defence the lowering makes unreachable).
"""

from __future__ import annotations

import re

import pytest
from comp_helpers import ERRORS, EXPECT, ROOT

from relbeh_dsl.compiler import compile_file
from relbeh_dsl.diagnostics import Severity

FIXTURES = sorted(ERRORS.glob("*.rb"))
#: codes whose absence from tests/errors/ is deliberate (see the module docstring)
NOT_A_FIXTURE = {"RB000", "RB165"}


def expectations(path) -> list[tuple[str, int, str]]:
    out = []
    for lineno, line in enumerate(path.read_bytes().split(b"\n"), start=1):
        m = EXPECT.search(line)
        if m:
            note = m.group(2).decode("utf-8", "replace")
            note = "" if note.startswith("(") else note  # '(...)' is a remark, not a note
            out.append((m.group(1).decode(), lineno, note))
    return out


def severity_table() -> dict[str, str]:
    from comp_helpers import DIAGNOSTICS_DOC

    rows = re.findall(r"^\| `(RB\d{3})` \| (\w+) \|", DIAGNOSTICS_DOC.read_text(), re.M)
    return dict(rows)


@pytest.mark.parametrize("path", FIXTURES, ids=[p.stem for p in FIXTURES])
def test_fixture_gives_exactly_its_expected_diagnostic(path):
    expected = expectations(path)
    assert expected, f"{path.name} has no '# expect: RBxxx' comment"
    assert path.stem.startswith(expected[0][0]), "the file name starts with its code"
    result = compile_file(path.relative_to(ROOT) if path.is_relative_to(ROOT) else path)
    mine = [d for d in result.diagnostics if d.file.endswith(path.name)]
    got = sorted({(d.code, d.location.line if d.location else None) for d in mine})
    assert got == sorted({(c, line) for c, line, _ in expected}), [
        (d.code, d.location, d.message) for d in result.diagnostics
    ]
    for code, line, note in expected:
        if note:
            notes = [
                n
                for d in mine
                if d.code == code and d.location and d.location.line == line
                for n in d.notes
            ]
            assert any(note in n for n in notes), (note, notes)
    assert not result.ok or all(d.severity is Severity.WARNING for d in result.diagnostics)


@pytest.mark.parametrize("path", FIXTURES, ids=[p.stem for p in FIXTURES])
def test_fixture_severity_matches_the_table(path):
    table = severity_table()
    result = compile_file(path)
    for d in result.diagnostics:
        assert table.get(d.code) == d.severity.value, (d.code, d.severity)


def test_every_code_has_a_fixture():
    src = "\n".join(
        p.read_text() for d in ("relbeh_dsl", "relbeh_cli") for p in (ROOT / d).rglob("*.py")
    )
    used = set(re.findall(r'"(RB[0-5]\d\d)"', src))
    covered = {p.name[:5] for p in FIXTURES}
    assert used - covered == NOT_A_FIXTURE


def test_error_columns_point_into_the_line():
    """Each fixture's diagnostic column lies within (or just after) its source line."""
    for path in FIXTURES:
        result = compile_file(path)
        lines = path.read_bytes().split(b"\n")
        for d in result.diagnostics:
            if d.location is None or not d.file.endswith(path.name):
                continue
            text = lines[d.location.line - 1].decode("utf-8", "replace")
            assert 1 <= d.location.column <= len(text) + 1, (path.name, d.code, d.location)


def _firsthome():
    from comp_helpers import BEHAVIOURS

    result = compile_file(BEHAVIOURS / "firsthome.rb")
    assert result.ok
    (c,) = result.module.commitments
    return c


def test_rb165_a_rule_between_parallel_alternatives_on_hand_built_ir():
    """RB165 cannot be written in source (RB162/RB164 reject it first), so the check
    is tested on IR built by hand: the defence holds if an IR arrives from elsewhere."""
    from relbeh_dsl import ir
    from relbeh_dsl.check import check_graph

    c = _firsthome()
    assert "waiting2" in c.state("waiting1").alternatives
    assert [d.code for d in check_graph(c, "f.rb")] == []
    rule = ir.SwitchRule(
        id="x", target="waiting2", sources=("waiting1",), condition=ir.BoolConst(value=True)
    )
    bad = c.model_copy(update={"rules": (*c.rules, rule)})
    diags = check_graph(bad, "f.rb")
    assert [d.code for d in diags] == ["RB165"]
    assert "parallel alternative 'waiting2'" in diags[0].message


def test_rb165_one_alternative_after_the_other_on_hand_built_ir():
    from relbeh_dsl.check import check_graph

    c = _firsthome()
    states = tuple(
        st.model_copy(update={"predecessors": (*st.predecessors, "waiting1")})
        if st.name == "waiting2"
        else st
        for st in c.states
    )
    diags = check_graph(c.model_copy(update={"states": states}), "f.rb")
    assert "RB165" in [d.code for d in diags]
    assert any("comes after 'waiting1'" in d.message for d in diags)


@pytest.mark.parametrize("path", FIXTURES, ids=[p.stem for p in FIXTURES])
def test_fmt_of_a_broken_file_keeps_its_diagnostics(path):
    """fmt formats any file that builds (only syntax and structure must be sound):
    the formatted text must report the same codes, and be a fixed point."""
    from relbeh_dsl.build import build
    from relbeh_dsl.compiler import compile_source
    from relbeh_dsl.fmt import format_file
    from relbeh_dsl.parse import comments, decode, parse

    text, diags = decode(path.read_bytes(), path.name)
    tree = None
    if text is not None:
        tree, diags = parse(text, path.name)
    if tree is None:  # not UTF-8, a syntax error or a reserved word: fmt changes nothing
        parse_codes = ("RB001", "RB002", "RB003", "RB004", "RB005", "RB121")
        assert [d.code for d in diags] in [[c] for c in parse_codes]
        return
    syn, diags = build(tree, path.name, comments(text))
    if diags:  # a structural error (nesting, a section twice): fmt refuses too
        assert {d.code for d in diags} <= {"RB005", "RB120"}
        return
    formatted = format_file(syn, text)

    def codes(t: str) -> list[str]:
        return sorted(d.code for d in compile_source(t, path.name, base_dir=ERRORS).diagnostics)

    assert codes(formatted) == codes(text), formatted
    again = format_file(compile_source(formatted, path.name, base_dir=ERRORS).syntax, formatted)
    assert again == formatted
