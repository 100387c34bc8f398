"""Repeatable phases, barriers and rule priority in the compiler (issue 12): what the IR
says, the diagnostics' help leading somewhere that compiles, fmt round trips, variants,
and compile cost on a long file that uses all three."""

from __future__ import annotations

import time

import pytest
from comp_helpers import BEHAVIOURS, ERRORS, MINIMAL

from relbeh_dsl import ir
from relbeh_dsl.compiler import compile_file, compile_source
from relbeh_dsl.fmt import format_file

CARRY = BEHAVIOURS / "carry.rb"


def _compile(text: str):
    res = compile_source(text, "t.rb")
    return res, [(d.code, d.location.line if d.location else None) for d in res.diagnostics]


def test_carry_lowers_back_edges_barriers_and_priorities():
    res = compile_file(CARRY)
    assert res.ok and not res.diagnostics, [d.message for d in res.diagnostics]
    c = res.module.commitment("carry")
    assert res.module.ir_version == ir.IR_VERSION == "1.4"
    assert c.state("carrying").again == ("resting",)
    assert c.back_edges() == {("resting", "carrying")}
    bars = c.barriers()
    assert [b.condition for b in bars] == [
        ir.BehaviourEnded(status="success", primitive="lift"),
        ir.PredicateCall(name="rested"),
        ir.BehaviourEnded(status="success", primitive="putDown"),
    ]
    assert all(b.roles == () for b in bars)
    prio = {r.id: r.priority for r in c.rules}
    assert prio["carry.failed.1"] == 2 and prio["carry.lowering.1"] == 1
    assert prio["carry.resting.1"] == 0
    # a rule without 'from' into a repeated state leaves from forward and back edges
    resting = next(r for r in c.rules if r.id == "carry.carrying.2")
    assert resting.sources == ("resting",)


def test_rb164_help_leads_to_a_file_that_compiles():
    src = (ERRORS / "RB164_undeclared_edge.rb").read_text()
    res, codes = _compile(src)
    (d,) = res.diagnostics
    assert d.code == "RB164" and any("go again after shoot" in n for n in d.notes)
    fixed = src.replace("    shoot after go\n", "    shoot after go\n    go again after shoot\n")
    res, codes = _compile(fixed)
    assert res.ok and codes == [], codes


def test_rb162_help_names_the_again_declaration_and_it_compiles():
    src = (ERRORS / "RB162_cycle.rb").read_text()
    res, _ = _compile(src)
    (d,) = res.diagnostics
    assert d.code == "RB162" and any("'go again after back'" in n for n in d.notes)
    fixed = src.replace("go after accept, back", "go after accept\n    go again after back")
    res, codes = _compile(fixed)
    assert res.ok and codes == [], codes


def test_named_barrier_roles_and_every_role_written_out_are_one_barrier():
    text = MINIMAL.replace(
        "    failed from *",
        "    done from go when all[kicker, receiver] has_ball\n"
        "    done from go when all has_ball and ball_visible\n"
        "    failed from go when all[receiver] ball_visible\n"
        "    failed from *",
    )
    res, codes = _compile(text)
    assert res.ok, codes
    (c,) = res.module.commitments
    bars = c.barriers()
    assert [b.roles for b in bars] == [(), ("receiver",)]


@pytest.mark.parametrize(
    "rule, code",
    [
        ("done from go when all[kiker] has_ball", "RB101"),
        ("done from go when all[receiver, receiver] has_ball", "RB120"),
        ("done from go when all all has_ball", "RB173"),
        ("done from go priority 2s when has_ball", "RB174"),
        ("done from go priority 1001 when has_ball", "RB174"),
    ],
)
def test_barrier_and_priority_mistakes(rule, code):
    _res, codes = _compile(MINIMAL.replace("    failed from *", f"    {rule}\n    failed from *"))
    assert [c for c, _ in codes] == [code], codes


def _fmt(text: str) -> str:
    res = compile_source(text, "t.rb")
    assert res.syntax is not None
    return format_file(res.syntax, text)


@pytest.mark.parametrize(
    "written, canonical",
    [
        ("all (has_ball and ball_visible)", "all (has_ball and ball_visible)"),
        ("all[receiver]   has_ball", "all[receiver] has_ball"),
        ("(all has_ball) and ball_visible", "all has_ball and ball_visible"),
        ("all has_ball or ball_visible", "all has_ball or ball_visible"),
        ("all not has_ball", "all not has_ball"),
    ],
)
def test_fmt_barrier_keeps_its_meaning(written, canonical):
    text = MINIMAL.replace(
        "    failed from *", f"    done from go when {written}\n    failed from *"
    )
    out = _fmt(text)
    assert f"done from go when {canonical}\n" in out
    assert _fmt(out) == out
    before = compile_source(text, "t.rb").module.commitments[0].rules
    after = compile_source(out, "t.rb").module.commitments[0].rules
    assert [r.condition for r in before] == [r.condition for r in after]


def test_fmt_round_trips_the_carry_example():
    text = CARRY.read_text()
    assert _fmt(text) == text  # shipped in the canonical layout
    squashed = " ".join(line.split("#")[0] for line in text.splitlines())
    out = _fmt(squashed)
    a = compile_source(squashed, "t.rb").module
    b = compile_source(out, "t.rb").module
    assert _nospans(a) == _nospans(b)


def _nospans(m):
    import json

    def strip(x):
        if isinstance(x, dict):
            return {k: strip(v) for k, v in x.items() if k != "span"}
        if isinstance(x, list):
            return [strip(v) for v in x]
        return x

    return json.loads(json.dumps(strip(m.model_dump(exclude={"source"}, mode="json"))))


def test_variant_overrides_again_separately_from_the_forward_declaration():
    text = CARRY.read_text() + (
        "\nbehaviour carry2 extends carry {\n"
        "  loop {\n    carrying again after resting, carrying\n  }\n"
        "  switch {\n    carrying from lifting when all succeeded(lift)\n"
        "    carrying from resting, carrying when all rested\n  }\n}\n"
    )
    res, codes = _compile(text)
    assert res.ok, codes
    c2 = res.module.commitment("carry2")
    assert c2.state("carrying").predecessors == ("lifting",)
    assert c2.state("carrying").again == ("resting", "carrying")


def _long_file(lines: int) -> str:
    """A carry-like file of about ``lines`` lines: behaviours with every new feature."""
    body = CARRY.read_text().split("behaviour carry {", 1)
    vocab, behaviour = body[0], "behaviour carry {" + body[1]
    n = max(1, (lines - vocab.count("\n")) // behaviour.count("\n"))
    copies = [behaviour.replace("behaviour carry {", f"behaviour carry{i} {{") for i in range(n)]
    return vocab + "\n".join(copies)


def test_a_thousand_line_file_with_phases_compiles_in_under_100ms():
    text = _long_file(1000)
    assert 950 <= text.count("\n") <= 1100
    res = compile_source(text, "long.rb")
    assert res.ok, [d.message for d in res.diagnostics][:3]
    best = min(_cpu(lambda: compile_source(text, "long.rb")) for _ in range(3))
    assert best < 0.100, best


def _cpu(fn) -> float:
    t0 = time.process_time()
    fn()
    return time.process_time() - t0
