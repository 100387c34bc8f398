"""A role set's row running a nested commitment in the runtime (issue 13;
docs/protocol.md "Nested commitments", role sets).

tests/verify/rolesets/nested_squad.rb: a lead and a ``mates[2]`` set whose cells run an
inner ``spread`` binding ``runners = mates``, so ``mates[k]`` plays ``runners[k]``.
Scripted world, a tick cap on every run; the faults (loss, duplication, reordering, a
crash) are runtime.radio's.
"""

from __future__ import annotations

import pytest
from rt_fixtures import ROOT, ends_of, run_records, specs_for

from relbeh_dsl.compiler import compile_file
from runtime.engine import Simulation
from runtime.radio import Crash, RadioConfig
from runtime.scripted import Plan, ScriptedWorld
from runtime.stack import Stack
from runtime.world import Status

FIXED = RadioConfig(latency=(0.1, 0.1))
MOD = compile_file(ROOT / "tests" / "verify" / "rolesets" / "nested_squad.rb").module
SQUAD = MOD.commitment("squad")
ROBOTS = ("L", "m1", "m2")
CAP = 12.0  # simulated seconds: every run below ends by then


def squad_sim(radio=None, seed=1, runs=None):
    """L: a defender with the ball; m1, m2: attackers. ``runs``: each mate's intercept
    (seconds, result); the lead's pass takes 0.5 s."""
    runs = runs or {"m1": (0.6, Status.SUCCESS), "m2": (1.0, Status.SUCCESS)}

    def planner(robot, call):
        if call.name == "intercept":
            s, result = runs[robot]
            return Plan(s, result=result)
        if call.name == "aimAndPass":
            return Plan(0.5, on_end={"ball.kicked": True, "ball.controlled": False})
        return Plan()

    w = ScriptedWorld(
        {"L": "defender", "m1": "attacker", "m2": "attacker"},
        values={"L": {"ball.controlled": True}},
        heuristics={"pass_target": lambda w, r, bb: (1.0, 2.0)},
        planner=planner,
    )
    return Simulation(w, specs_for(w, [SQUAD], vocabulary=MOD.vocabulary), radio, seed=seed)


def first_squad(recs):
    """Each robot's ends of the first squad instance that formed, and of its spreads."""
    outer = next(
        e
        for r in ROBOTS
        for e in ends_of(recs, r)
        if e.commitment == "squad" and e.outcome != "none"
    )
    return {
        r: [e for e in ends_of(recs, r) if e.instance.split("/")[0] == outer.instance]
        for r in ROBOTS
    }


def run(sim, seconds=CAP):
    """Tick until every robot ended a squad with an outcome (the cap: ``seconds``)."""
    done: set[str] = set()

    def stop(rec):
        for t in rec.robots:
            if any(e.commitment == "squad" and e.outcome != "none" for e in t.ended):
                done.add(t.id)
        return done == set(ROBOTS)

    return run_records(sim, seconds, stop)


def test_the_set_binds_the_inner_set_member_by_member_and_all_end_done():
    sim = squad_sim(FIXED)
    assert isinstance(sim.relational("m1"), Stack)
    recs = run(sim)
    ends = first_squad(recs)
    outer_roles = {}
    for r in ROBOTS:
        # (a mate that lost the race for mates[1] was superseded, then took mates[2])
        (outer,) = [e for e in ends[r] if e.commitment == "squad" and e.outcome != "none"]
        (inner,) = [e for e in ends[r] if e.commitment == "spread"]
        assert (outer.outcome, inner.outcome) == ("done", "done"), ends[r]
        assert inner.instance == f"{outer.instance}/open@0"
        assert inner.t <= outer.t
        outer_roles[r] = (outer.role, inner.role)
    # mates[k] runs runners[k], whichever robot took mates[k] at setup
    assert sorted(outer_roles.values()) == [
        ("lead", "leader"),
        ("mates[1]", "runners[1]"),
        ("mates[2]", "runners[2]"),
    ]
    # the barrier: the spread ends only after the slower mate's run (1.0 s)
    (spread,) = [e for e in ends["L"] if e.commitment == "spread"]
    assert spread.t - spread.started >= 1.0 - 1e-6


def test_a_runner_that_fails_fails_the_spread_and_the_squad_for_all():
    sim = squad_sim(FIXED, runs={"m1": (0.6, Status.SUCCESS), "m2": (0.4, Status.FAILURE)})
    ends = first_squad(run(sim))
    for r in ROBOTS:
        outcomes = {e.commitment: e.outcome for e in ends[r]}
        assert outcomes == {"spread": "failed", "squad": "failed"}, ends[r]


def _lossy_instances(seed: int) -> dict[str, list]:
    radio = RadioConfig(latency=(0.1, 0.2), loss=0.2, duplicate=0.2, reorder=0.2)
    recs = run_records(squad_sim(radio, seed=seed), CAP)
    by_instance: dict[str, list] = {}
    for r in ROBOTS:
        for e in ends_of(recs, r):
            by_instance.setdefault(e.instance, []).append(e)
    return by_instance


@pytest.mark.parametrize("seed", range(8))
def test_under_loss_duplication_and_reordering_each_instance_agrees(seed):
    by_instance = _lossy_instances(seed)
    for inst in by_instance.values():
        outcomes = {e.outcome for e in inst if e.outcome != "none"}
        assert len(outcomes) <= 1, inst
    if not any("/" in i for i in by_instance):
        # no spread ran: then the squad never formed (three robots racing for two
        # member roles under 20 % loss can miss every 1.2 s window of the 12 s run;
        # an accept that never saw the squad form lapses with no outcome)
        assert all(e.outcome == "none" for inst in by_instance.values() for e in inst)


def test_under_loss_most_runs_reach_the_nested_spread():
    """The seeds above exercise the nested level, not only setup (7 of the 8 form the
    squad and run the spread within the cap; 200 seeds: about 60 %)."""
    ran = sum(any("/" in i for i in _lossy_instances(seed)) for seed in range(8))
    assert ran >= 6, ran


def test_a_crashed_mate_fails_the_spread_and_the_squad_of_the_others():
    crash_at = 1.2  # the spread has formed (open at ~0.4 s) and the runs take 0.6/1.0 s
    radio = RadioConfig(latency=(0.1, 0.1), crashes=(Crash("m2", at=crash_at, until=60.0),))
    sim = squad_sim(radio, runs={"m1": (3.0, Status.SUCCESS), "m2": (3.0, Status.SUCCESS)})
    recs = run_records(sim, CAP)
    timeout = SQUAD.params.contact_timeout
    for r in ("L", "m1"):  # both levels lose contact with m2, each after its timeout
        spread = next(e for e in ends_of(recs, r) if e.commitment == "spread")
        squad = next(e for e in ends_of(recs, r) if e.commitment == "squad" and e.outcome != "none")
        assert (spread.outcome, spread.reason) == ("failed", "lost_contact"), spread
        assert (squad.outcome, squad.reason) == ("failed", "lost_contact"), squad
        assert crash_at < spread.t <= squad.t <= crash_at + timeout + 0.2 + 1e-6
        assert sim.relational(r).depth() == 1
