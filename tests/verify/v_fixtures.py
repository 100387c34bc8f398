"""Hand-built IR of the thesis' commitments (Tables 6.1-6.6), as the compiler lowers them.

Used until (and beside) the shipped ``behaviours/*.rb``: the verifier is tested on the
thesis' own rules, flaws included, and on seeded-bug variants.
"""

from __future__ import annotations

from relbeh_dsl import ir

P = ir.Phase


def pred(name: str) -> ir.PredicateCall:
    return ir.PredicateCall(name=name)


def both(*args: ir.Condition) -> ir.And:
    return ir.And(args=args)


def _states(loop: list[tuple[str, tuple[str, ...], tuple[str, ...]]]) -> tuple:
    out = [
        ir.CommitmentState(name="request", phase=P.SETUP),
        ir.CommitmentState(name="accept", phase=P.SETUP),
    ]
    out += [
        ir.CommitmentState(name=n, phase=P.LOOP, predecessors=pre, alternatives=alt)
        for n, pre, alt in loop
    ]
    out += [
        ir.CommitmentState(name="done", phase=P.END),
        ir.CommitmentState(name="failed", phase=P.END),
    ]
    return tuple(out)


def _table(roles, states, cells) -> tuple:
    return tuple(
        ir.TableCell(role=r, state=s, primitive=ir.PrimitiveCall(name=p) if p else None)
        for r, row in zip(roles, cells, strict=True)
        for s, p in zip(states, row, strict=True)
    )


def simple_pass(**params) -> ir.Commitment:
    """The simple pass of §6.2.1 (Tables 6.1, 6.2), exactly as the thesis states it."""
    roles = ("kicker", "receiver")
    tiebreak = params.pop("tiebreak", None)
    return ir.Commitment(
        name="pass",
        roles=roles,
        initiator="kicker",
        params=ir.CommParams(**params),
        states=_states([("preparing", ("accept",), ()), ("intercept", ("preparing",), ())]),
        setup=(
            ir.SetupRule(
                id="pass.request",
                kind="request",
                condition=both(
                    ir.PlayerRoleIs(player_role="defender"), pred("has_ball"), pred("on_own_half")
                ),
            ),
            ir.SetupRule(
                id="pass.accept",
                kind="accept",
                condition=both(
                    ir.StateIs(role="kicker", states=("request",)),
                    ir.PlayerRoleIs(player_role="attacker"),
                    ir.Not(arg=pred("on_own_half")),
                ),
            ),
        ),
        rules=(
            ir.SwitchRule(
                id="pass.switch.1",
                target="preparing",
                sources=("accept",),
                condition=both(
                    ir.RoleIs(role="kicker"), ir.StateIs(role="receiver", states=("accept",))
                ),
            ),
            ir.SwitchRule(
                id="pass.switch.2",
                target="intercept",
                sources=("preparing",),
                condition=both(
                    ir.RoleIs(role="kicker"),
                    ir.BehaviourIs(primitive="aimAndPass"),
                    pred("ball_kicked"),
                ),
            ),
            ir.SwitchRule(
                id="pass.switch.3",
                target="done",
                sources=("intercept",),
                condition=both(
                    ir.RoleIs(role="receiver"),
                    ir.BehaviourEnded(status="success", primitive="intercept"),
                ),
            ),
            ir.SwitchRule(
                id="pass.switch.4",
                target="failed",
                sources=("preparing", "intercept"),
                condition=ir.BehaviourEnded(status="failure"),
            ),
        ),
        table=_table(
            roles, ("preparing", "intercept"), [("aimAndPass", "standBy"), ("standBy", "intercept")]
        ),
        tiebreak=tiebreak,
    )


def firsthome(tiebreak=None, fixed: bool = False, **params) -> ir.Commitment:
    """FirstHome (§6.3, Tables 6.5, 6.6); ``fixed`` adds the reactions to the partner
    being in the other parallel state (both arrived home in the same tick)."""
    roles = ("agent1", "agent2")
    home_ok = ir.BehaviourEnded(status="success", primitive="goHome")
    rules = [
        ir.SwitchRule(
            id="firsthome.switch.1",
            target="gohome",
            sources=("accept",),
            condition=both(ir.RoleIs(role="agent1"), ir.StateIs(role="agent2", states=("accept",))),
        ),
        ir.SwitchRule(
            id="firsthome.switch.2",
            target="waiting1",
            sources=("gohome",),
            condition=both(
                ir.RoleIs(role="agent1"), ir.StateIs(role="agent1", states=("gohome",)), home_ok
            ),
        ),
        ir.SwitchRule(
            id="firsthome.switch.3",
            target="waiting2",
            sources=("gohome",),
            condition=both(
                ir.RoleIs(role="agent2"), ir.StateIs(role="agent2", states=("gohome",)), home_ok
            ),
        ),
        ir.SwitchRule(
            id="firsthome.switch.4",
            target="done",
            sources=("waiting2",),
            condition=both(
                ir.RoleIs(role="agent1"), ir.StateIs(role="agent1", states=("waiting2",)), home_ok
            ),
        ),
        ir.SwitchRule(
            id="firsthome.switch.5",
            target="done",
            sources=("waiting1",),
            condition=both(
                ir.RoleIs(role="agent2"), ir.StateIs(role="agent2", states=("waiting1",)), home_ok
            ),
        ),
        ir.SwitchRule(
            id="firsthome.switch.6",
            target="failed",
            sources=("gohome", "waiting1", "waiting2"),
            condition=ir.BehaviourEnded(status="failure"),
        ),
    ]
    if fixed:
        rules += [
            ir.SwitchRule(
                id="firsthome.switch.7",
                target="done",
                sources=("waiting1",),
                condition=both(
                    ir.RoleIs(role="agent1"),
                    ir.StateIs(role="agent2", states=("waiting2",)),
                    ir.Not(arg=ir.BehaviourEnded(status="failure")),
                ),
            ),
            ir.SwitchRule(
                id="firsthome.switch.8",
                target="done",
                sources=("waiting2",),
                condition=both(
                    ir.RoleIs(role="agent2"),
                    ir.StateIs(role="agent1", states=("waiting1",)),
                    ir.Not(arg=ir.BehaviourEnded(status="failure")),
                ),
            ),
        ]
    return ir.Commitment(
        name="firsthome",
        roles=roles,
        initiator="agent1",
        params=ir.CommParams(**params),
        states=_states(
            [
                ("gohome", ("accept",), ()),
                ("waiting1", ("gohome",), ("waiting2",)),
                ("waiting2", ("gohome",), ("waiting1",)),
            ]
        ),
        setup=(
            ir.SetupRule(id="firsthome.request", kind="request", condition=pred("has_ball")),
            ir.SetupRule(
                id="firsthome.accept",
                kind="accept",
                condition=ir.StateIs(role="agent1", states=("request",)),
            ),
        ),
        rules=tuple(rules),
        table=_table(
            roles,
            ("gohome", "waiting1", "waiting2"),
            [("goHome", "standBy", "goHome"), ("goHome", "goHome", "standBy")],
        ),
        tiebreak=tiebreak,
    )
