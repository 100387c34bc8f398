"""Role sets in the runtime (docs/protocol.md, "Role sets"; behaviours/attack3.rb).

A kicker and a ``receivers[2]`` set: both members take their positions, the barrier over
the set waits for both, the kicker passes, and the first receiver to hold the ball ends
the attack for everyone. A ``receivers[1..2]`` set forms at its minimum and leaves an
unbound member absent; a late acceptor for it is superseded. Scripted world, a tick cap
on every run; radio faults (loss, duplication, reordering, a crash) from runtime.radio.
"""

from __future__ import annotations

import pytest
from rt_fixtures import (
    ROOT,
    ends_of,
    events_of,
    msg,
    run_records,
    specs_for,
    unit_relational,
)

from relbeh_dsl.compiler import compile_file
from runtime.engine import Simulation
from runtime.radio import Crash, RadioConfig
from runtime.scripted import Plan, ScriptedWorld
from runtime.world import Status

FIXED = RadioConfig(latency=(0.1, 0.1))
MOD = compile_file(ROOT / "behaviours" / "attack3.rb").module
ATTACK = MOD.commitment("attack3")
ROBOTS = ("k", "r1", "r2")


def attack_world(catcher: str = "r2", goto_s: dict | None = None) -> ScriptedWorld:
    """Kicker ``k`` with the ball; attackers ``r1``, ``r2``; ``catcher`` receives it."""
    goto_s = goto_s or {"r1": 0.6, "r2": 1.4}

    def planner(robot: str, call) -> Plan:
        if call.name == "goTo":
            return Plan(goto_s[robot])
        if call.name == "softPass":
            return Plan(0.5, on_end={"ball.kicked": True, "ball.controlled": False})
        if call.name == "receive":
            return Plan(0.8) if robot == catcher else Plan()  # the other waits for ever
        return Plan()

    return ScriptedWorld(
        {"k": "defender", "r1": "attacker", "r2": "attacker"},
        values={
            "k": {"ball.controlled": True, "self.on_own_half": True},
            "r1": {"self.on_own_half": False},
            "r2": {"self.on_own_half": False},
        },
        heuristics={
            "free_position": lambda w, r, bb: (3.0, 1.2 if r == "r1" else -1.2),
            "open_receiver": lambda w, r, bb: (3.0, -1.2),
        },
        planner=planner,
    )


def attack_sim(radio=None, seed=1, world=None, commitment=ATTACK, vocabulary=None):
    w = world or attack_world()
    specs = specs_for(w, [commitment], vocabulary=vocabulary or MOD.vocabulary)
    return Simulation(w, specs, radio, seed=seed), w


def test_members_take_positions_the_barrier_waits_for_both_and_any_receiver_ends_it():
    sim, _ = attack_sim(radio=FIXED)
    recs = run_records(sim, 8.0)
    # r2 loses the race for receivers[1] (superseded), then takes receivers[2] from the
    # next keep-alive request: members are numbered in the order they were bound
    assert [e.reason for e in ends_of(recs, "r2")] == ["superseded", "both_ended"]
    ends = {r: [e for e in ends_of(recs, r) if e.outcome != "none"] for r in ROBOTS}
    assert all(len(e) == 1 for e in ends.values()), ends
    assert {e[0].outcome for e in ends.values()} == {"done"}
    assert {e[0].instance for e in ends.values()} == {ends["k"][0].instance}
    assert sorted(e[0].role for e in ends.values()) == ["kicker", "receivers[1]", "receivers[2]"]
    # the barrier: nobody prepares before the slower member (r2, 1.4 s) reached its spot
    t_pos = min(t for t, _ in events_of(recs, "r2", "follow:positioning"))
    t_prep = min(rec.t for rec in recs for r in ROBOTS if rec.robot(r).state == "preparing")
    assert t_prep >= t_pos + 1.4 - 1e-6
    # 'any receivers.succeeded(receive)': r2's hold ends it; r1 (still receiving) follows
    assert events_of(recs, "r2", "switch:attack3.done")
    assert events_of(recs, "r1", "follow:done")


def test_the_attack_fails_only_when_every_receiver_lost_the_ball():
    w = attack_world()
    base = w.planner
    lost_after = {"r1": 0.3, "r2": 1.5}  # r1 loses it at once, r2 much later
    w.planner = lambda robot, call: (
        Plan(lost_after[robot], result=Status.FAILURE)
        if call.name == "receive"
        else base(robot, call)
    )
    sim, _ = attack_sim(radio=FIXED, world=w)
    recs = run_records(sim, 8.0)
    assert {ends_of(recs, r)[-1].outcome for r in ROBOTS} == {"failed"}
    # 'all receivers.failed(receive)': not before r2's receive failed too
    r2_in = min(rec.t for rec in recs if rec.robot("r2").state == "intercept")
    failed_at = min(rec.t for rec in recs for r in ROBOTS if rec.robot(r).state == "failed")
    assert failed_at >= r2_in + 1.5 - 1e-6


@pytest.mark.parametrize("seed", range(8))
def test_under_loss_duplication_and_reordering_the_three_agree(seed):
    radio = RadioConfig(latency=(0.1, 0.2), loss=0.2, duplicate=0.2, reorder=0.2)
    sim, _ = attack_sim(radio=radio, seed=seed)
    recs = run_records(sim, 12.0)
    by_instance: dict[str, list] = {}
    for r in ROBOTS:
        for e in ends_of(recs, r):
            by_instance.setdefault(e.instance, []).append(e)
    assert by_instance
    for inst in by_instance.values():
        outcomes = {e.outcome for e in inst if e.outcome != "none"}
        assert len(outcomes) <= 1, inst


