"""Hand-built IR for the runtime tests: the soccer vocabulary and the thesis' commitments.

The same shapes the compiler produces for ``behaviours/pass.rb`` (Tables 6.1/6.2),
``integrated_pass.rb`` (Tables 6.3/6.4) and ``firsthome.rb`` (Tables 6.5/6.6), so the
runtime tests do not depend on the compiler.
"""

from __future__ import annotations

from relbeh_dsl import ir

B = ir.ValueType.BOOL
PT = ir.TypeRef(type=ir.ValueType.POINT)
LEN = ir.TypeRef(type=ir.ValueType.NUMBER, dimension=ir.Dimension.LENGTH)


def soccer_vocabulary() -> ir.Vocabulary:
    preds = [
        ("has_ball", "ball.controlled"),
        ("ball_visible", "ball.visible"),
        ("ball_kicked", "ball.kicked"),
        ("on_own_half", "self.on_own_half"),
        ("ball_moving", "ball.moving"),
        ("closest_to_ball", "team.closest_to_ball"),
        ("at_home", "self.at_home"),
    ]
    predicates = [ir.PredicateDef(name=n, key=k) for n, k in preds]
    predicates.append(
        ir.PredicateDef(
            name="near",
            params=(ir.Parameter(name="target", type=PT), ir.Parameter(name="within", type=LEN)),
        )
    )
    return ir.Vocabulary(
        name="soccer",
        player_roles=("defender", "attacker", "goalkeeper"),
        symbols=(
            ir.SymbolDef(
                name="defender", type=ir.TypeRef(type=ir.ValueType.SYMBOL), group="player_role"
            ),
            ir.SymbolDef(
                name="attacker", type=ir.TypeRef(type=ir.ValueType.SYMBOL), group="player_role"
            ),
            ir.SymbolDef(
                name="goalkeeper", type=ir.TypeRef(type=ir.ValueType.SYMBOL), group="player_role"
            ),
            ir.SymbolDef(
                name="own_goal", type=PT, group="point", point=ir.PointLiteral(x=-4.5, y=0)
            ),
            ir.SymbolDef(
                name="opponent_goal", type=PT, group="point", point=ir.PointLiteral(x=4.5, y=0)
            ),
            ir.SymbolDef(
                name="field_centre", type=PT, group="point", point=ir.PointLiteral(x=0, y=0)
            ),
        ),
        predicates=tuple(predicates),
        quantities=(
            ir.QuantityDef(name="ball_distance", type=LEN, key="ball.distance"),
            ir.QuantityDef(
                name="ball_speed",
                type=ir.TypeRef(type=ir.ValueType.NUMBER, dimension=ir.Dimension.SPEED),
                key="ball.speed",
            ),
            ir.QuantityDef(name="ball_position", type=PT, key="ball.position"),
            ir.QuantityDef(name="position", type=PT, key="self.position"),
            ir.QuantityDef(
                name="heading",
                type=ir.TypeRef(type=ir.ValueType.NUMBER, dimension=ir.Dimension.ANGLE),
                key="self.heading",
            ),
            ir.QuantityDef(name="home", type=PT, key="self.home"),
        ),
        heuristics=(
            ir.HeuristicDef(name="pass_target", type=PT),
            ir.HeuristicDef(name="pass_partner", type=ir.TypeRef(type=ir.ValueType.ROBOT)),
            ir.HeuristicDef(name="receive_position", type=PT),
        ),
        primitives=tuple(
            ir.PrimitiveDef(name=n, params=ps)
            for n, ps in [
                ("standBy", ()),
                ("goTo", (ir.Parameter(name="target", type=PT),)),
                ("goHome", ()),
                ("wander", ()),
                ("getClose2Ball", ()),
                ("intercept", ()),
                ("aimAndPass", (ir.Parameter(name="target", type=PT),)),
                ("dribble", (ir.Parameter(name="target", type=PT),)),
            ]
        ),
    )


