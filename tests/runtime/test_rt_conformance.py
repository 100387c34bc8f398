"""Conformance: every joint step the runtime takes is a step of the verifier's model.

The verifier (``relbeh_dsl.verify``) explores the joint model of one pass instance: two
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
from rt_fixtures import pass_commitment, pass_world, specs_for

from relbeh_dsl.verify.explore import explore
from relbeh_dsl.verify.model import CheckOptions, JointModel
from runtime.engine import RuleBook, Simulation
from runtime.radio import Crash, RadioConfig
from runtime.scripted import Plan
from runtime.world import Status


def _edges(options: CheckOptions) -> set:
    """The model's graph projected on the two robots' states: a set of (from, to) pairs."""
    model = JointModel(pass_commitment(), options)
    g = explore(model)
    assert g.complete
    proj = [(model.state_name(s[0]), model.state_name(s[5])) for s in g.states]
    starts = [*g.succ_start, len(g.succ)]
    succ = g.succ
    return {(proj[i], proj[j]) for i in range(len(proj)) for j in succ[starts[i] : starts[i + 1]]}


@pytest.fixture(scope="module")
def model_edges():
    """Per loss budget: 0 (a perfect radio: every follow must happen at once) and any."""
    return {
        0: _edges(CheckOptions(loss=0, crash=True)),
        None: _edges(CheckOptions(loss=None, crash=True)),
    }


INSTANCE = "k#1"  # the model covers one instance: the kicker's first request


def _project(rt, marks: dict, robot: str) -> str:
    """``idle`` before the instance, its state while in it, ``left(outcome)`` after."""
    m = marks.get(robot)
    if m is not None:
        return m
    for e in rt.ended:
        if e.instance == INSTANCE:
            marks[robot] = f"left({e.outcome})"
            return marks[robot]
    if rt.instance == INSTANCE and rt.state is not None:
        return rt.state
    return "idle"


def test_every_runtime_joint_step_is_an_edge_of_the_verifier_graph(model_edges):
    rng = np.random.default_rng(11)
    book = RuleBook()
    commitment = pass_commitment()
    seen = set()
    for trial in range(300):
        crashes = ()
        if rng.random() < 0.3:
            crashes = (Crash("k" if rng.random() < 0.5 else "r", float(rng.uniform(0, 4))),)
        loss = float(rng.choice([0.0, 0.2, 0.4]))
        edges = model_edges[0 if loss == 0.0 else None]
        radio = RadioConfig(latency=(0.1, 0.1), loss=loss, crashes=crashes)
        world = pass_world()
        world.plans["aimAndPass"] = Plan(
            float(rng.uniform(0.1, 1.5)),
            Status.FAILURE if rng.random() < 0.2 else Status.SUCCESS,
            on_end={"ball.kicked": True, "ball.controlled": False},
        )
        world.plans["intercept"] = Plan(
            float(rng.uniform(0.1, 1.5)), Status.FAILURE if rng.random() < 0.3 else Status.SUCCESS
        )
        sim = Simulation(world, specs_for(world, [commitment]), radio, seed=trial, rulebook=book)
        marks: dict[str, str] = {}
        prev = ("idle", "idle")
        for _ in range(100):
            rec = sim.step()
            cur = tuple(_project(rec.robot(r), marks, r) for r in ("k", "r"))
            step = (prev, cur)
            assert step in edges, (trial, loss, rec.t, step)
            seen.add(step)
            prev = cur
    assert len(seen) > 40  # the runs cover a good part of the model's projected steps
