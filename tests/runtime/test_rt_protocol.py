"""Each rule of docs/protocol.md on its own, on a scripted world or a lone relational layer.

Latency is fixed at 0.1 s where a test reasons about exact ticks, so the expected times
follow from the protocol text, not from a recorded run.
"""

from __future__ import annotations

import math

from rt_fixtures import (
    FH_VOCAB,
    ends_of,
    events_of,
    firsthome,
    integrated_pass,
    msg,
    pass_commitment,
    pass_sim,
    pass_world,
    run_records,
    source_commitment,
    specs_for,
    trio,
    unit_relational,
)

from relbeh_dsl import ir
from runtime.engine import Simulation
from runtime.radio import Crash, Partition, RadioConfig
from runtime.scripted import Plan, ScriptedWorld
from runtime.world import Status

FIXED = RadioConfig(latency=(0.1, 0.1))
DT = 0.1
EPS = 1e-6


def _last_sent_before(recs, robot, t):
    return max(rec.t for rec in recs if rec.robot(robot).sent and rec.t < t)


# ----------------------------------------------------------------- lost contact


def test_lost_contact_fails_within_timeout_plus_one_tick():
    radio = RadioConfig(latency=(0.1, 0.2), crashes=(Crash("r", at=2.0, until=6.0),))
    sim, _ = pass_sim(radio=radio, kick_after=math.inf)
    recs = run_records(sim, 7.0)
    end_k = ends_of(recs, "k")[0]
    assert (end_k.outcome, end_k.reason) == ("failed", "lost_contact")
    last = _last_sent_before(recs, "r", 2.0)
    timeout = pass_commitment().params.contact_timeout
    assert timeout < end_k.t - last <= timeout + DT + EPS
    # the crashed receiver, back at 6.0, has not heard the kicker for ages: it fails at once
    end_r = ends_of(recs, "r")[0]
    assert (end_r.outcome, end_r.reason, end_r.t) == ("failed", "lost_contact", 6.0)
    assert all(not rec.robot("r").up for rec in recs if 2.0 <= rec.t < 6.0)


def test_lost_contact_in_end_state_quits_keeping_it_and_never_before():
    # the kicker goes silent just before the receiver reaches done: the receiver may not
    # quit on "both ended" (it never hears the kicker's done), only on lost contact
    radio = RadioConfig(latency=(0.1, 0.1), crashes=(Crash("k", at=3.0, silent=True),))
    sim, _ = pass_sim(radio=radio)
    recs = run_records(sim, 8.0)
    end_r = ends_of(recs, "r")[0]
    assert (end_r.outcome, end_r.reason) == ("done", "lost_contact")
    last = _last_sent_before(recs, "k", 3.0)
    assert end_r.t - last <= pass_commitment().params.contact_timeout + DT + EPS
    in_done = [rec.t for rec in recs if rec.robot("r").state == "done"]
    assert in_done and in_done[0] < end_r.t - 1.0  # it waited in done, committed
    end_k = ends_of(recs, "k")[0]  # the kicker still hears: it follows and sees both ended
    assert (end_k.outcome, end_k.reason) == ("done", "both_ended")


# ----------------------------------------------------------------- resend


def test_resend_capped_at_repeat_max_and_reset_by_a_previous_state():
    params = ir.CommParams(contact_repeat=1.0, contact_timeout=5.0, repeat_max=3)
    radio = RadioConfig(latency=(0.1, 0.1), crashes=(Crash("r", at=1.2, until=4.5, deaf=True),))
    sim, _ = pass_sim(radio=radio, params=params)
    recs = run_records(sim, 4.5)
    t_switch = next(t for t, e in events_of(recs, "k", "switch:") if "intercept" in e)
    # after the switch the receiver (deaf) keeps showing "preparing", a previous state
    bursts, run = [], 0
    for rec in recs:
        if rec.t <= t_switch:
            continue
        k = rec.robot("k")
        if k.delivered:  # a receiver message arrived (it shows preparing): counter reset
            bursts.append(run)
            run = 0
        run += "resend" in k.events
    bursts.append(run)
    assert max(bursts) == params.repeat_max  # never more than repeat.max in a row
    assert sum(bursts) > params.repeat_max  # and the reset gave it more
    assert all(rec.robot("r").state == "preparing" for rec in recs if rec.t > t_switch)


