"""Verdicts on the shipped behaviours, the thesis' own rules and the seeded bugs."""

from __future__ import annotations

from pathlib import Path

import pytest
from v_fixtures import firsthome, simple_pass
from v_helpers import BUG_EXPECT, BUGS, ROOT, SHIPPED, checked, commitment_of

from relbeh_dsl.compiler import compile_file
from relbeh_dsl.verify import CheckOptions, check_commitment, tolerance
from relbeh_dsl.verify.properties import REPORTED

ENVIRONMENTS = [
    CheckOptions(loss=0),
    CheckOptions(loss=2),
    CheckOptions(loss=1, dup=True, reorder=True),
    CheckOptions(loss=1, crash=True),
]


@pytest.mark.parametrize("name", sorted(SHIPPED))
@pytest.mark.parametrize(
    "opts", ENVIRONMENTS, ids=lambda o: f"L{o.loss}{'d' * o.delay}{'c' * o.crash}"
)
def test_shipped_behaviours_are_proved(name, opts):
    res = checked(SHIPPED[name], opts)
    assert res.complete
    assert not res.violated, [p.message for p in res.violated]
    assert {p.name for p in res.properties} == set(REPORTED)


@pytest.mark.parametrize("name", sorted(SHIPPED))
def test_shipped_behaviours_survive_every_fault_at_once(name):
    res = checked(SHIPPED[name], CheckOptions(loss=1, dup=True, reorder=True, crash=True))
    assert res.ok, [p.message for p in res.violated]


def test_thesis_pass_ends_in_done_and_failed_with_no_loss():
    """The issue's known flaw: found at L = 0, as a trace naming the two end rules."""
    res = check_commitment(simple_pass(), CheckOptions(loss=0))
    p = res.prop("agreement")
    assert p.status == "violated" and p.length == 7
    last = p.trace[-1]["robots"]
    assert {last["kicker"]["after"]["state"], last["receiver"]["after"]["state"]} == {
        "left(done)",
        "left(failed)",
    }
    assert set(p.rules) == {"pass.switch.3", "pass.switch.4"}
    assert not any(ch.get("lost") for t in p.trace for ch in t["channels"].values())
    with_tiebreak = check_commitment(simple_pass(tiebreak="failed"), CheckOptions(loss=0))
    assert with_tiebreak.prop("agreement").status == "proved"


@pytest.mark.parametrize("bug", sorted(BUG_EXPECT))
def test_seeded_bugs_are_found_with_the_shortest_trace(bug):
    loss, prop, length = BUG_EXPECT[bug]
    res = checked(BUGS[bug], CheckOptions(loss=loss))
    p = res.prop(prop)
    assert p.status == "violated" and p.length == length
    assert len(p.trace) == length and [t["tick"] for t in p.trace] == list(range(1, length + 1))
    (diag,) = [
        d
        for d in res.diagnostics
        if d.code
        == {
            "completeness": "RB601",
            "agreement": "RB605",
            "inform": "RB606",
            "phantom": "RB607",
            "spurious": "RB608",
        }[prop]
    ]
    # the diagnostic points at the rule or state involved, in the file that writes it:
    # the bug's own file, or for a variant the base it inherits that rule from
    assert diag.location is not None
    written = Path(diag.file).read_text(encoding="utf-8").splitlines()[diag.location.line - 1]
    assert written.strip(), (diag.file, diag.location)
    assert diag.file == str(BUGS[bug]) or "behaviours/" in diag.file
    assert any("shortest counterexample" in n for n in diag.notes)


def test_seeded_bugs_hold_below_their_loss_budget():
    assert checked(BUGS["repeat_max_low"], CheckOptions(loss=1)).prop("inform").status == "proved"
    assert checked(BUGS["timeout_short"], CheckOptions(loss=0)).prop("spurious").status == "proved"


def test_missing_reaction_points_at_the_parallel_states():
    res = checked(BUGS["missing_reaction"], CheckOptions(loss=0))
    p = res.prop("completeness")
    assert "waiting1" in p.message and "waiting2" in p.message
    last = p.trace[-1]["robots"]
    assert (
        last["agent1"]["after"]["state"] == "waiting1"
        and last["agent2"]["after"]["state"] == "waiting2"
    )


def test_inform_trace_shows_the_whole_burst_lost():
    res = checked(BUGS["repeat_max_low"], CheckOptions(loss=2))
    p = res.prop("inform")
    lost = [m for t in p.trace for ch in t["channels"].values() for m in ch.get("lost", [])]
    # the end switch and its one resend, both lost
    assert len(lost) == 2 and lost[0] == lost[1] and lost[0] in ("done", "failed")


def test_spurious_lost_contact_trace():
    p = checked(BUGS["timeout_short"], CheckOptions(loss=1)).prop("spurious")
    assert any("lost contact" in e for r in p.trace[-1]["robots"].values() for e in r["events"])


