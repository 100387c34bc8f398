"""Shared set-up for the runtime tests: the shipped commitments, compiled, and scripted worlds.

The commitments come from the real ``behaviours/*.rb`` files through the compiler, so
the runtime is tested on exactly what users run; :func:`source_commitment` compiles a
small ad-hoc behaviour for cases the shipped files do not contain (conflicts,
tiebreaks, three roles).
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

from relbeh_dsl import ir
from relbeh_dsl.compiler import compile_file, compile_source

ROOT = Path(__file__).resolve().parents[2]


@cache
def module(name: str) -> ir.Module:
    """The compiled ``behaviours/<name>.rb`` (must compile without errors)."""
    res = compile_file(ROOT / "behaviours" / f"{name}.rb")
    assert res.ok, [d.message for d in res.diagnostics]
    return res.module


@cache
def source_module(text: str) -> ir.Module:
    res = compile_source(text, "test.rb")
    assert res.ok, [d.message for d in res.diagnostics]
    return res.module


def source_commitment(text: str) -> ir.Commitment:
    return source_module(text).commitments[0]


def _commitment(file: str, params: ir.CommParams | None) -> ir.Commitment:
    c = module(file).commitment(file)
    return c if params is None else c.model_copy(update={"params": params})


def pass_commitment(params: ir.CommParams | None = None) -> ir.Commitment:
    """Tables 6.1/6.2 (behaviours/pass.rb)."""
    return _commitment("pass", params)


def integrated_pass(params: ir.CommParams | None = None) -> ir.Commitment:
    """Tables 6.3/6.4 (behaviours/integrated_pass.rb)."""
    return _commitment("integrated_pass", params)


def firsthome(params: ir.CommParams | None = None) -> ir.Commitment:
    """Tables 6.5/6.6 (behaviours/firsthome.rb)."""
    return _commitment("firsthome", params)


def trio() -> ir.Commitment:
    """The three-role commitment of ``tests/runtime/trio.rb``."""
    res = compile_file(Path(__file__).with_name("trio.rb"))
    assert res.ok, [d.message for d in res.diagnostics]
    (c,) = res.module.commitments
    return c


def pred(name: str) -> ir.PredicateCall:
    return ir.PredicateCall(name=name)


def call(name: str, *args: ir.Value) -> ir.PrimitiveCall:
    return ir.PrimitiveCall(name=name, args=tuple(args))


def policy(player_role: str, *entries: tuple[str, ir.Condition | None]) -> ir.IndividualPolicy:
    return ir.IndividualPolicy(
        player_role=player_role,
        entries=tuple(
            ir.PolicyEntry(
                primitive=call(n), condition=c if c is not None else ir.BoolConst(value=True)
            )
            for n, c in entries
        ),
    )


# --------------------------------------------------------------------------- scenarios

VOCAB = module("pass").vocabulary
FH_VOCAB = module("firsthome").vocabulary


def pass_world(
    kick_after: float = 1.0,
    intercept_after: float = 1.5,
    extra: dict | None = None,
    log: bool = False,
):
    """Kicker ``k`` (defender with the ball on its own half), receiver ``r`` (attacker)."""
    from runtime.scripted import Plan, ScriptedWorld

    robots = {"k": "defender", "r": "attacker", **(extra or {})}
    values = {
        "k": {"ball.controlled": True, "self.on_own_half": True},
        "r": {"self.on_own_half": False},
    }
    for rid in extra or {}:
        values[rid] = {"self.on_own_half": False}
    return ScriptedWorld(
        robots,
        values=values,
        plans={
            "aimAndPass": Plan(kick_after, on_end={"ball.kicked": True, "ball.controlled": False}),
            "intercept": Plan(intercept_after),
        },
        heuristics={"pass_target": lambda w, r, bb: (1.0, 2.0)},
        log=log,
    )


def specs_for(world, commitments, vocabulary=VOCAB, team="blue", policies=None):
    from runtime.engine import RobotSpec

    policies = policies or {}
    return [
        RobotSpec(
            rid, team, "", tuple(commitments), policies.get(world.player_role(rid)), vocabulary
        )
        for rid in world.robot_ids
    ]


def pass_sim(radio=None, seed: int = 1, params: ir.CommParams | None = None, world=None, **kw):
    from runtime.engine import Simulation

    world = world or pass_world(**kw)
    c = pass_commitment(params)
    return Simulation(world, specs_for(world, [c]), radio, seed=seed), world


def run_records(sim, seconds: float, stop=None) -> list:
    """Step ``sim`` for ``seconds`` (the tick cap) and return every record."""
    recs = []
    n = round(seconds / sim.dt)
    for _ in range(n):
        rec = sim.step()
        recs.append(rec)
        if stop is not None and stop(rec):
            break
    return recs


def events_of(recs, robot: str, prefix: str = "") -> list[tuple[float, str]]:
    return [(rec.t, e) for rec in recs for e in rec.robot(robot).events if e.startswith(prefix)]


def ends_of(recs, robot: str) -> list:
    return [e for rec in recs for e in rec.robot(robot).ended]


def unit_relational(
    commitment: ir.Commitment, robot: str, player_role: str, values=None, vocabulary=None
):
    """A lone relational layer over a blackboard, for message-level unit tests."""
    from runtime.blackboard import Blackboard
    from runtime.commitment import CompiledCommitment, Relational
    from runtime.conditions import ConditionCompiler, Ctx

    bb = Blackboard(robot)
    for k, v in (values or {}).items():
        bb.set(k, v, 0.0)
    ctx = Ctx(robot, bb, None)
    ctx.player_role = player_role
    cc = CompiledCommitment(commitment, ConditionCompiler(vocabulary or VOCAB))
    return Relational(robot, (cc,), ctx, lambda name: None), cc


def msg(cc, instance, sender, role, state, roles, seq, stamp, to=None):
    from runtime.commitment import SyncMsg

    return SyncMsg(cc.name, instance, sender, role, state, tuple(roles), to, seq, stamp)
