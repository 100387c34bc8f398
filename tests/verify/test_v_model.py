"""The joint model: DAG, timers, channel fates, free-world reactions, the protocol step."""

from __future__ import annotations

import pytest
from v_fixtures import firsthome, simple_pass

from relbeh_dsl import ir
from relbeh_dsl.verify import CheckOptions, ModelError, TeamModel
from relbeh_dsl.verify.conditions import Situation, outcomes
from relbeh_dsl.verify.explore import explore
from relbeh_dsl.verify.model import (
    F_CONFLICT,
    F_LOST,
    FATE_DELAY,
    FATE_DELIVER,
    FATE_LOSE,
    R_CONFLICT,
    R_NONE,
    R_SWITCH,
    Timers,
)
from relbeh_dsl.verify.team import Local


def test_dag_ahead_and_behind_with_parallel_states():
    m = TeamModel(firsthome(), CheckOptions())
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
    m = TeamModel(simple_pass(), CheckOptions(loss=2, reorder=True))
    fates = {f[0]: f for f in m.channel_fates((3, -1, 0))}
    assert set(fates) == {FATE_DELIVER, FATE_LOSE, FATE_DELAY}
    assert fates[FATE_DELIVER][1:] == (((3, 1),), -1, 0)
    assert fates[FATE_LOSE][1:] == ((), -1, 1)
    assert fates[FATE_DELAY][1:] == ((), 3, 0)
    # two losses in a row used up: the next message must arrive (or be delayed)
    assert {f[0] for f in m.channel_fates((3, -1, 2))} == {FATE_DELIVER, FATE_DELAY}
    # a delayed message arrives one tick later, two ticks old
    (only,) = m.channel_fates((-1, 3, 2))
    assert only[1] == ((3, 2),) and only[3] == 0
    no_loss = TeamModel(simple_pass(), CheckOptions(loss=0))
    assert [f[0] for f in no_loss.channel_fates((3, -1, 0))] == [FATE_DELIVER]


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


def _key(m: TeamModel, role: int, st: str, partner: str) -> tuple:
    kn = [m.NONE, m.NONE]
    kn[1 - role] = m.index[partner]
    return m._key(role, m.index[st], tuple(kn), -1)


def test_role_and_partner_state_tests_are_exact():
    m = TeamModel(simple_pass(), CheckOptions())
    i = m.index
    kicker_in_accept = m.reactions(_key(m, 0, "accept", "accept"))
    assert [(rx.kind, rx.target) for rx in kicker_in_accept] == [(R_SWITCH, i["preparing"])]
    assert [rx.kind for rx in m.reactions(_key(m, 0, "accept", "request"))] == [R_NONE]
    assert [rx.kind for rx in m.reactions(_key(m, 1, "accept", "accept"))] == [R_NONE]


def test_thesis_pass_has_a_conflict_between_intercept_and_failed():
    m = TeamModel(simple_pass(), CheckOptions())
    rxs = m.reactions(_key(m, 0, "preparing", "preparing"))
    assert R_CONFLICT in {rx.kind for rx in rxs}
    (rx,) = [rx for rx in rxs if rx.kind == R_CONFLICT]
    assert rx.rules == ("pass.switch.2", "pass.switch.4")


def _committed(m: TeamModel, role: int, st: str, partner: str, heard: int) -> Local:
    kn, hd = [m.NONE, m.NONE], [0, 0]
    kn[1 - role], hd[1 - role] = m.index[partner], heard
    return Local(m.index[st], role, tuple(kn), tuple(hd), 0, 0, 0, (0, 1), (1 - role,), -1, None, 0)


def test_step_follow_then_switch_in_one_tick_and_lost_contact_sends_failed():
    m = TeamModel(simple_pass(), CheckOptions(loss=1))
    i = m.index
    # the initiator hears the accept: follows to accept and switches to preparing at once
    req = Local(i["request"], 0, (m.NONE, m.NONE), (0, 0), 1, 0, 3, (0, -1), (), -1, None, 0)
    acc = m.msg(i["accept"], 1, None)
    opts = m.robot_options(0, req, (((1, acc, 1),),))
    assert [(o[0].st, m.msgs[o[1]][0]) for o in opts] == [(i["preparing"], i["preparing"])]
    # silent partner: the kicker fails, sends failed once and leaves
    (o,) = m.robot_options(0, _committed(m, 0, "preparing", "preparing", 15), ())
    assert o[0].st == m.Q_FAILED and m.msgs[o[1]][0] == i["failed"] and o[3] & F_LOST
    # the conflict is flagged, not resolved
    opts = m.robot_options(0, _committed(m, 0, "preparing", "preparing", 1), ())
    assert any(o[3] & F_CONFLICT for o in opts)


def test_a_message_sets_heard_to_its_age_since_sending():
    m = TeamModel(simple_pass(), CheckOptions(loss=1, reorder=True))
    i = m.index
    msg = m.msg(i["intercept"], 1, None)
    loc = _committed(m, 0, "intercept", "intercept", 9)
    opts = m.robot_options(0, loc, (((1, msg, 2),),))
    assert {o[0].hd[1] for o in opts if o[0].st < m.N} == {2}


def test_exploration_is_deterministic():
    a = explore(TeamModel(simple_pass(), CheckOptions(loss=1)))
    b = explore(TeamModel(simple_pass(), CheckOptions(loss=1)))
    assert (
        a.codes == b.codes and list(a.parent) == list(b.parent) and a.transitions == b.transitions
    )


def test_more_loss_means_more_states():
    sizes = [len(explore(TeamModel(simple_pass(), CheckOptions(loss=L))).states) for L in (0, 1, 2)]
    assert sizes[0] < sizes[1] < sizes[2]


def test_commitments_outside_the_model_are_refused():
    c = simple_pass()
    one = c.model_copy(update={"roles": ("kicker",)})
    with pytest.raises(ModelError):
        TeamModel(one, CheckOptions())
    with pytest.raises(ModelError):
        TeamModel(c, CheckOptions(loss=-1))
