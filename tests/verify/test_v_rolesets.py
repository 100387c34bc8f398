"""Role sets in the verifier (docs/verification.md, "Role sets").

A set of fixed size is its members: behaviours/attack3.rb (kicker + receivers[2]) must
give exactly the verdicts, state counts and shortest lengths of the same commitment
written by hand with two plain roles. A set ``S[a..b]`` is checked at every size it may
form at. Two seeded bugs show the quantifiers are what make attack3 correct. All at
L = 0 (about a second each); attack3 at L = 1 is in docs/verification.md (minutes).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from relbeh_dsl import ir
from relbeh_dsl.compiler import compile_file, compile_source
from relbeh_dsl.verify import CheckOptions, check_commitment
from relbeh_dsl.verify.rolesets import at_size, fixed_sizes

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).with_name("rolesets")
L0 = CheckOptions(loss=0)


def _commitment(path: Path, name: str) -> tuple[ir.Commitment, ir.Vocabulary]:
    res = compile_file(path)
    assert res.ok, [d.message for d in res.diagnostics]
    return res.module.commitment(name), res.module.vocabulary


def _check(path: Path, name: str):
    c, vocab = _commitment(path, name)
    return check_commitment(c, L0, str(path), vocabulary=vocab)


def _summary(res):
    return (
        res.states,
        res.transitions,
        res.depth,
        tuple((p.name, p.status, p.length) for p in res.properties),
    )


def test_attack3_proves_at_l0_and_equals_its_hand_expansion_into_plain_roles():
    sets = _check(ROOT / "behaviours" / "attack3.rb", "attack3")
    plain = _check(HERE / "attack3_plain_roles.rb", "attack3_plain_roles")
    assert sets.ok and sets.complete
    assert _summary(sets) == _summary(plain)


@pytest.mark.parametrize(
    ("fixture", "prop", "length"),
    [("attack3_conflict", "completeness", 13), ("attack3_local", "agreement", 14)],
)
def test_seeded_bugs_are_refuted_with_their_shortest_counterexample(fixture, prop, length):
    res = _check(HERE / f"{fixture}.rb", fixture)
    p = res.prop(prop)
    assert (p.status, p.length) == ("violated", length), p


SQUAD = """
behaviour squad {
  roles lead, helpers[1..2]
  initiator lead
  setup {
    request when has_ball
    accept when lead.state == request and not has_ball
  }
  loop {
    go after accept
  }
  switch {
    go when me == lead and all helpers.state == accept
    done from go when me == helpers and succeeded
    failed from * when failed
  }
  tiebreak failed
  table {
    states:  go
    lead:    standBy
    helpers: intercept
  }
}
"""


def test_a_set_of_one_to_two_is_checked_at_each_size_with_role_filled_decided():
    res = compile_source(SQUAD, "squad.rb")
    assert res.ok
    c = res.module.commitments[0]
    one, two = fixed_sizes(c)
    assert (one.name, one.roles) == ("squad[helpers=1]", ("lead", "helpers[1]"))
    assert two.roles == ("lead", "helpers[1]", "helpers[2]")
    assert "role_filled" not in one.model_dump_json() + two.model_dump_json()
    # 'all helpers.state == accept' at size 1 is helpers[1]'s test alone
    go = next(r for r in one.rules if r.target == "go")
    assert "helpers[2]" not in go.model_dump_json()
    for sized in (one, two):
        r = check_commitment(sized, L0, "squad.rb", vocabulary=res.module.vocabulary)
        assert r.ok and r.complete, [(p.name, p.status) for p in r.properties]
    assert fixed_sizes(at_size(c, {"helpers": 2})) == [at_size(c, {"helpers": 2})]


def test_a_fixed_size_set_is_checked_as_it_stands():
    c, _ = _commitment(ROOT / "behaviours" / "attack3.rb", "attack3")
    assert fixed_sizes(c) == [c]
