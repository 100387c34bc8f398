"""Role sets in the compiler (issue 13): what the IR says of ``roles kicker,
receivers[1..3]`` and of the quantifiers over a set, fmt's canonical bounds, variants,
and hostile bounds. The diagnostics have their fixtures in tests/errors/RB193-RB196."""

from __future__ import annotations

import pytest
from comp_helpers import BEHAVIOURS

from relbeh_dsl import ir
from relbeh_dsl.build import build
from relbeh_dsl.compiler import compile_file, compile_source
from relbeh_dsl.export.json_ir import module_json
from relbeh_dsl.fmt import format_file
from relbeh_dsl.parse import parse

SETS = """
behaviour attack {
  roles kicker, receivers[1..3]
  initiator kicker
  setup {
    request when has_ball
    accept when kicker.state == request and not has_ball
  }
  loop {
    go after accept
  }
  switch {
    go when me == kicker and all receivers.state == accept and any receivers.state != go
    done from go when me == receivers and succeeded
    failed from go when any[receivers] failed(intercept)
  }
  table {
    states:    go
    kicker:    standBy
    receivers: intercept
  }
}
"""
MEMBERS = ("receivers[1]", "receivers[2]", "receivers[3]")


def _commitment(text: str) -> ir.Commitment:
    res = compile_source(text, "t.rb")
    assert res.ok, [(d.code, d.message) for d in res.diagnostics]
    return res.module.commitments[0]


def test_a_set_lowers_to_its_members_with_required_and_optional_ones():
    c = _commitment(SETS)
    assert c.roles == ("kicker", *MEMBERS)
    assert c.role_sets == (ir.RoleSet(name="receivers", low=1, high=3, members=MEMBERS),)
    assert {t.role for t in c.table} == {"kicker", *MEMBERS}
    assert all(t.primitive.name == "intercept" for t in c.table if t.role in MEMBERS)


def test_quantifiers_skip_absent_optional_members_and_any_is_the_barrier_dual():
    c = _commitment(SETS)
    go = next(r for r in c.rules if r.target == "go").condition
    _, all_accept, any_not_go = go.args
    first, second, third = all_accept.args
    assert first == ir.StateIs(role="receivers[1]", states=("accept",))  # required
    filled = ir.RoleFilled(role="receivers[2]")
    assert second == ir.Or(
        args=(ir.Not(arg=filled), ir.StateIs(role="receivers[2]", states=("accept",)))
    )
    assert third.args[0] == ir.Not(arg=ir.RoleFilled(role="receivers[3]"))
    assert any_not_go.kind == "or" and any_not_go.args[1].args[0] == filled
    member = next(r for r in c.rules if r.target == "done").condition.args[0]
    assert member == ir.Or(args=tuple(ir.RoleIs(role=m) for m in MEMBERS))
    (bar,) = c.barriers()
    assert (bar.quantifier, bar.roles) == ("any", MEMBERS)
    assert bar.condition == ir.BehaviourEnded(status="failure", primitive="intercept")


def test_fmt_writes_canonical_bounds_and_round_trips():
    text = SETS.replace("receivers[1..3]", "receivers[ 01 .. 3 ]").replace(
        "any[receivers]", "any [receivers]"
    )
    out = format_file(*_built(text))
    assert "roles kicker, receivers[1..3]" in out and "any[receivers] failed" in out
    assert _ir(out) == _ir(SETS)
    assert "receivers[2]" in format_file(*_built(SETS.replace("[1..3]", "[2..2]")))


def _ir(text: str) -> str:
    res = compile_source(text, "t.rb")
    assert res.ok
    return module_json(res.module, spans=False)


def _built(text: str):
    tree, _ = parse(text, "t.rb")
    syn, _ = build(tree, "t.rb")
    return syn, text


def test_a_variant_inherits_the_set_and_may_resize_it():
    base = SETS
    resized = (
        base
        + """
behaviour attack2 extends attack {
  roles kicker, receivers[2]
}
"""
    )
    res = compile_source(resized, "t.rb")
    assert res.ok, [d.message for d in res.diagnostics]
    v = res.module.commitment("attack2")
    assert v.roles == ("kicker", "receivers[1]", "receivers[2]")
    assert v.role_sets[0].low == v.role_sets[0].high == 2
    assert "role_filled" not in v.model_dump_json()  # every member required


@pytest.mark.parametrize("bound", ["9" * 5000, "1..9" + "9" * 5000])
def test_a_hostile_bound_is_a_diagnostic_not_a_crash(bound):
    res = compile_source(SETS.replace("[1..3]", f"[{bound}]"), "t.rb")
    assert [d.code for d in res.diagnostics] == ["RB194"]


def test_the_shipped_attack_compiles_clean():
    res = compile_file(BEHAVIOURS / "attack3.rb")
    assert res.ok and not res.diagnostics
