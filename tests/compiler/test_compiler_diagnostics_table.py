"""docs/diagnostics.md is the one table of every diagnostic code: each code used in
relbeh_dsl/ appears there, each code there is used, and the doc's sample rendering
is what the compiler really prints."""

from __future__ import annotations

import re

from comp_helpers import DIAGNOSTICS_DOC, ERRORS, ROOT

from relbeh_dsl.compiler import compile_file
from relbeh_dsl.diagnostics import render_text


def codes_in_source() -> set[str]:
    found: set[str] = set()
    for path in [*(ROOT / "relbeh_dsl").rglob("*.py"), *(ROOT / "relbeh_cli").rglob("*.py")]:
        found |= set(re.findall(r'"(RB\d{3})"', path.read_text("utf-8")))
    return found


def table_rows() -> list[tuple[str, str]]:
    return re.findall(r"^\| `(RB\d{3})` \| (\w+) \|", DIAGNOSTICS_DOC.read_text("utf-8"), re.M)


def test_every_code_in_the_source_is_in_the_table_and_back():
    in_table = {code for code, _ in table_rows()}
    source = codes_in_source()
    assert source - in_table == set(), "codes missing from docs/diagnostics.md"
    assert in_table - source == set(), "codes in docs/diagnostics.md that nothing emits"


def test_the_codes_module_lists_exactly_the_table_with_its_severities():
    from relbeh_dsl.codes import CODES

    assert {code: sev for code, (sev, _) in CODES.items()} == dict(table_rows())


def test_an_unknown_code_or_a_wrong_severity_is_refused():
    import pytest

    from relbeh_dsl.diagnostics import error, warning

    with pytest.raises(ValueError):
        error("RB999", "no such code", "x.rb")
    with pytest.raises(ValueError):
        warning("RB104", "RB104 is an error", "x.rb")


def test_each_code_appears_once_with_a_known_severity():
    rows = table_rows()
    codes = [code for code, _ in rows]
    assert len(codes) == len(set(codes))
    assert codes == sorted(codes)
    assert {sev for _, sev in rows} <= {"error", "warning", "note"}


def test_the_sample_rendering_in_the_doc_is_real():
    doc = DIAGNOSTICS_DOC.read_text("utf-8")
    sample = doc.split("```\n", 2)[1].split("```")[0].rstrip("\n")
    result = compile_file(ERRORS / "RB104_unknown_predicate.rb")
    (diag,) = result.diagnostics
    source = result.sources[diag.file].replace(
        "  # expect: RB104 help: did you mean 'has_ball'?", ""
    )
    rendered = render_text(diag, source)
    # the sample shows the diagnostic as for a file behaviours/x.rb at line 7
    body = rendered.split("\n", 1)[1]
    want = sample.split("\n", 1)[1]
    line_no = diag.location.line
    assert body.replace(f"{line_no:>4} |", "   7 |") == want
    assert rendered.split("\n", 1)[0].endswith("error[RB104]: unknown predicate 'has_bal'")
