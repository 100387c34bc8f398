"""Conformance: every joint step the runtime takes is a step of the verifier's model.

The verifier (``relbeh_dsl.verify``) explores the joint model of one instance: two
robots, one-tick channels that may lose any message, a crash, and a free world (every
rule may hold or not). The runtime runs the same commitment on the scripted world with a
one-tick radio (latency exactly the decision period), random loss, random primitive
outcomes and sometimes a crash. Projected on the two robots' commitment states (idle
before the first instance, its state while in it, ``left(outcome)`` after), each
runtime tick must be an edge of the model's graph.
"""

from __future__ import annotations

import numpy as np
import pytest
from rt_fixtures import (
    FH_VOCAB,
    VOCAB,
    firsthome,
    integrated_pass,
    pass_commitment,
    pass_world,
    specs_for,
)

from relbeh_dsl.verify.explore import explore
from relbeh_dsl.verify.model import CheckOptions
from relbeh_dsl.verify.team import TeamModel
from runtime.engine import RuleBook, Simulation
from runtime.radio import Crash, RadioConfig
from runtime.scripted import Plan, ScriptedPrimitive, ScriptedWorld
from runtime.world import Status


def _edges(commitment, options: CheckOptions) -> set:
    """The model's graph projected on the two robots' states: a set of (from, to) pairs."""
    model = TeamModel(commitment, options)
    g = explore(model)
    assert g.complete
    proj = [tuple(model.state_name(loc.st) for loc in s.locs) for s in g.states]
    starts = [*g.succ_start, len(g.succ)]
    succ = g.succ
    return {(proj[i], proj[j]) for i in range(len(proj)) for j in succ[starts[i] : starts[i + 1]]}


def _project(rt, marks: dict, robot: str, instance: str) -> str:
    """``idle`` before the instance, its state while in it, ``left(outcome)`` after."""
    m = marks.get(robot)
    if m is not None:
        return m
    for e in rt.ended:
        if e.instance == instance:
            marks[robot] = f"left({e.outcome})"
            return marks[robot]
    if rt.instance == instance and rt.state is not None:
        return rt.state
    return "idle"


def _outcome(rng, p_fail):
    return Status.FAILURE if rng.random() < p_fail else Status.SUCCESS


def _pass_world(rng, integrated: bool):
    world = pass_world(extra={"r2": "attacker"} if integrated else None)
    world.plans["aimAndPass"] = Plan(
        float(rng.uniform(0.1, 1.5)),
        _outcome(rng, 0.2),
        on_end={"ball.kicked": True, "ball.controlled": False},
    )
    world.plans["intercept"] = Plan(float(rng.uniform(0.1, 1.5)), _outcome(rng, 0.3))
    if integrated:  # the kicker addresses r; r2 must stay out of it
        world.heuristics["pass_partner"] = lambda w, r, bb: "r"
        world.heuristics["receive_position"] = lambda w, r, bb: (1.2, 3.0)
        world.plans["goTo"] = Plan(float(rng.uniform(0.1, 1.5)), _outcome(rng, 0.2))
    return world, ("k", "r")


def _firsthome_world(rng):
    plans = {r: Plan(float(rng.uniform(0.2, 2.0)), _outcome(rng, 0.15)) for r in ("a", "b")}
    world = ScriptedWorld(
        {"a": "attacker", "b": "attacker"}, values={"a": {"ball.controlled": True}}
    )
    world.make_primitive = lambda robot, call, bb: ScriptedPrimitive(
        world, robot, call, plans[robot] if call.name == "goHome" else Plan()
    )
    return world, ("a", "b")


CASES = {
    "pass": (pass_commitment, VOCAB, lambda rng: _pass_world(rng, False), (0, None)),
    "integrated_pass": (integrated_pass, VOCAB, lambda rng: _pass_world(rng, True), (0, None)),
    "firsthome": (firsthome, FH_VOCAB, _firsthome_world, (0,)),
}


@pytest.mark.parametrize("name", list(CASES))
def test_every_runtime_joint_step_is_an_edge_of_the_verifier_graph(name):
    """Loss budget 0 (perfect radio: every follow at once) is checked against the
    loss-free model; lossy runs against the model with any losses (pass and integrated
    pass; FirstHome's lossy model is too large for a quick test)."""
    make_c, vocab, make_world, budgets = CASES[name]
    commitment = make_c()
    edges = {b: _edges(commitment, CheckOptions(loss=b, crash=True)) for b in budgets}
    rng = np.random.default_rng(11)
    book = RuleBook()
    seen = set()
    losses = [0.0, 0.2, 0.4] if None in budgets else [0.0]
    for trial in range(200):
        world, (a, b) = make_world(rng)
        crashes = ()
        if rng.random() < 0.3:
            crashes = (Crash(a if rng.random() < 0.5 else b, float(rng.uniform(0, 4))),)
        loss = float(rng.choice(losses))
        graph = edges[0 if loss == 0.0 else None]
        radio = RadioConfig(latency=(0.1, 0.1), loss=loss, crashes=crashes)
        sim = Simulation(
            world,
            specs_for(world, [commitment], vocabulary=vocab),
            radio,
            seed=trial,
            rulebook=book,
        )
        instance = f"{a}#1"  # the model covers one instance: the initiator's first request
        marks: dict[str, str] = {}
        prev = ("idle", "idle")
        for _ in range(100):
            rec = sim.step()
            cur = tuple(_project(rec.robot(r), marks, r, instance) for r in (a, b))
            step = (prev, cur)
            assert step in graph, (trial, loss, rec.t, step)
            seen.add(step)
            prev = cur
            if name == "integrated_pass":  # the unaddressed attacker never joins
                assert rec.robot("r2").commitment is None
    assert len(seen) > 25  # the runs cover a good part of the model's projected steps