def pred(name: str) -> ir.PredicateCall:
    return ir.PredicateCall(name=name)


def AND(*args: ir.Condition) -> ir.And:
    return ir.And(args=tuple(args))


def NOT(arg: ir.Condition) -> ir.Not:
    return ir.Not(arg=arg)


def call(name: str, *args: ir.Value) -> ir.PrimitiveCall:
    return ir.PrimitiveCall(name=name, args=tuple(args))


def _loop(name: str, *preds: str, alternatives: tuple[str, ...] = ()) -> ir.CommitmentState:
    return ir.CommitmentState(
        name=name, phase=ir.Phase.LOOP, predecessors=tuple(preds), alternatives=alternatives
    )


def _fixed(name: str, phase: ir.Phase) -> ir.CommitmentState:
    return ir.CommitmentState(name=name, phase=phase)


def pass_commitment(params: ir.CommParams | None = None, name: str = "pass") -> ir.Commitment:
    """Tables 6.1/6.2, as the sketch in the brief reads."""
    failed = ir.BehaviourEnded(status="failure")
    return ir.Commitment(
        name=name,
        roles=("kicker", "receiver"),
        initiator="kicker",
        params=params or ir.CommParams(),
        states=(
            _fixed("request", ir.Phase.SETUP),
            _fixed("accept", ir.Phase.SETUP),
            _loop("preparing", "accept"),
            _loop("intercept", "preparing"),
            _fixed("done", ir.Phase.END),
            _fixed("failed", ir.Phase.END),
        ),
        setup=(
            ir.SetupRule(
                id=f"{name}.request",
                kind="request",
                condition=AND(
                    ir.PlayerRoleIs(player_role="defender"), pred("has_ball"), pred("on_own_half")
                ),
            ),
            ir.SetupRule(
                id=f"{name}.accept",
                kind="accept",
                condition=AND(
                    ir.StateIs(role="kicker", states=("request",)),
                    ir.PlayerRoleIs(player_role="attacker"),
                    NOT(pred("on_own_half")),
                ),
            ),
        ),
        rules=(
            ir.SwitchRule(
                id=f"{name}.switch.0",
                target="preparing",
                sources=("accept",),
                condition=AND(
                    ir.RoleIs(role="kicker"), ir.StateIs(role="receiver", states=("accept",))
                ),
            ),
            ir.SwitchRule(
                id=f"{name}.switch.1",
                target="intercept",
                sources=("preparing",),
                condition=AND(
                    ir.RoleIs(role="kicker"),
                    ir.BehaviourIs(primitive="aimAndPass"),
                    pred("ball_kicked"),
                ),
            ),
            ir.SwitchRule(
                id=f"{name}.switch.2",
                target="done",
                sources=("intercept",),
                condition=AND(
                    ir.RoleIs(role="receiver"),
                    ir.BehaviourEnded(status="success", primitive="intercept"),
                ),
            ),
            ir.SwitchRule(
                id=f"{name}.switch.3",
                target="failed",
                sources=("preparing", "intercept"),
                condition=failed,
            ),
        ),
        table=(
            ir.TableCell(
                role="kicker",
                state="preparing",
                primitive=call("aimAndPass", ir.HeuristicRef(name="pass_target")),
            ),
            ir.TableCell(role="kicker", state="intercept", primitive=call("standBy")),
            ir.TableCell(role="receiver", state="preparing", primitive=call("standBy")),
            ir.TableCell(role="receiver", state="intercept", primitive=call("intercept")),
        ),
    )


