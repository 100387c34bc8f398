"""Repeatable phases, barriers and rule priority in the runtime (behaviours/carry.rb).

Two robots carry a load: a barrier on lifting and on putting down, rests that repeat
(each resume is a new phase), failure first by priority. Scripted world, a tick cap on
every run; the radio faults (loss, duplication, reordering, a crash) come from
runtime.radio, as in the field.
"""

from __future__ import annotations

import math

import pytest
from rt_fixtures import ROOT, ends_of, events_of, run_records, specs_for, unit_relational

from relbeh_dsl import ir
from relbeh_dsl.compiler import compile_file
from runtime.engine import Simulation
from runtime.radio import Crash, RadioConfig
from runtime.scripted import Plan, ScriptedWorld
from runtime.world import Status

FIXED = RadioConfig(latency=(0.1, 0.1))
MOD = compile_file(ROOT / "behaviours" / "carry.rb").module
CARRY = MOD.commitment("carry")


class _PerRobot(ScriptedWorld):
    """Plans per (robot, primitive): the two ends lift and lower at different speeds."""

    def __init__(self, per_robot: dict, **kw) -> None:
        super().__init__(**kw)
        self.per_robot = per_robot

    def make_primitive(self, robot, call, blackboard):
        from runtime.scripted import ScriptedPrimitive

        plan = self.per_robot.get((robot, call.name), self.plans.get(call.name, Plan()))
        return ScriptedPrimitive(self, robot, call, plan)


def carry_world(rests=((2.0, "f"), (4.0, "b"), (6.0, "f")), goal_at=8.0, lift_fails=False):
    w = _PerRobot(
        {
            ("f", "lift"): Plan(0.3),
            ("b", "lift"): Plan(1.2, result=Status.FAILURE if lift_fails else Status.SUCCESS),
            ("f", "putDown"): Plan(0.2),
            ("b", "putDown"): Plan(0.9),
        },
        robots={"f": "defender", "b": "defender"},
        values={r: {"load.at_goal": False, "self.leads": r == "f"} for r in "fb"},
        plans={
            "hold": Plan(0.5, on_start={"self.tired": False}, on_end={"self.rested": True}),
            "carryTo": Plan(on_start={"self.rested": False}),
        },
    )
    for t, r in rests:
        w.at(t, r, "self.tired", True)
    for r in "fb":
        w.at(goal_at, r, "load.at_goal", True)
    return w


def carry_sim(radio=None, seed=1, **kw):
    w = carry_world(**kw)
    return Simulation(w, specs_for(w, [CARRY], vocabulary=MOD.vocabulary), radio, seed=seed), w


def _states(sim, recs_fn, seconds):
    """Run with a tick cap, recording (t, state, phase) of both robots every tick."""
    out = []
    for _ in range(round(seconds / sim.dt)):
        rec = sim.step()
        row = {"t": rec.t, "rec": rec}
        for r in "fb":
            ctx = sim.ctx(r)
            row[r] = (ctx.state, ctx.phase)
        out.append(row)
        if recs_fn(rec):
            break
    return out


def test_barrier_waits_for_the_slower_lift_then_rests_repeat_and_both_end_done():
    sim, _ = carry_sim(radio=FIXED)
    rows = _states(sim, lambda rec: False, 12.0)
    # nobody carries before both lifts succeeded: b's takes 1.2 s after it starts
    first = next(r["t"] for r in rows if "carrying" in (r["f"][0], r["b"][0]))
    lifting_from = next(r["t"] for r in rows if r["b"][0] == "lifting")
    assert first >= lifting_from + 1.2 - 1e-6
    # three rests, each resume a new phase: 3 at the end, and partners never two apart
    assert max(r["f"][1] for r in rows) == 3 == max(r["b"][1] for r in rows)
    for r in rows:
        if r["f"][0] in CARRY.loop_states and r["b"][0] in CARRY.loop_states:
            assert abs(r["f"][1] - r["b"][1]) <= 1
    # putting down is a barrier too: done only after b's slower putDown
    recs = [r["rec"] for r in rows]
    for robot in "fb":
        (end,) = ends_of(recs, robot)
        assert (end.outcome, end.reason) == ("done", "both_ended")
    lowering = next(r["t"] for r in rows if r["b"][0] == "lowering")
    done_at = next(r["t"] for r in rows if "done" in (r["f"][0], r["b"][0]))
    assert done_at >= lowering + 0.9 - 1e-6
    # the back edge is a rule switch, never a follow into an older phase
    back = [e for _, e in events_of(recs, "f", "switch:carry.carrying.2")]
    back += [e for _, e in events_of(recs, "b", "switch:carry.carrying.2")]
    assert len(back) >= 3