def test_solitude_tight_bound_is_within_timeout_plus_one_tick():
    p = checked(SHIPPED["pass"], CheckOptions(loss=1, crash=True)).prop("solitude")
    assert p.status == "proved" and p.bound_s == pytest.approx(1.5)
    # contact is measured from the send stamp: the delay adds nothing to the bound
    p = checked(SHIPPED["pass"], CheckOptions(loss=2, reorder=True)).prop("solitude")
    assert p.status == "proved" and p.bound_s <= 1.5 + 1e-9
    short = checked(BUGS["timeout_short"], CheckOptions(loss=0, crash=True)).prop("solitude")
    assert short.status == "proved" and short.bound_s == pytest.approx(0.7)


def test_state_budget_is_never_a_silent_partial_proof():
    res = check_commitment(commitment_of(SHIPPED["pass"]), CheckOptions(loss=2, max_states=500))
    assert not res.complete and not res.ok
    assert res.states == 500
    assert {p.status for p in res.properties} <= {"unknown", "violated", "proved"}
    assert res.prop("trap").status == "unknown" and res.prop("agreement").status == "unknown"
    assert any(d.code == "RB609" for d in res.diagnostics)


def test_unmodelled_commitments_are_not_applicable():
    c = simple_pass()
    no_failed = c.model_copy(update={"states": tuple(s for s in c.states if s.name != "failed")})
    res = check_commitment(no_failed, CheckOptions())
    assert {p.status for p in res.properties} == {"not applicable"} and not res.ok
    assert res.diagnostics[0].code == "RB610"


def test_a_third_role_is_modelled():
    """Three roles are checked by the N-robot model (they used to be not applicable)."""
    c = simple_pass(tiebreak="done")
    three = c.model_copy(update={"roles": ("kicker", "receiver", "third")})
    res = check_commitment(three, CheckOptions(loss=0))
    assert res.complete and res.states > 0
    assert {p.status for p in res.properties} <= {"proved", "violated"}


def test_check_does_not_mutate_its_input():
    c = simple_pass()
    before = c.model_dump_json()
    check_commitment(c, CheckOptions(loss=1))
    assert c.model_dump_json() == before


def test_thesis_firsthome_flaws():
    # has_ball is exclusive (one robot has the ball): without that, progress fails too
    vocab = compile_file(ROOT / "behaviours" / "firsthome.rb").module.vocabulary
    res = check_commitment(firsthome(), CheckOptions(loss=0), vocabulary=vocab)
    assert {p.name for p in res.violated} == {"completeness", "agreement"}
    fixed = firsthome(fixed=True, tiebreak="done")
    assert check_commitment(fixed, CheckOptions(loss=1), vocabulary=vocab).ok
    assert check_commitment(fixed, CheckOptions(loss=1)).prop("progress").status == "violated"


def test_tolerance_of_the_shipped_pass():
    tol = tolerance(commitment_of(SHIPPED["pass"]), CheckOptions(loss=2), max_loss=3)
    assert tol.complete
    # (L+1) x contact.repeat must not exceed contact.timeout: 3 x 0.4 s <= 1.5 s < 4 x 0.4 s
    assert tol.largest_loss["spurious"] == 2
    assert tol.largest_loss["phantom"] == "any" and tol.largest_loss["trap"] == "any"
    assert tol.min_contact_timeout == pytest.approx(1.2)  # (L+1) x contact.repeat
    assert tol.min_repeat_max == 2  # the burst must outlast L losses


def test_tolerance_of_a_seeded_bug():
    tol = tolerance(commitment_of(BUGS["repeat_max_low"]), CheckOptions(loss=2), max_loss=3)
    assert tol.largest_loss["inform"] == 1
    assert tol.min_repeat_max == 2


def test_trap_and_unreachable_states_are_found():
    res = checked(BUGS["trap"], CheckOptions(loss=1))
    trap = res.prop("trap")
    assert (
        trap.status == "violated" and trap.trace and "no run lets both robots leave" in trap.message
    )
    reach = res.prop("reachability")
    assert reach.status == "violated" and set(reach.rules) == {"done", "failed"}
    assert {d.code for d in res.diagnostics} >= {"RB602", "RB603"}


def test_phantom_commitment_trace():
    p = checked(BUGS["phantom"], CheckOptions(loss=1)).prop("phantom")
    last = p.trace[-1]["robots"]
    assert last["receiver"]["after"]["state"] == "preparing"
    assert last["kicker"]["after"]["state"] == "request"


def test_results_are_deterministic_to_the_byte():
    import json

    c = commitment_of(BUGS["timeout_short"])
    a = check_commitment(c, CheckOptions(loss=1, reorder=True)).to_json()
    b = check_commitment(c, CheckOptions(loss=1, reorder=True)).to_json()
    a.pop("seconds"), b.pop("seconds")
    assert json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)