def integrated_pass(params: ir.CommParams | None = None) -> ir.Commitment:
    """Tables 6.3/6.4: the kicker picks its partner (addressed request)."""
    base = pass_commitment(params, name="integrated_pass")
    setup = (
        ir.SetupRule(
            id="integrated_pass.request",
            kind="request",
            condition=AND(
                ir.PlayerRoleIs(player_role="defender"), pred("has_ball"), pred("on_own_half")
            ),
            to="pass_partner",
        ),
        ir.SetupRule(
            id="integrated_pass.accept",
            kind="accept",
            condition=AND(ir.StateIs(role="kicker", states=("request",)), ir.AddressedToMe()),
        ),
    )
    rules = list(base.rules)
    rules[2] = ir.SwitchRule(
        id="integrated_pass.switch.2",
        target="done",
        sources=("intercept",),
        condition=AND(ir.RoleIs(role="receiver"), ir.BehaviourIs(primitive="intercept")),
    )
    table = list(base.table)
    table[2] = ir.TableCell(
        role="receiver",
        state="preparing",
        primitive=call("goTo", ir.HeuristicRef(name="receive_position")),
    )
    return base.model_copy(
        update={"base": "pass", "setup": setup, "rules": tuple(rules), "table": tuple(table)}
    )


def firsthome(params: ir.CommParams | None = None) -> ir.Commitment:
    """Tables 6.5/6.6: parallel states waiting1 | waiting2."""
    ok_home = ir.BehaviourEnded(status="success", primitive="goHome")
    return ir.Commitment(
        name="firsthome",
        roles=("agent1", "agent2"),
        initiator="agent1",
        params=params or ir.CommParams(),
        states=(
            _fixed("request", ir.Phase.SETUP),
            _fixed("accept", ir.Phase.SETUP),
            _loop("gohome", "accept"),
            _loop("waiting1", "gohome", alternatives=("waiting2",)),
            _loop("waiting2", "gohome", alternatives=("waiting1",)),
            _fixed("done", ir.Phase.END),
            _fixed("failed", ir.Phase.END),
        ),
        setup=(
            ir.SetupRule(id="firsthome.request", kind="request", condition=pred("has_ball")),
            ir.SetupRule(
                id="firsthome.accept",
                kind="accept",
                condition=ir.StateIs(role="agent1", states=("request",)),
            ),
        ),
        rules=(
            ir.SwitchRule(
                id="firsthome.switch.0",
                target="gohome",
                sources=("accept",),
                condition=AND(
                    ir.RoleIs(role="agent1"), ir.StateIs(role="agent2", states=("accept",))
                ),
            ),
            ir.SwitchRule(
                id="firsthome.switch.1",
                target="waiting1",
                sources=("gohome",),
                condition=AND(ir.RoleIs(role="agent1"), ok_home),
            ),
            ir.SwitchRule(
                id="firsthome.switch.2",
                target="waiting2",
                sources=("gohome",),
                condition=AND(ir.RoleIs(role="agent2"), ok_home),
            ),
            ir.SwitchRule(
                id="firsthome.switch.3",
                target="done",
                sources=("waiting2",),
                condition=AND(ir.RoleIs(role="agent1"), ok_home),
            ),
            ir.SwitchRule(
                id="firsthome.switch.4",
                target="done",
                sources=("waiting1",),
                condition=AND(ir.RoleIs(role="agent2"), ok_home),
            ),
            ir.SwitchRule(
                id="firsthome.switch.5",
                target="failed",
                sources=("gohome", "waiting1", "waiting2"),
                condition=ir.BehaviourEnded(status="failure"),
            ),
        ),
        table=(
            ir.TableCell(role="agent1", state="gohome", primitive=call("goHome")),
            ir.TableCell(role="agent1", state="waiting1", primitive=call("standBy")),
            ir.TableCell(role="agent1", state="waiting2", primitive=call("goHome")),
            ir.TableCell(role="agent2", state="gohome", primitive=call("goHome")),
            ir.TableCell(role="agent2", state="waiting1", primitive=call("goHome")),
            ir.TableCell(role="agent2", state="waiting2", primitive=call("standBy")),
        ),
    )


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

VOCAB = soccer_vocabulary()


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
