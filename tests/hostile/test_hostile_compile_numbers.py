"""Numbers in ``.rb`` files are finite and bounded when compiled (issue 10, hostile
input): ``1e400`` reads as infinity, and it used to reach the IR, caught only where IR
JSON is loaded. Now every literal larger than 1e9 as written is RB153 at compile time,
on its own line, in ``validate`` and ``compile`` alike, and no infinity reaches the IR.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from hostile_cli_helpers import ROOT, no_crash, relbeh, strict_json

from relbeh_dsl.compiler import compile_source

PASS = (ROOT / "behaviours" / "pass.rb").read_text("utf-8")


def _with(old: str, new: str) -> str:
    assert old in PASS
    return PASS.replace(old, new, 1)


CASES = {
    "param": _with("contact.timeout = 1.5s", "contact.timeout = 1e400s"),
    "negative": _with("contact.timeout = 1.5s", "contact.timeout = -1e400s"),
    "just too large": _with("contact.timeout = 1.5s", "contact.timeout = 1.000001e9s"),
    "condition": _with("has_ball and on_own_half", "has_ball and ball_distance < 1e999m"),
    "primitive argument": _with("receiver: standBy,  ", "receiver: goTo(point(1e400m, 0m)),"),
}


def _line_of(text: str, needle: str) -> int:
    return next(i for i, line in enumerate(text.split("\n"), 1) if needle in line)


@pytest.mark.parametrize("case", CASES, ids=str)
def test_an_out_of_range_number_is_rb153_on_its_line(case):
    text = CASES[case]
    for to_ir in (False, True):
        res = compile_source(text, "m.rb", base_dir=ROOT / "behaviours", to_ir=to_ir)
        codes = [(d.code, d.location.line) for d in res.diagnostics if d.location]
        needle = next(w for w in ("1e400", "-1e400", "1.000001e9", "1e999") if w in text)
        assert ("RB153", _line_of(text, needle)) in codes, res.diagnostics
        assert not res.ok


def test_the_largest_number_allowed_compiles_to_a_finite_ir():
    text = _with("contact.timeout = 1.5s", "contact.timeout = 1e9s")
    res = compile_source(text, "m.rb", base_dir=ROOT / "behaviours")
    assert res.ok, res.diagnostics
    assert res.module is not None and res.module.commitments[0].params.contact_timeout == 1e9


def test_the_command_line_reports_it_with_exit_1_and_strict_json(tmp_path: Path):
    (tmp_path / "relbeh.toml").write_text("", encoding="utf-8")
    (tmp_path / "huge.rb").write_text(CASES["param"], encoding="utf-8")
    for command in ("validate", "compile"):
        res = relbeh(command, "huge.rb", "--output-format", "json", cwd=tmp_path)
        no_crash(res)
        doc = strict_json(res.stdout)
        assert res.returncode == 1 and doc["ok"] is False
        assert [d["code"] for d in doc["diagnostics"]] == ["RB153"]
        assert doc["diagnostics"][0]["line"] == _line_of(CASES["param"], "1e400")
