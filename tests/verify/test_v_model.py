"""The joint model: DAG, timers, channel fates, free-world reactions, the protocol step."""

from __future__ import annotations

import pytest
from v_fixtures import firsthome, simple_pass

from relbeh_dsl import ir
from relbeh_dsl.verify import CheckOptions, JointModel, ModelError
from relbeh_dsl.verify.conditions import Situation, outcomes
from relbeh_dsl.verify.explore import explore
from relbeh_dsl.verify.model import (
    F_CONFLICT,
    F_LOST,
    FATE_DELAY,
    FATE_DELIVER,
    FATE_LOSE,
    LATE,
    R_CONFLICT,
    R_NONE,
    R_SWITCH,
    Timers,
)


def test_dag_ahead_and_behind_with_parallel_states():
    m = JointModel(firsthome(), CheckOptions())
    i = m.index
    assert m.ahead(i["waiting1"], i["gohome"]) and m.behind(i["gohome"], i["waiting1"])
    assert not m.ahead(i["waiting2"], i["waiting1"]) and not m.behind(i["waiting2"], i["waiting1"])
    assert m.ahead(i["accept"], i["request"]) and m.ahead(i["done"], i["waiting1"])
    assert not m.ahead(i["failed"], i["done"]) and not m.ahead(i["done"], i["failed"])
    assert not m.ahead(m.NONE, i["gohome"])


def test_timers_are_tick_counts_of_the_comm_parameters():
    t = Timers.of(ir.CommParams(), 0.1)
    assert (t.repeat, t.timeout, t.request, t.expire, t.repeat_max) == (4, 15, 12, 12, 5)
    t = Timers.of(ir.CommParams(contact_repeat=0.25, contact_timeout=0.55), 0.1)
    assert (t.repeat, t.timeout) == (3, 5)  # keep-alive at >= 0.25 s; lost at > 0.55 s
    assert Timers.of(ir.CommParams(), 0.05).timeout == 30


def test_channel_fates_respect_the_loss_budget_and_delay():
    m = JointModel(simple_pass(), CheckOptions(loss=2, reorder=True))
    fates = {f[0]: f for f in m.channel_options((3, -1, 0))}
    assert set(fates) == {FATE_DELIVER, FATE_LOSE, FATE_DELAY}
    assert fates[FATE_DELIVER][1:] == (3, -1, 0)
    assert fates[FATE_LOSE][1:] == (-1, -1, 1)
    assert fates[FATE_DELAY][1:] == (-1, 3, 0)
    # two losses in a row used up: the next message must arrive (or be delayed)
    assert {f[0] for f in m.channel_options((3, -1, 2))} == {FATE_DELIVER, FATE_DELAY}
    # a delayed message arrives one tick later, marked as two ticks old
    (only,) = m.channel_options((-1, 3, 2))
    assert only[1] == 3 + LATE and only[3] == 0
    no_loss = JointModel(simple_pass(), CheckOptions(loss=0))
    assert [f[0] for f in no_loss.channel_options((3, -1, 0))] == [FATE_DELIVER]


def test_free_world_keeps_one_primitive_status_per_tick():
    """succeeded(intercept) and failed (of intercept) never hold together."""
    sit = Situation("receiver", "kicker", "intercept", "intercept", "intercept")
    done = ir.BehaviourEnded(status="success", primitive="intercept")
    failed = ir.BehaviourEnded(status="failure")
    sets = set(outcomes((done, failed), sit))
    assert sets == {frozenset(), frozenset({0}), frozenset({1})}
    # two independent predicates can
    a, b = ir.PredicateCall(name="a"), ir.PredicateCall(name="b")
    assert frozenset({0, 1}) in set(outcomes((a, b), sit))


def test_role_and_partner_state_tests_are_exact():
    m = JointModel(simple_pass(), CheckOptions())
    i = m.index
    kicker_in_accept = m.reactions[0][(i["accept"], i["accept"])]
    assert [(rx.kind, rx.target) for rx in kicker_in_accept] == [(R_SWITCH, i["preparing"])]
    assert [rx.kind for rx in m.reactions[0][(i["accept"], i["request"])]] == [R_NONE]
    assert [rx.kind for rx in m.reactions[1][(i["accept"], i["accept"])]] == [R_NONE]


def test_thesis_pass_has_a_conflict_between_intercept_and_failed():
    m = JointModel(simple_pass(), CheckOptions())
    i = m.index
    kinds = {rx.kind for rx in m.reactions[0][(i["preparing"], i["preparing"])]}
    assert R_CONFLICT in kinds
    (rx,) = [rx for rx in m.reactions[0][(i["preparing"], i["preparing"])] if rx.kind == R_CONFLICT]
    assert rx.rules == ("pass.switch.2", "pass.switch.4")


def test_step_follow_then_switch_in_one_tick_and_lost_contact_sends_failed():
    m = JointModel(simple_pass(), CheckOptions(loss=1))
    i = m.index
    # the initiator hears the accept: follows to accept and switches to preparing at once
    opts = m.robot_options(0, (i["request"], m.NONE, 3, 1, 0), i["accept"])
    assert [(o[0][0], o[1]) for o in opts] == [(i["preparing"], i["preparing"])]
    # silent partner: the kicker fails, sends failed once and leaves
    (o,) = m.robot_options(0, (i["preparing"], i["preparing"], 15, 0, 0), -1)
    assert o[0][0] == m.Q_FAILED and o[1] == i["failed"] and o[2] & F_LOST
    # the conflict is flagged, not resolved
    opts = m.robot_options(0, (i["preparing"], i["preparing"], 1, 0, 0), -1)
    assert any(o[2] & F_CONFLICT for o in opts)


def test_a_message_sets_heard_to_its_age_since_sending():
    m = JointModel(simple_pass(), CheckOptions(loss=1, reorder=True))
    i = m.index
    opts = m.robot_options(0, (i["intercept"], i["intercept"], 9, 0, 0), i["intercept"] + LATE)
    assert {o[0][2] for o in opts if o[0][0] < m.N} == {2}


def test_exploration_is_deterministic():
    a = explore(JointModel(simple_pass(), CheckOptions(loss=1)))
    b = explore(JointModel(simple_pass(), CheckOptions(loss=1)))
    assert (
        a.codes == b.codes and list(a.parent) == list(b.parent) and a.transitions == b.transitions
    )


def test_more_loss_means_more_states():
    sizes = [
        len(explore(JointModel(simple_pass(), CheckOptions(loss=L))).states) for L in (0, 1, 2)
    ]
    assert sizes[0] < sizes[1] < sizes[2]


def test_only_two_role_commitments_are_modelled():
    c = simple_pass()
    three = c.model_copy(update={"roles": ("kicker", "receiver", "third")})
    with pytest.raises(ModelError):
        JointModel(three, CheckOptions())
    with pytest.raises(ModelError):
        JointModel(c, CheckOptions(loss=-1))
