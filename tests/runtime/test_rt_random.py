"""Seeded randomized test: 10,000 pass commitments over a faulty radio.

Each trial draws a radio (0-50 % loss, duplication, reordering, sometimes burst loss)
and sometimes a robot that crashes, goes silent or goes deaf, plus random primitive
durations and failures, then runs the simple pass on the scripted world until nobody
who is up is in a commitment (cap 30 simulated seconds). Invariant checked for every
commitment instance: once a robot's partner has left it (ended its part, or crashed or
went silent for longer than the timeout), the robot is no longer committed after
``contact.timeout`` plus one tick. The test prints how the runs ended, and by which rule.
"""

from __future__ import annotations

import time
from collections import Counter, defaultdict

import numpy as np
from rt_fixtures import pass_commitment, pass_world, specs_for

from runtime.engine import RuleBook, Simulation
from runtime.radio import BurstLoss, Crash, RadioConfig
from runtime.scripted import Plan
from runtime.world import Status

TRIALS = 10_000
CAP = 30.0
DT = 0.1


def _trial_setup(rng: np.random.Generator):
    crashes = ()
    u = rng.random()
    if u < 0.45:
        who = "k" if rng.random() < 0.5 else "r"
        at = float(rng.uniform(0.0, 5.0))
        until = None if rng.random() < 0.5 else at + float(rng.uniform(0.3, 4.0))
        kind = rng.random()
        crashes = (Crash(who, at, until, silent=0.6 <= kind < 0.8, deaf=kind >= 0.8),)
    burst = None
    if rng.random() < 0.2:
        burst = BurstLoss(float(rng.uniform(1.0, 5.0)), float(rng.uniform(0.2, 1.5)), 1.0)
    radio = RadioConfig(
        latency=(0.1, 0.2),
        loss=float(rng.uniform(0.0, 0.5)),
        duplicate=float(rng.uniform(0.0, 0.3)),
        reorder=float(rng.uniform(0.0, 0.3)),
        burst=burst,
        crashes=crashes,
    )
    kick = Plan(
        float(rng.uniform(0.2, 2.0)),
        Status.FAILURE if rng.random() < 0.1 else Status.SUCCESS,
        on_end={"ball.kicked": True, "ball.controlled": False},
    )
    catch = Plan(
        float(rng.uniform(0.3, 2.5)), Status.FAILURE if rng.random() < 0.3 else Status.SUCCESS
    )
    return radio, kick, catch


def _left_times(crashes, deadline_pad):
    """robot -> times it stopped speaking for good enough (crash/silent lasting the timeout)."""
    out = defaultdict(list)
    for c in crashes:
        if c.deaf:
            continue
        if c.until is None or c.until - c.at > deadline_pad:
            out[c.robot].append(c.at)
    return out


def _down_between(crashes, robot, a, b):
    return any(
        c.robot == robot and c.crash and c.at < b and (c.until is None or c.until > a)
        for c in crashes
    )


def test_ten_thousand_commitments_with_faults(capsys):
    rng = np.random.default_rng(2026)
    book = RuleBook()
    commitment = pass_commitment()
    timeout = commitment.params.contact_timeout
    bound = timeout + DT + 1e-6
    runs, ends_by, violations, committed_runs = Counter(), Counter(), [], 0
    t0 = time.perf_counter()
    for trial in range(TRIALS):
        radio, kick, catch = _trial_setup(rng)
        world = pass_world()
        world.plans["aimAndPass"] = kick
        world.plans["intercept"] = catch
        sim = Simulation(world, specs_for(world, [commitment]), radio, seed=trial, rulebook=book)
        ended = []  # (Ended, rule that led to the end state)
        last_rule: dict[str, str] = {}
        members = defaultdict(dict)  # instance -> robot -> first tick seen committed
        state = {"any_end": False}

        def sink(rec, ended=ended, last_rule=last_rule, members=members, state=state):
            for rt in rec.robots:
                for e in rt.events:
                    if e.startswith(("switch:", "follow:", "tiebreak:")):
                        last_rule[rt.id] = e
                if rt.instance is not None and rt.state != "request":
                    members[rt.instance].setdefault(rt.id, rec.t)
                for e in rt.ended:
                    ended.append((e, last_rule.pop(rt.id, "-")))
                    state["any_end"] = True

        def stop(rec, state=state):
            return state["any_end"] and all(rt.commitment is None for rt in rec.robots if rt.up)

        sim.run(CAP, sink=sink, stop=stop)
        t_end = sim.summary.t_end

        # ---- the invariant, per instance and robot
        left = _left_times(radio.crashes, bound)
        by_inst = defaultdict(dict)
        for e, _ in ended:
            by_inst[e.instance].setdefault(e.robot, e)
        for inst, robots in members.items():
            if len(robots) < 2:
                continue
            for me, partner in (("k", "r"), ("r", "k")):
                if me not in robots or partner not in robots:
                    continue
                pe = by_inst[inst].get(partner)
                candidates = [pe.t] if pe is not None else []
                candidates += [t for t in left[partner] if t >= robots[partner] - 1e-9]
                if not candidates:
                    continue
                gone = min(candidates)
                mine = by_inst[inst].get(me)
                my_end = mine.t if mine is not None else t_end
                if mine is None and t_end - gone <= bound:
                    continue  # the run stopped before the deadline
                if my_end - gone > bound and not _down_between(radio.crashes, me, gone, my_end):
                    violations.append((trial, inst, me, gone, my_end))

        # ---- what happened
        if not members:
            runs["no commitment"] += 1
            continue
        committed_runs += 1
        outcomes = sorted({e.outcome for e, _ in ended if e.instance in members})
        runs["+".join(outcomes) or "unended"] += 1
        for e, rule in ended:
            if e.instance in members:
                ends_by[
                    (e.outcome, e.reason, rule.split(":")[0] if rule.startswith("follow") else rule)
                ] += 1
    wall = time.perf_counter() - t0
    with capsys.disabled():
        print(
            f"\n{TRIALS} randomized pass trials in {wall:.1f} s; {committed_runs} reached a commitment"
        )
        for k, n in runs.most_common():
            print(f"  runs ending {k:<22} {n:6d}")
        for (outcome, reason, rule), n in ends_by.most_common():
            print(f"  robot ends {outcome:<6} {reason:<14} via {rule:<28} {n:6d}")
    assert violations == [], violations[:5]
    assert committed_runs > TRIALS // 2
    assert runs["done"] > 0 and ends_by and any(k[0] == "failed" for k in ends_by)


