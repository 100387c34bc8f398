"""The words of a verdict name the actual cause (issue 11, "Honest output")."""

from __future__ import annotations

from relbeh_dsl.compiler import compile_source
from relbeh_dsl.verify import CheckOptions, check_commitment

#: the receiver follows the kicker into `preparing` and, in the same tick, both of
#: preparing's rules for it hold
FOLLOW_CONFLICT = """
behaviour follow_conflict {
  roles kicker, receiver
  initiator kicker

  setup {
    request when has_ball
    accept when kicker.state == request and not has_ball
  }

  loop {
    preparing after accept
    intercept after preparing
  }

  switch {
    preparing when me == kicker and receiver.state == accept
    intercept when me == receiver and ball_kicked
    failed from preparing when me == receiver and failed
    done from intercept when succeeded
    failed from intercept when failed
  }

  tiebreak done

  table {
    states:   preparing, intercept
    kicker:   standBy,   standBy
    receiver: standBy,   intercept
  }
}
"""


def test_a_conflict_after_a_follow_names_the_state_the_rules_leave() -> None:
    (c,) = compile_source(FOLLOW_CONFLICT, "follow_conflict.rb").module.commitments
    res = check_commitment(c, CheckOptions(loss=0))
    p = res.prop("completeness")
    assert p.status == "violated" and p.length == 4
    last = p.trace[-1]["robots"]["receiver"]
    assert last["before"]["state"] == "accept" and "follow -> preparing" in last["events"]
    assert "receiver in preparing has rules to different targets" in p.message
    (d,) = [d for d in res.diagnostics if d.code == "RB601"]
    assert "in preparing" in d.message and "in accept" not in d.message


def test_tolerance_marks_every_figure_the_state_budget_decided(capsys) -> None:
    from v_helpers import ROOT, commitment_of

    from relbeh_dsl.verify import tolerance

    c = commitment_of(ROOT / "behaviours" / "pass.rb")
    small = tolerance(c, CheckOptions(loss=1, max_states=300), max_loss=2)
    # L = 0 (205 states) fits the budget, L = 1 (3,216) and unbounded loss do not
    assert not small.complete
    # never "any" where unbounded loss was cut short; reachability is existential (a
    # state entered at L = 0 is entered at every L), so an incomplete search proves it
    assert small.largest_loss.pop("reachability") == "any"
    assert set(small.largest_loss.values()) == {0}
    assert {"completeness", "agreement", "contact.timeout", "repeat.max"} <= small.limited
    full = tolerance(c, CheckOptions(loss=1), max_loss=2)
    assert full.complete and not full.limited
    assert full.to_json()["limited"] == [] and "agreement" in small.to_json()["limited"]