def test_resend_stops_once_the_partner_follows():
    sim, _ = pass_sim(radio=FIXED)
    recs = run_records(sim, 3.0)
    t_follow = next(t for t, e in events_of(recs, "r", "follow:intercept"))
    heard = t_follow + 0.1 + 0.1  # the receiver's next message reaches the kicker
    late = [t for t, e in events_of(recs, "k", "resend") if t > heard + EPS]
    assert late == []
    assert events_of(recs, "k", "resend")  # it did resend before


# ----------------------------------------------------------------- setup


def test_request_expires_after_request_timeout_then_waits_min_time_diff():
    # nobody can accept: the other robot is a defender on its own half
    world = pass_world()
    world._roles["r"] = "defender"
    world.set("r", "self.on_own_half", True)
    sim = Simulation(world, specs_for(world, [pass_commitment()]), FIXED, seed=0)
    recs = run_records(sim, 3.0)
    p = pass_commitment().params
    reqs = [t for t, e in events_of(recs, "k", "request")]
    ends = [(e.t, e.reason, e.outcome) for e in ends_of(recs, "k")]
    assert reqs[0] == 0.0
    assert ends[0] == (p.request_timeout, "request_expired", "none")
    assert math.isclose(reqs[1], p.request_timeout + p.setup_min_time_diff)
    # a pending request is repeated every contact.repeat (keep-alive)
    sent_k = [rec.t for rec in recs if rec.robot("k").sent and rec.t < p.request_timeout]
    assert sent_k == [0.0, 0.4, 0.8]


def test_next_request_waits_min_time_diff_after_the_end():
    world = pass_world()

    def give_back(w, robot, t):
        w.set("k", "ball.controlled", True)
        w.set("k", "ball.kicked", False)

    world.plans["intercept"] = Plan(1.5, hook=give_back)
    sim = Simulation(world, specs_for(world, [pass_commitment()]), FIXED, seed=0)
    recs = run_records(sim, 8.0)
    first_end = ends_of(recs, "k")[0]
    assert first_end.reason == "both_ended"
    later = [t for t, e in events_of(recs, "k", "request") if t > first_end.t]
    assert math.isclose(later[0] - first_end.t, pass_commitment().params.setup_min_time_diff)


def test_acceptor_ignores_requests_within_min_time_diff():
    c = pass_commitment()
    rel, cc = unit_relational(c, "r", "attacker", {"self.on_own_half": False})
    rel.last_end_at = 10.0
    rel.receive(msg(cc, "k#2", "k", "kicker", "request", ["k", None], 1, 10.1), 10.1)
    assert rel.decide(10.2) is None  # 0.2 s after its last end < setup.minTimeDiff
    out = rel.decide(10.4)
    assert out is not None and out.state == "accept" and rel.committed


def test_accept_only_requests_heard_within_request_timeout():
    c = pass_commitment()
    rel, cc = unit_relational(c, "r", "attacker", {"self.on_own_half": True})
    rel.receive(msg(cc, "k#1", "k", "kicker", "request", ["k", None], 1, 0.0), 0.1)
    assert rel.decide(0.1) is None  # accept rule false (on own half)
    rel.ctx.bb.set("self.on_own_half", False, 0.1)
    assert rel.decide(c.params.request_timeout + 0.05) is None  # the request is stale now
    assert not rel.pending


def test_addressed_request_is_accepted_only_by_its_addressee():
    world = pass_world(extra={"r2": "attacker"})
    world.heuristics["pass_partner"] = lambda w, r, bb: "r2"
    world.heuristics["receive_position"] = lambda w, r, bb: (1.2, 3.0)
    sim = Simulation(world, specs_for(world, [integrated_pass()]), FIXED, seed=0)
    recs = run_records(sim, 6.0)
    assert events_of(recs, "k", "request")[0][1] == "request:r2"
    assert events_of(recs, "r", "accept") == []
    assert events_of(recs, "r2", "accept")
    assert [e.outcome for e in ends_of(recs, "r2")][:1] == ["done"]