def test_rival_acceptors_under_faults_never_share_a_role():
    """Two attackers answer each broadcast request; under loss, duplication, reordering
    and crashes, at most one robot per role of an instance ever reaches the Loop phase,
    and the loser always ends (superseded, or lost contact) without entering it."""
    rng = np.random.default_rng(7)
    book = RuleBook()
    commitment = pass_commitment()
    loops = set(commitment.loop_states)
    reasons = Counter()
    for trial in range(1000):
        radio, kick, catch = _trial_setup(rng)
        if radio.crashes and rng.random() < 0.5:
            c = radio.crashes[0]
            radio = RadioConfig(
                loss=radio.loss,
                duplicate=radio.duplicate,
                reorder=radio.reorder,
                crashes=(Crash("r2", c.at, c.until, c.silent, c.deaf),),
            )
        world = pass_world(extra={"r2": "attacker"})
        world.plans["aimAndPass"] = kick
        world.plans["intercept"] = catch
        sim = Simulation(world, specs_for(world, [commitment]), radio, seed=trial, rulebook=book)
        in_loop = defaultdict(set)  # (instance, role) -> robots seen in a loop state
        seen = {"end": False}

        def sink(rec, in_loop=in_loop, seen=seen):
            for rt in rec.robots:
                if rt.state in loops:
                    in_loop[(rt.instance, rt.role)].add(rt.id)
                for e in rt.ended:
                    reasons[(e.role, e.outcome, e.reason)] += 1
                    seen["end"] = True

        def stop(rec, seen=seen):
            return seen["end"] and all(rt.commitment is None for rt in rec.robots if rt.up)

        sim.run(15.0, sink=sink, stop=stop)
        shared = {k: v for k, v in in_loop.items() if len(v) > 1}
        assert not shared, (trial, shared)
    assert reasons[("receiver", "none", "superseded")] > 0
    assert any(k[0] == "receiver" and k[1] == "done" for k in reasons)


def test_three_robot_commitments_under_faults_leave_within_the_bound():
    """The N-ary extension under loss, duplication, reordering and crashes: once any
    partner has left an instance, no robot stays in it longer than contact.timeout
    plus one tick."""
    from rt_fixtures import trio

    from runtime.scripted import ScriptedWorld

    three = trio()
    bound = three.params.contact_timeout + DT + 1e-6
    rng = np.random.default_rng(99)
    book = RuleBook()
    ends = Counter()
    for trial in range(600):
        radio, _, _ = _trial_setup(rng)
        if radio.crashes:
            c = radio.crashes[0]
            who = ("L", "x", "y")[int(rng.integers(3))]
            radio = RadioConfig(
                loss=radio.loss,
                duplicate=radio.duplicate,
                reorder=radio.reorder,
                crashes=(Crash(who, c.at, c.until, c.silent, c.deaf),),
            )
        plan = Plan(
            float(rng.uniform(0.2, 2.0)), Status.FAILURE if rng.random() < 0.2 else Status.SUCCESS
        )
        world = ScriptedWorld(
            {"L": "defender", "x": "attacker", "y": "attacker"},
            values={"L": {"ball.controlled": True}},
            plans={"intercept": plan},
        )
        sim = Simulation(world, specs_for(world, [three]), radio, seed=trial, rulebook=book)
        ended = []
        sim.run(
            10.0,
            sink=lambda rec, ended=ended: ended.extend(e for rt in rec.robots for e in rt.ended),
        )
        left = _left_times(radio.crashes, bound)
        by_inst = defaultdict(dict)
        for e in ended:
            if e.reason != "superseded":
                by_inst[e.instance].setdefault(e.robot, e)
            ends[(e.role, e.outcome, e.reason)] += 1
        for inst, robots in by_inst.items():
            for me, mine in robots.items():
                gone = [e.t for r, e in robots.items() if r != me]
                gone += [t for r in robots if r != me for t in left[r] if t >= mine.started]
                gone = [t for t in gone if t < mine.t]
                if gone and not _down_between(radio.crashes, me, min(gone), mine.t):
                    assert mine.t - min(gone) <= bound, (trial, inst, me, min(gone), mine.t)
    assert any(k[1] == "done" for k in ends) and any(k[2] == "lost_contact" for k in ends)