def test_failure_wins_by_priority_and_the_partner_follows():
    sim, _ = carry_sim(radio=FIXED, lift_fails=True)
    recs = run_records(sim, 6.0)
    end_b, end_f = ends_of(recs, "b")[0], ends_of(recs, "f")[0]
    assert end_b.instance == end_f.instance
    assert end_b.outcome == end_f.outcome == "failed"
    assert not events_of(recs, "f", "conflict") and not events_of(recs, "b", "conflict")


def test_priority_decides_between_overlapping_rules_without_a_conflict():
    # tired and at the goal in the same tick: lowering (priority 1) beats resting
    sim, _ = carry_sim(radio=FIXED, rests=((5.0, "f"),), goal_at=5.0)
    rows = _states(sim, lambda rec: False, 9.0)
    recs = [r["rec"] for r in rows]
    assert not any(r["f"][0] == "resting" for r in rows)
    assert events_of(recs, "f", "switch:carry.lowering.1") or events_of(
        recs, "b", "switch:carry.lowering.1"
    )
    assert not events_of(recs, "f", "conflict")


@pytest.mark.parametrize("seed", range(12))
def test_under_loss_duplication_and_reordering_partners_agree(seed):
    radio = RadioConfig(latency=(0.1, 0.2), loss=0.2, duplicate=0.2, reorder=0.2)
    sim, _ = carry_sim(radio=radio, seed=seed)
    rows = _states(sim, lambda rec: False, 14.0)
    recs = [r["rec"] for r in rows]
    ends = {robot: ends_of(recs, robot) for robot in "fb"}
    assert all(ends.values()), ends
    by_instance: dict[str, list] = {}
    for e in ends["f"] + ends["b"]:
        by_instance.setdefault(e.instance, []).append(e)
    for inst in by_instance.values():
        if len(inst) == 2:  # an end state is kept on lost contact: they still agree
            assert inst[0].outcome == inst[1].outcome, inst
    if ends["f"][0].outcome == "done":  # carried through all three rests
        assert max(r["f"][1] for r in rows) == 3
    for r in rows:
        if r["f"][0] in CARRY.loop_states and r["b"][0] in CARRY.loop_states:
            assert abs(r["f"][1] - r["b"][1]) <= 1
            # the barrier: a robot in carrying at phase 0 means both lifts succeeded
    lift_ok = {
        robot: min(
            (rec.t for rec in recs for e in rec.robot(robot).events if e == "latch:0"),
            default=math.inf,
        )
        for robot in "fb"
    }
    carrying = [r["t"] for r in rows if "carrying" in (r["f"][0], r["b"][0])]
    if carrying:
        assert carrying[0] >= max(lift_ok.values())


def test_a_crash_while_resting_fails_the_survivor_on_lost_contact():
    radio = RadioConfig(latency=(0.1, 0.1), crashes=(Crash("b", at=4.3, until=20.0),))
    sim, _ = carry_sim(radio=radio)
    recs = run_records(sim, 8.0)
    end = ends_of(recs, "f")[0]
    assert (end.outcome, end.reason) == ("failed", "lost_contact")
    assert end.t <= 4.3 + CARRY.params.contact_timeout + 0.2 + 1e-6


def _pair(c: ir.Commitment):
    rel, cc = unit_relational(c, "b", "defender", vocabulary=MOD.vocabulary)
    return rel, cc


def test_message_carries_phase_and_bits_and_the_radio_counts_them():
    from runtime.commitment import SyncMsg

    plain = SyncMsg("carry", "f#1", "f", "front", "carrying", ("f", "b"), None, 3, 1.0)
    phased = plain._replace(phase=2, bits=1)
    assert phased.nbytes() == plain.nbytes() + 2
    assert plain._replace(phase=300, bits=1).nbytes() == plain.nbytes() + 3


def test_a_stale_older_phase_is_not_followed_and_a_newer_one_is():
    from rt_fixtures import msg

    rel, cc = _pair(CARRY)
    req = msg(cc, "f#1", "f", "front", "request", ["f", None], 1, 0.0)
    rel.receive(req, 0.05)
    rel.decide(0.1)  # accept
    assert rel.ctx.state == "accept"
    m = msg(cc, "f#1", "f", "front", "resting", ["f", "b"], 2, 0.2)._replace(phase=1, bits=0)
    rel.receive(m, 0.25)
    rel.decide(0.3)
    assert (rel.ctx.state, rel.ctx.phase) == ("resting", 1)
    # a duplicate of an older message (phase 0, carrying) is dropped by the seq filter
    old = msg(cc, "f#1", "f", "front", "carrying", ["f", "b"], 2, 0.15)._replace(phase=0)
    rel.receive(old, 0.35)
    rel.decide(0.4)
    assert (rel.ctx.state, rel.ctx.phase) == ("resting", 1)
    # carrying in phase 2 is ahead of resting in phase 1
    new = msg(cc, "f#1", "f", "front", "carrying", ["f", "b"], 3, 0.45)._replace(phase=2)
    rel.receive(new, 0.5)
    rel.decide(0.5)
    assert (rel.ctx.state, rel.ctx.phase) == ("carrying", 2)