def test_first_accept_wins_and_the_other_acceptor_is_superseded():
    world = pass_world(extra={"r2": "attacker"})
    sim = Simulation(world, specs_for(world, [pass_commitment()]), FIXED, seed=0)
    recs = run_records(sim, 6.0)
    assert events_of(recs, "r", "accept") and events_of(recs, "r2", "accept")
    partner = [e for _, e in events_of(recs, "k", "partner:")]
    assert len(partner) == 1
    winner = partner[0].split("=")[1]
    loser = "r2" if winner == "r" else "r"
    lost = ends_of(recs, loser)[0]
    assert (lost.outcome, lost.reason) == ("none", "superseded")
    assert ends_of(recs, winner)[0].outcome == "done"


# ----------------------------------------------------------------- follow, DAG


def test_dag_ahead_behind_with_parallel_alternatives():
    _, cc = unit_relational(firsthome(), "a", "x", vocabulary=FH_VOCAB)
    assert cc.ahead["gohome"] >= {"waiting1", "waiting2", "done", "failed"}
    assert "waiting2" not in cc.ahead["waiting1"] and "waiting1" not in cc.ahead["waiting2"]
    assert "waiting2" not in cc.behind["waiting1"] and "waiting1" not in cc.behind["waiting2"]
    assert cc.behind["waiting1"] == {"request", "accept", "gohome"}
    assert cc.is_ahead("done", "waiting1") and not cc.is_ahead("gohome", "gohome")


def _committed_pair(c, vocab=None, player_role="attacker"):
    """Robot b, the acceptor of robot a's request (b is an attacker on the other half)."""
    rel, cc = unit_relational(c, "b", player_role, {"self.on_own_half": False}, vocabulary=vocab)
    rel.receive(msg(cc, "a#1", "a", cc.initiator, "request", ["a", None], 1, 0.0), 0.0)
    assert rel.decide(0.1) is not None and rel.committed
    return rel, cc


def test_an_accept_the_initiator_never_confirmed_lapses_silently_with_no_outcome():
    """Step 3.2: an acceptor that lost contact while still in accept, knowing its
    initiator only in request, never saw the commitment form: it quits with no outcome
    and sends nothing (a `failed` would be the end of a commitment nobody may have)."""
    rel, cc = _committed_pair(pass_commitment())
    assert rel.ctx.state == "accept" and rel.ctx.known[cc.initiator] == "request"
    timeout = cc.contact_timeout
    out, t = None, 0.1
    while rel.cur is not None and t < 10.0:
        t = round(t + 0.1, 6)
        out = rel.decide(t)
        assert out is None or out.state == "accept"  # resends and keep-alives only
    end = rel.ended[-1]
    assert (end.outcome, end.reason) == ("none", "lost_contact")
    assert out is None and timeout < end.t <= timeout + 0.1 + EPS


def test_an_accept_after_the_initiator_committed_still_fails_and_says_so():
    """Once the initiator was heard committed (here: in accept), losing contact in
    accept fails the commitment as from any other state, and the failure is sent."""
    rel, cc = _committed_pair(pass_commitment())
    rel.receive(msg(cc, "a#1", "a", cc.initiator, "accept", ["a", "b"], 2, 0.1), 0.15)
    out, t = None, 0.1
    while rel.cur is not None and t < 10.0:
        t = round(t + 0.1, 6)
        out = rel.decide(t)
    end = rel.ended[-1]
    assert (end.outcome, end.reason) == ("failed", "lost_contact")
    assert out is not None and out.state == "failed"


