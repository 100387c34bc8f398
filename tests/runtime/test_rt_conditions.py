"""Conditions compiled from the typed IR into closures: every node kind, missing values."""

from __future__ import annotations

import math

import pytest
from rt_fixtures import VOCAB

from relbeh_dsl import ir
from runtime.blackboard import Blackboard
from runtime.conditions import ConditionCompiler, ConditionError, Ctx


class FakeWorld:
    def __init__(self):
        self.calls = []

    def heuristic(self, robot, name, bb):
        self.calls.append(("h", robot, name))
        return {"pass_target": (1.0, 2.0), "pass_partner": "r9"}.get(name)

    def predicate(self, robot, name, args, bb):
        self.calls.append(("p", robot, name, args))
        (x, y), within = args
        px, py = bb.get("self.position")
        return math.hypot(px - x, py - y) <= within


def _ctx(**values):
    bb = Blackboard("me")
    for k, v in values.items():
        bb.set(k, v, 1.0)
    ctx = Ctx("me", bb, FakeWorld())
    ctx.now = 3.0
    return ctx


def C(cond, vocab=VOCAB):
    return ConditionCompiler(vocab).condition(cond)


P = ir.PredicateCall
Q = lambda name: ir.QuantityRef(name=name, key=VOCAB.quantity(name).key)  # noqa: E731


def test_key_predicates_read_the_blackboard_missing_is_false():
    f = C(P(name="has_ball"))
    assert f(_ctx(**{"ball.controlled": True}))
    assert not f(_ctx(**{"ball.controlled": False}))
    assert not f(_ctx())


def test_and_or_not_const_of_any_width():
    t, fl = ir.BoolConst(value=True), ir.BoolConst(value=False)
    ctx = _ctx()
    for n in range(1, 7):
        assert C(ir.And(args=(t,) * n))(ctx)
        assert not C(ir.And(args=(t,) * (n - 1) + (fl,)))(ctx)
        assert C(ir.Or(args=(fl,) * (n - 1) + (t,)))(ctx)
        assert not C(ir.Or(args=(fl,) * n))(ctx)
    assert C(ir.Not(arg=fl))(ctx) and not C(ir.Not(arg=t))(ctx)
    assert C(ir.And(args=()))(ctx) and not C(ir.Or(args=()))(ctx)


def test_and_short_circuits():
    ctx = _ctx(**{"self.position": (0.0, 0.0)})
    near = P(
        name="near",
        args=(ir.PointLiteral(x=0, y=0), ir.Number(value=1.0, dimension=ir.Dimension.LENGTH)),
    )
    C(ir.And(args=(ir.BoolConst(value=False), near)))(ctx)
    assert ctx.world.calls == []


def test_compare_numbers_and_missing_operands():
    lt = C(ir.Compare(op="<", left=Q("ball_distance"), right=ir.Number(value=1.0)))
    assert lt(_ctx(**{"ball.distance": 0.5}))
    assert not lt(_ctx(**{"ball.distance": 1.5}))
    assert not lt(_ctx())  # never written: false, whatever the operator
    ge = C(ir.Compare(op=">=", left=ir.Number(value=2.0), right=Q("ball_speed")))
    assert ge(_ctx(**{"ball.speed": 2.0})) and not ge(_ctx(**{"ball.speed": 2.5}))
    both = C(ir.Compare(op="!=", left=Q("ball_speed"), right=Q("ball_distance")))
    assert both(_ctx(**{"ball.speed": 1.0, "ball.distance": 2.0}))
    assert not both(_ctx(**{"ball.speed": 1.0}))


def test_symbols_and_points_compare_by_value():
    eq = C(ir.Compare(op="==", left=Q("ball_position"), right=ir.SymbolRef(name="opponent_goal")))
    assert eq(_ctx(**{"ball.position": (4.5, 0.0)}))
    assert not eq(_ctx(**{"ball.position": (4.4, 0.0)}))