def test_a_crashed_member_fails_the_others_on_lost_contact_the_set_does_not_shrink():
    crash_at = 1.0
    radio = RadioConfig(latency=(0.1, 0.1), crashes=(Crash("r1", at=crash_at, until=30.0),))
    sim, _ = attack_sim(radio=radio)
    recs = run_records(sim, 6.0)
    bound = crash_at + ATTACK.params.contact_timeout + 0.2 + 1e-6
    for r in ("k", "r2"):
        end = next(e for e in ends_of(recs, r) if e.outcome != "none")
        assert (end.outcome, end.reason) == ("failed", "lost_contact"), ends_of(recs, r)
        assert end.t <= bound


#: lead + helpers[1..2] (also a verifier fixture: the same commitment is checked there)
OPTIONAL = compile_file(ROOT / "tests" / "verify" / "rolesets" / "squad.rb").module


def _squad_world(helpers: tuple[str, ...]) -> ScriptedWorld:
    return ScriptedWorld(
        {"L": "defender", **dict.fromkeys(helpers, "attacker")},
        values={"L": {"ball.controlled": True}, **{h: {} for h in helpers}},
        plans={"intercept": Plan(0.5)},
    )


def test_an_optional_member_left_unbound_is_absent_and_the_commitment_ends():
    mod = OPTIONAL
    w = _squad_world(("h",))
    sim = Simulation(w, specs_for(w, [mod.commitments[0]], vocabulary=mod.vocabulary), FIXED)
    recs = run_records(sim, 5.0)
    lead, helper = ends_of(recs, "L")[0], ends_of(recs, "h")[0]  # the lead asks again later
    assert (lead.outcome, lead.reason) == ("done", "both_ended")
    assert (helper.outcome, helper.role) == ("done", "helpers[1]")
    assert lead.t - lead.started < 2.0  # it did not wait for helpers[2]
    # while it ran, helpers[2] was absent: no lost contact with it, and nobody waited
    assert not events_of(recs, "L", "end:lost_contact")


def test_the_lead_commits_at_the_minimum_and_a_late_optional_acceptor_is_superseded():
    mod = OPTIONAL
    c = mod.commitments[0]
    lead, cc = unit_relational(c, "L", "defender", {"ball.controlled": True}, mod.vocabulary)
    req = lead.decide(0.0)
    assert req.state == "request" and req.roles == ("L", None, None)
    # h accepts helpers[1]: the minimum is filled, so the lead commits without helpers[2]
    lead.receive(msg(cc, req.instance, "h", "helpers[1]", "accept", ["L", "h", None], 1, 0.1), 0.2)
    assert lead.committed and lead.ctx.absent == frozenset({"helpers[2]"})
    out = lead.decide(0.2)
    assert out.state == "go"  # 'all helpers.state == accept' skips the absent member
    # a late accept for the absent member changes nothing
    lead.receive(msg(cc, req.instance, "x", "helpers[2]", "accept", ["L", None, "x"], 1, 0.25), 0.3)
    assert lead.roles == ["L", "h", None] and "helpers[2]" not in lead.ctx.known
    # the late acceptor hears the committed lead show its member unfilled: superseded
    late, _ = unit_relational(c, "x", "attacker", {}, mod.vocabulary)
    late.receive(req._replace(roles=("L", "h", None)), 0.1)
    assert late.decide(0.15).state == "accept" and late.ctx.role == "helpers[2]"
    late.receive(out, 0.3)
    assert not late.committed and late.ended[-1].reason == "superseded"
    # a member bound in time learns that helpers[2] is absent and does not wait for it
    h, _ = unit_relational(c, "h", "attacker", {}, mod.vocabulary)
    h.receive(req, 0.05)
    h.decide(0.1)
    h.receive(out, 0.3)
    assert h.ctx.absent == frozenset({"helpers[2]"}) and "helpers[2]" not in h.heard
    assert h.decide(1.0) is None or h.committed  # heard the lead 0.7 s ago: still on
    assert h.decide(3.0).state == "failed" and h.ended[-1].reason == "lost_contact"


def test_a_member_that_heard_the_late_acceptor_first_forgets_it_when_the_lead_commits():
    mod = OPTIONAL
    c = mod.commitments[0]
    lead, cc = unit_relational(c, "L", "defender", {"ball.controlled": True}, mod.vocabulary)
    req = lead.decide(0.0)
    h, _ = unit_relational(c, "h", "attacker", {}, mod.vocabulary)
    h.receive(req, 0.05)
    h.decide(0.1)  # accepts helpers[1]
    lead.receive(msg(cc, req.instance, "h", "helpers[1]", "accept", ["L", "h", None], 1, 0.1), 0.2)
    out = lead.decide(0.2)  # committed with helpers[1] alone: go
    # the late acceptor's accept reaches h before the lead's go does
    h.receive(msg(cc, req.instance, "x", "helpers[2]", "accept", ["L", None, "x"], 1, 0.2), 0.25)
    assert h.ctx.known.get("helpers[2]") == "accept"
    h.receive(out, 0.3)
    assert "helpers[2]" not in h.ctx.known and h.roles == ["L", "h", None]
    h.decide(0.3)
    assert h.ctx.state == "go"
    # ending: h needs only the lead's end state, not the absent member's
    h.ctx.status = "success"
    h.decide(0.4)
    assert h.ctx.state == "done"
    lead.receive(h._send(0.4), 0.45)
    lead.decide(0.5)
    h.receive(lead._send(0.5), 0.55)
    h.decide(0.6)
    assert not h.committed and h.ended[-1].reason == "both_ended"
