"""Role sets in the verifier (docs/verification.md, "Role sets").

A set of fixed size is its members: behaviours/attack3.rb (kicker + receivers[2]) must
give exactly the verdicts, state counts and shortest lengths of the same commitment
written by hand with two plain roles. A set ``S[a..b]`` is checked at every size it may
form at. Two seeded bugs show the quantifiers are what make attack3 correct. All at
L = 0 (about a second each); attack3 at L = 1 is in docs/verification.md (minutes).
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from relbeh_dsl import ir
from relbeh_dsl.compiler import compile_file
from relbeh_dsl.export.promela import ASSERTED, to_promela
from relbeh_dsl.verify import CheckOptions, check_commitment
from relbeh_dsl.verify.rolesets import at_size, fixed_sizes
from relbeh_dsl.verify.spin import run_spin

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


SQUAD = HERE / "squad.rb"


def test_a_set_of_one_to_two_is_checked_at_each_size_with_role_filled_decided():
    c, vocab = _commitment(SQUAD, "squad")
    one, two = fixed_sizes(c)
    assert (one.name, one.roles) == ("squad[helpers=1]", ("lead", "helpers[1]"))
    assert two.roles == ("lead", "helpers[1]", "helpers[2]")
    assert "role_filled" not in one.model_dump_json() + two.model_dump_json()
    # 'all helpers.state == accept' at size 1 is helpers[1]'s test alone
    go = next(r for r in one.rules if r.target == "go")
    assert "helpers[2]" not in go.model_dump_json()
    for sized in (one, two):
        r = check_commitment(sized, L0, str(SQUAD), vocabulary=vocab)
        assert r.ok and r.complete, [(p.name, p.status) for p in r.properties]
    assert fixed_sizes(at_size(c, {"helpers": 2})) == [at_size(c, {"helpers": 2})]


def test_a_fixed_size_set_is_checked_as_it_stands():
    c, _ = _commitment(ROOT / "behaviours" / "attack3.rb", "attack3")
    assert fixed_sizes(c) == [c]


@pytest.mark.spin
@pytest.mark.skipif(shutil.which("spin") is None or shutil.which("gcc") is None, reason="no spin")
@pytest.mark.parametrize("size", [1, 2])
def test_spin_agrees_on_a_role_set_at_each_size(size):
    """The exported Promela model of each size: same verdicts, lengths, state count."""
    c, vocab = _commitment(SQUAD, "squad")
    sized = at_size(c, {"helpers": size})
    full = CheckOptions(loss=0, symmetry=False)  # SPIN explores every renaming
    res = check_commitment(sized, full, str(SQUAD), vocabulary=vocab)
    assert res.ok and res.complete
    run = run_spin(to_promela(sized, full), ASSERTED, opt="-O0", hash_bits=20)
    assert not run.violated and run.complete and run.states == res.states


def test_relbeh_check_reports_each_size_of_a_set(capsys):
    from relbeh_cli import main

    with pytest.raises(SystemExit) as exc:
        main(["check", str(SQUAD), "--loss", "0", "--output-format", "json"])
    out = json.loads(capsys.readouterr().out)
    assert exc.value.code == 0 and out["ok"] is True
    names = [r["commitment"] for r in out["results"]]
    assert names == ["squad[helpers=1]", "squad[helpers=2]"]