def test_heuristics_and_native_predicates_ask_the_world():
    h = C(
        ir.Compare(
            op="==", left=ir.HeuristicRef(name="pass_target"), right=ir.PointLiteral(x=1, y=2)
        )
    )
    ctx = _ctx(**{"self.position": (0.5, 0.0)})
    assert h(ctx) and ctx.world.calls[0] == ("h", "me", "pass_target")
    near = C(
        P(
            name="near",
            args=(
                ir.SymbolRef(name="field_centre"),
                ir.Number(value=1.0, dimension=ir.Dimension.LENGTH),
            ),
        )
    )
    assert near(ctx)
    assert ctx.world.calls[-1] == ("p", "me", "near", ((0.0, 0.0), 1.0))
    ctx.bb.set("self.position", (3.0, 0.0), 2.0)
    assert not near(ctx)


def test_time_in_state_and_age():
    ctx = _ctx(**{"ball.position": (0.0, 0.0)})
    ctx.entered_at = 1.5
    tis = C(ir.Compare(op=">", left=ir.TimeInState(), right=ir.Number(value=1.0)))
    assert tis(ctx)
    ctx.entered_at = 2.5
    assert not tis(ctx)
    age = C(
        ir.Compare(op="<=", left=ir.Age(quantity=Q("ball_position")), right=ir.Number(value=2.0))
    )
    assert age(ctx)  # written at 1.0, now 3.0
    ctx.now = 3.5
    assert not age(ctx)
    never = C(ir.Compare(op="<", left=ir.Age(quantity=Q("ball_speed")), right=ir.Number(value=1e9)))
    assert not never(ctx)  # never written: age is infinite


def test_protocol_facts_roles_states_behaviour():
    ctx = _ctx()
    ctx.role, ctx.state, ctx.known = "kicker", "preparing", {"receiver": "accept"}
    ctx.player_role, ctx.primitive, ctx.status = "defender", "aimAndPass", "running"
    assert C(ir.RoleIs(role="kicker"))(ctx) and not C(ir.RoleIs(role="receiver"))(ctx)
    assert C(ir.PlayerRoleIs(player_role="defender"))(ctx)
    assert C(ir.StateIs(role="receiver", states=("accept",)))(ctx)  # partner: last heard
    assert C(ir.StateIs(role="kicker", states=("preparing", "intercept")))(ctx)  # mine
    assert not C(ir.StateIs(role="receiver", states=("preparing",)))(ctx)
    assert C(ir.BehaviourIs(primitive="aimAndPass"))(ctx)
    ok = C(ir.BehaviourEnded(status="success", primitive="aimAndPass"))
    any_fail = C(ir.BehaviourEnded(status="failure"))
    assert not ok(ctx) and not any_fail(ctx)
    ctx.status = "success"
    assert ok(ctx)
    ctx.primitive = "standBy"
    assert not ok(ctx)  # the success belongs to the primitive running now
    ctx.status = "failure"
    assert any_fail(ctx)
    assert not C(ir.AddressedToMe())(ctx)
    ctx.addressed = True
    assert C(ir.AddressedToMe())(ctx)


def test_predicate_macros_expand_once_and_recursion_is_refused():
    macro = ir.PredicateDef(
        name="ready", definition=ir.And(args=(P(name="has_ball"), P(name="on_own_half")))
    )
    vocab = VOCAB.model_copy(update={"predicates": (*VOCAB.predicates, macro)})
    f = C(P(name="ready"), vocab)
    assert f(_ctx(**{"ball.controlled": True, "self.on_own_half": True}))
    assert not f(_ctx(**{"ball.controlled": True}))
    loop = ir.PredicateDef(name="loop", definition=ir.Not(arg=P(name="loop")))
    bad = VOCAB.model_copy(update={"predicates": (*VOCAB.predicates, loop)})
    with pytest.raises(ConditionError, match="recursive"):
        C(P(name="loop"), bad)


def test_unknown_predicate_is_an_error_not_a_silent_false():
    with pytest.raises(ConditionError, match="not in vocabulary"):
        C(P(name="teleported"))


def test_the_engine_never_uses_eval_or_exec():
    import re
    from pathlib import Path

    import runtime

    here = Path(runtime.__file__).parent
    mine = ["conditions", "commitment", "engine", "individual", "radio", "trace", "scripted"]
    for name in mine:
        src = (here / f"{name}.py").read_text()
        assert not re.search(r"\b(eval|exec|compile)\(", src), name