def test_follow_a_partner_ahead_but_not_a_parallel_alternative():
    rel, cc = _committed_pair(firsthome(), FH_VOCAB)
    rel.receive(msg(cc, "a#1", "a", "agent1", "waiting1", ["a", "b"], 2, 0.2), 0.3)
    out = rel.decide(0.3)
    assert rel.ctx.state == "waiting1" and out is not None and out.state == "waiting1"
    assert any(e == "follow:waiting1" for e in rel.events)
    # a partner in the other alternative is neither ahead nor behind: no follow, no resend
    rel.ctx.state = "waiting2"
    rel.events.clear()
    rel.receive(msg(cc, "a#1", "a", "agent1", "waiting1", ["a", "b"], 3, 0.4), 0.4)
    rel.decide(0.45)
    assert rel.ctx.state == "waiting2"
    assert not [e for e in rel.events if e.startswith(("follow", "resend"))]


def test_firsthome_parallel_states_end_to_end():
    world = ScriptedWorld(
        {"a": "attacker", "b": "attacker"},
        values={"a": {"ball.controlled": True}},
        plans={"goHome": Plan(2.0)},
    )

    def make(w, robot, call, bb):  # agent2 (b) is nearer home: it arrives first
        plan = Plan(1.0) if robot == "b" else Plan(2.0)
        from runtime.scripted import ScriptedPrimitive

        return ScriptedPrimitive(w, robot, call, plan)

    world.make_primitive = lambda robot, call, bb: make(world, robot, call, bb)
    sim = Simulation(world, specs_for(world, [firsthome()], vocabulary=FH_VOCAB), FIXED, seed=0)
    recs = run_records(sim, 6.0)
    assert [e for _, e in events_of(recs, "b", "switch:")][1] == "switch:firsthome.waiting2.1"
    assert "follow:waiting2" in [e for _, e in events_of(recs, "a", "follow:")]
    assert "waiting1" not in {rec.robot(r).state for rec in recs for r in "ab"}
    first = [ends_of(recs, r)[0] for r in "ab"]
    assert [(e.outcome, e.reason) for e in first] == [("done", "both_ended")] * 2


# ----------------------------------------------------------------- end


def test_end_only_when_every_partner_is_known_ended():
    rel, cc = _committed_pair(pass_commitment())
    rel.ctx.state = "done"
    rel.ctx.known["kicker"] = "intercept"
    rel.decide(0.5)
    assert rel.committed  # partner not known ended: stay (and resend)
    rel.receive(msg(cc, "a#1", "a", "kicker", "done", ["a", "b"], 5, 0.5), 0.6)
    rel.decide(0.6)
    assert not rel.committed
    assert rel.ended[-1][4:6] == ("done", "both_ended")


_TIE = """
behaviour tie {
  roles kicker, receiver
  initiator kicker
  setup {
    request when player_role == defender and has_ball
    accept when kicker.state == request and player_role == attacker
  }
  loop { work after accept }
  switch {
    work when me == kicker and receiver.state == accept
    done from work when succeeded
    failed from work when failed
  }
  table {
    states: work
    kicker: standBy
    receiver: intercept
  }
  tiebreak done
}
"""


def test_tiebreak_moves_the_other_end_state_to_the_declared_one():
    c = source_commitment(_TIE)
    world = pass_world()
    # both end the same tick, one in failed, one in done
    world.plans["standBy"] = Plan(1.0, result=Status.FAILURE)
    world.plans["intercept"] = Plan(0.9)
    sim = Simulation(world, specs_for(world, [c]), FIXED, seed=0)
    recs = run_records(sim, 4.0)
    states = {r: {rec.robot(r).state for rec in recs} for r in "kr"}
    assert "failed" in states["k"] and "done" in states["r"]
    assert events_of(recs, "k", "tiebreak:done")
    assert [(e.outcome, e.reason) for e in ends_of(recs, "k")][:1] == [("done", "tiebreak")]
    assert [(e.outcome, e.reason) for e in ends_of(recs, "r")][:1] == [("done", "both_ended")]


def test_tiebreak_leaves_agreeing_end_states_alone():
    c = source_commitment(_TIE)
    world = pass_world()
    world.plans["standBy"] = Plan(1.0, result=Status.FAILURE)
    world.plans["intercept"] = Plan(0.9, result=Status.FAILURE)
    sim = Simulation(world, specs_for(world, [c]), FIXED, seed=0)
    recs = run_records(sim, 4.0)
    assert not events_of(recs, "k", "tiebreak") and not events_of(recs, "r", "tiebreak")
    for r in "kr":
        assert (ends_of(recs, r)[0].outcome, ends_of(recs, r)[0].reason) == ("failed", "both_ended")


