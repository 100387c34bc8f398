"""Trial kind ``pass_protocol``: the simple pass's joint commitment over a lossy radio.

The real engine (:class:`runtime.engine.Simulation`: relational layer per
docs/protocol.md, radio with latency and loss) runs the compiled ``pass`` commitment
between a kicker (a defender with the ball on its own half) and a receiver (an attacker
on the other half) on the scripted world: no physics, primitives that take a random
time (aimAndPass kicks after ``aim_time``, intercept ends after ``intercept_time`` and
succeeds with ``intercept_success``). What is measured is the commitment itself, the
§8.1 trade-off between broadcast intensity and certainty:

* ``success``: both robots quit their first commitment in ``done``;
* ``agreement``: both quit it with the same outcome (no robot believes ``done`` while
  the other believes ``failed``);
* ``alone_s``: time one robot acts on the commitment (accept or a loop state) while the
  other holds no commitment at all (lost contact, or a one-sided end);
* ``messages_per_s``: everything both robots put on the air, per second;
* ``reaction_s``: mean delay from one robot's switch to its partner following it
  (the message-to-reaction time of §8.1, thesis: 0.1-0.2 s);
* ``keepalives_per_timeout``: contact.timeout / contact.repeat as used, the number of
  keep-alives a partner can miss before contact is lost (the knob behind the trade-off);
* ``duration_s``, ``committed``, ``lost_contact``, ``resends``, the two outcomes.

Communication parameters given as -1 keep the behaviour file's value.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from relbeh_dsl import ir
from runtime.engine import RobotSpec, Simulation
from runtime.radio import RadioConfig
from runtime.scripted import Plan, ScriptedWorld
from runtime.sweep.context import TrialContext
from runtime.world import Status

_NOT_ACTING = (None, "request", "done", "failed")

_COMM = tuple(ir.COMM_PARAMS.items())


def _commitment(
    module: ir.Module, name: str, params: dict[str, Any], ctx: TrialContext
) -> ir.Commitment:
    """The commitment with the trial's communication parameters; one object per variant
    in ``ctx`` (so the RuleBook compiles each variant once)."""
    base = module.commitment(name)
    if base is None:
        raise ValueError(f"the behaviour file defines no commitment {name!r}")
    values = tuple(float(params[k]) for k, _ in _COMM)

    def make() -> ir.Commitment:
        update: dict[str, Any] = {}
        for (_key, field), v in zip(_COMM, values, strict=True):
            if v >= 0:
                update[field] = int(v) if field == "repeat_max" else v
        comm = base.params.model_copy(update=update)
        return base.model_copy(update={"params": comm})

    return ctx.memo(("protocol.commitment", id(base), values), make, anchor=base)


def _uniform(rng: np.random.Generator, lo: float, hi: float) -> float:
    return float(lo) if hi <= lo else float(rng.uniform(lo, hi))


def trial(params: dict[str, Any], seed: int, context: TrialContext | None = None) -> dict[str, Any]:
    """One simple pass over the radio; see the module docstring for the metrics."""
    ctx = context if context is not None else TrialContext()
    module: ir.Module = params["_modules"]["pass"]
    commitment = _commitment(module, str(params["commitment"]), params, ctx)
    ss = np.random.SeedSequence(seed)
    world_ss, sim_ss = ss.spawn(2)
    rng = np.random.default_rng(world_ss)
    aim = _uniform(rng, params["aim_time_min"], params["aim_time_max"])
    catch = _uniform(rng, params["intercept_time_min"], params["intercept_time_max"])
    caught = bool(rng.random() < float(params["intercept_success"]))
    world = ScriptedWorld(
        {"k": "defender", "r": "attacker"},
        values={
            "k": {"ball.controlled": True, "self.on_own_half": True, "ball.visible": True},
            "r": {"self.on_own_half": False, "ball.visible": True},
        },
        plans={
            "aimAndPass": Plan(aim, on_end={"ball.kicked": True, "ball.controlled": False}),
            "intercept": Plan(catch, Status.SUCCESS if caught else Status.FAILURE),
        },
        heuristics={"pass_target": lambda w, r, bb: (1.0, 2.0)},
    )
    radio = RadioConfig(
        latency=(float(params["latency_min"]), float(params["latency_max"])),
        loss=float(params["loss"]),
        duplicate=float(params["duplicate"]),
        reorder=float(params["reorder"]),
    )
    vocab = module.vocabulary
    specs = [RobotSpec(r, "blue", "", (commitment,), None, vocab) for r in ("k", "r")]
    dt = float(params["decision_period"])
    sim = Simulation(world, specs, radio, seed=sim_ss, decision_period=dt, rulebook=ctx.rulebook)

    first: dict[str, Any] = {}  # robot -> its first done/failed end
    committed = False
    alone_ticks = 0
    resends = 0
    switched: dict[tuple[str, str], float] = {}  # (robot, state) -> time of its switch
    reactions: list[float] = []
    cap = float(params["max_time"])
    t_stop = cap
    partner = {"k": "r", "r": "k"}
    while sim.now < cap - 1e-9:
        rec = sim.step()
        states = {}
        for rt in rec.robots:
            states[rt.id] = rt.state if rt.commitment is not None else None
            for ev in rt.events:
                if ev.startswith("switch:"):
                    switched[(rt.id, rt.state or "")] = rec.t
                elif ev.startswith("follow:"):
                    st = ev[7:]
                    t0 = switched.pop((partner[rt.id], st), None)
                    if t0 is not None:
                        reactions.append(rec.t - t0)
                elif ev == "resend":
                    resends += 1
            for e in rt.ended:
                if e.outcome in ("done", "failed") and rt.id not in first:
                    first[rt.id] = e
        if states["r"] not in (None, "request") or states["k"] not in (None, "request"):
            committed = committed or (states["r"] is not None and states["k"] is not None)
        # alone: acting on the joint plan (accept or a loop state) while the partner holds
        # no commitment at all; waiting in done/failed for the partner's last word is not
        acting = [s not in _NOT_ACTING for s in (states["k"], states["r"])]
        if acting[0] != acting[1] and None in (states["k"], states["r"]):
            alone_ticks += 1
        if len(first) == 2:
            t_stop = rec.t + dt
            break
    summary = sim.summary
    sent = sum(v.get("sent", 0) for v in sim.radio.stats(t_stop).values())
    ok = {r: first[r].outcome if r in first else "none" for r in ("k", "r")}
    return {
        "success": ok["k"] == "done" and ok["r"] == "done",
        "agreement": ok["k"] == ok["r"] and ok["k"] != "none",
        "committed": committed,
        "outcome_kicker": ok["k"],
        "outcome_receiver": ok["r"],
        "lost_contact": any(e.reason == "lost_contact" for e in first.values()),
        "alone_s": alone_ticks * dt,
        "messages_per_s": sent / t_stop if t_stop > 0 else math.nan,
        "reaction_s": float(np.mean(reactions)) if reactions else math.nan,
        "duration_s": t_stop,
        "resends": resends,
        "keepalives_per_timeout": commitment.params.contact_timeout
        / commitment.params.contact_repeat,
        "conflicts": summary.conflicts,
    }


def check_point(params: dict[str, Any]) -> list[str]:
    """``key: message`` problems of one parameter point, found before any trial runs."""
    out = []
    for key in ("loss", "duplicate", "reorder", "intercept_success"):
        if not 0 <= float(params[key]) <= 1:
            out.append(f"{key}: a probability must lie in [0, 1], got {params[key]!r}")
    for lo, hi in (
        ("latency_min", "latency_max"),
        ("aim_time_min", "aim_time_max"),
        ("intercept_time_min", "intercept_time_max"),
    ):
        if not 0 <= float(params[lo]) <= float(params[hi]) <= 3600:
            out.append(
                f"{lo}/{hi}: must be 0 <= {lo} <= {hi} <= 3600 s, "
                f"got {params[lo]!r} and {params[hi]!r}"
            )
    dt, cap = float(params["decision_period"]), float(params["max_time"])
    if not 0 < dt <= 10:
        out.append(f"decision_period: must be within (0, 10] s, got {dt!r}")
    if not 0 < cap <= 86_400:
        out.append(f"max_time: must be within (0, 86400] s, got {cap!r}")
    elif dt > 0 and cap / dt > 1_000_000:
        out.append(f"max_time: {cap:g} s at {dt:g} s per decision is over a million ticks")
    for key, _ in _COMM:
        v = float(params[key])
        if v != -1 and not 0 < v <= 3600:
            out.append(f"{key}: -1 (the behaviour's value) or within (0, 3600], got {v!r}")
    return out