_CONFLICT = _TIE.replace(
    "done from work when succeeded", "done from work when ball_kicked"
).replace("failed from work when failed", "failed from work when ball_kicked")


def test_two_rules_to_different_targets_are_a_reported_conflict_not_a_pick():
    c = source_commitment(_CONFLICT)
    world2 = pass_world()
    sim = Simulation(world2, specs_for(world2, [c]), FIXED, seed=0)
    run_records(sim, 1.0)
    assert sim.relational("k").ctx.state == "work"
    world2.set("k", "ball.kicked", True)
    recs = run_records(sim, 0.5)
    conflicts = events_of(recs, "k", "conflict:")
    assert conflicts and conflicts[0][1] == "conflict:tie.done.1,tie.failed.1"
    assert all(rec.robot("k").state == "work" for rec in recs)
    assert sim.summary.conflicts == len(conflicts)
    assert sim.summary.conflict_rules == {"tie.done.1,tie.failed.1": len(conflicts)}


# ----------------------------------------------------------------- messages


def test_stale_and_duplicate_messages_are_ignored():
    rel, cc = _committed_pair(pass_commitment())
    rel.receive(msg(cc, "a#1", "a", "kicker", "intercept", ["a", "b"], 4, 0.3), 0.35)
    rel.receive(msg(cc, "a#1", "a", "kicker", "preparing", ["a", "b"], 3, 0.2), 0.4)  # overtaken
    rel.receive(msg(cc, "a#1", "a", "kicker", "intercept", ["a", "b"], 4, 0.3), 0.4)  # duplicate
    assert rel.ctx.known["kicker"] == "intercept"
    assert rel.heard["kicker"] == 0.3


def test_partitioned_pair_both_fail_on_lost_contact():
    radio = RadioConfig(latency=(0.1, 0.1), partitions=(Partition(1.0, 5.0, (("k",), ("r",))),))
    sim, _ = pass_sim(radio=radio, kick_after=math.inf)
    recs = run_records(sim, 5.0)
    for r in "kr":
        e = ends_of(recs, r)[0]
        assert (e.outcome, e.reason) == ("failed", "lost_contact")
        assert e.t <= 1.0 + pass_commitment().params.contact_timeout + DT + EPS


def test_three_roles_commit_follow_and_end_together():
    c = trio()
    world = ScriptedWorld(
        {"L": "defender", "x": "attacker", "y": "attacker"},
        values={"L": {"ball.controlled": True}},
        plans={"intercept": Plan(0.5)},
    )
    sim = Simulation(world, specs_for(world, [c]), FIXED, seed=0)
    recs = run_records(sim, 6.0)
    recs = [rec for rec in recs if rec.t < 2.9]  # the first instance (L re-requests after)
    assert events_of(recs, "L", "commit")
    roles = {rec.robot(r).role for rec in recs for r in "xy"} - {None}
    assert roles == {"a", "b"}
    # x and y both answer the first request for role a: one wins, the other is superseded
    # and takes role b from the initiator's next (keep-alive) request
    supers = [e for r in "xy" for e in ends_of(recs, r) if e.reason == "superseded"]
    assert len(supers) == 1 and supers[0].role == "a"
    firsts = [
        next(e for e in ends_of(recs, r) if e.reason != "superseded") for r in ("L", "x", "y")
    ]
    assert [(e.outcome, e.reason) for e in firsts] == [("done", "both_ended")] * 3
    assert len({e.instance for e in firsts}) == 1


def test_requests_heard_while_committed_do_not_pile_up():
    rel, cc = _committed_pair(pass_commitment())
    for i in range(200):  # a stream of other kickers' requests, each a new instance
        t = 1.0 + 0.4 * i
        rel.receive(
            msg(cc, f"z#{i}", f"z{i % 3}", "kicker", "request", [f"z{i % 3}", None], 10 + i, t), t
        )
    assert rel.committed and len(rel.pending) <= 8
