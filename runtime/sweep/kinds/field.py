"""Trial kinds on the simulated field: the Chapter 8 set-ups and the full behaviours.

Each kind runs one scenario file (``scenarios/*.toml``, by the field engineer) with
:func:`runtime.field.run.run_scenario`, applying the trial's ``set.<key>`` parameters as
``--set key=value`` overrides, and turns the run into the thesis' measures:

* ``aim_and_pass`` (Tables 8.2/8.3): failed, time of the kick, signed error at the
  target (+ over-turned, - under-turned), absolute error;
* ``intercept`` (Table 8.4) and ``stationary_ball`` (Table 8.5): success (the robot
  ends holding the ball), and whether it bumped the ball away, missed it first, or
  took it cleanly;
* ``field_pass``, ``integrated_pass``, ``firsthome``: the whole commitment on the field:
  both robots done, the ball received, held for at least 1 s (``success``; a capture
  lost sooner is ``transient``), time;
* ``still_ball_velocity`` (Fig 9.2): the velocity a robot's own sensing estimates for a
  ball that does not move, robot still or driving past it.

Parsed scenarios, behaviour variants and compiled rules are kept in the worker's
:class:`runtime.sweep.context.TrialContext` (pure data, no run state).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from relbeh_dsl import ir
from runtime.field.run import prepare_run, run_prepared
from runtime.field.scenario import Scenario, load_scenario
from runtime.sweep.context import TrialContext
from runtime.sweep.kinds import data_root

_CONTACT = 0.33 + 0.12  # robot radius + ball radius + margin: the ball is at the robot
_AWAY = 0.6  # ... and has left it again


def _scenario(path: str, ctx: TrialContext) -> Scenario:
    def make() -> Scenario:
        p = Path(path)
        if not p.is_absolute() and not p.exists():
            p = data_root() / path
        return load_scenario(p, check_files=False)

    return ctx.memo(("field.scenario", path), make)


def check_point(params: dict[str, Any]) -> list[str]:
    """``key: message`` problems of one parameter point, found before any trial runs:
    the scenario must load and take the point's ``set.`` overrides (and the robot and
    primitive a kind names)."""
    from runtime.field.scenario import ScenarioError

    path = str(params.get("scenario", ""))
    extra = []
    if "robot" in params and "primitive" in params:
        extra = [f"robots.{params['robot']}.primitive.name={_toml(str(params['primitive']))}"]
    try:
        load_scenario(Path(path), [*overrides(params), *extra], check_files=False)
    except ScenarioError as exc:
        keys = {k[4:]: k for k in params if k.startswith("set.")}  # name the set.<key>
        return [
            f"{keys[k]}: {m}" if k in keys else f"scenario {path}: {k + ': ' if k else ''}{m}"
            for k, m in exc.problems
        ]
    return []


def _toml(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)
    return repr(value)


def overrides(params: dict[str, Any]) -> list[str]:
    """The trial's ``set.<key>`` parameters as scenario ``--set`` overrides (sorted)."""
    return [f"{k[4:]}={_toml(v)}" for k, v in sorted(params.items()) if k.startswith("set.")]


_COMM = tuple(ir.COMM_PARAMS.items())


def _with_comm(module: Any, params: dict[str, Any], ctx: TrialContext) -> Any:
    """``module`` with the trial's communication parameters (those >= 0) in every
    commitment; memoised in ``ctx`` so that one variant is one object (the RuleBook
    compiles it once)."""
    values = tuple(
        (field, float(params[key]))
        for key, field in _COMM
        if key in params and float(params[key]) >= 0
    )
    if not values or not module.commitments:
        return module

    def make() -> Any:
        update = {f: int(v) if f == "repeat_max" else v for f, v in values}
        commitments = tuple(
            c.model_copy(update={"params": c.params.model_copy(update=update)})
            for c in module.commitments
        )
        return module.model_copy(update={"commitments": commitments})

    return ctx.memo(("field.comm", id(module), values), make, anchor=module)


def _run(params: dict[str, Any], seed: int, ctx: TrialContext, extra: list[str] = (), **kw: Any):
    """One run of the trial's scenario: its seed-independent part (the scenario with the
    overrides, the robot specs, the radio: a RunSetup) is prepared once per context and
    reused by every trial of the same point; the trial builds only its seed's field."""
    modules = [_with_comm(m, params, ctx) for m in params.get("_modules", {}).values()]
    path = str(params["scenario"])
    changes = [*overrides(params), *extra]
    # the setup holds the modules, so their ids in the key cannot be reused while it lives
    key = ("field.setup", path, tuple(changes), tuple(id(m) for m in modules))
    setup = ctx.memo(key, lambda: prepare_run(_scenario(path, ctx), changes, modules, ctx.rulebook))
    return run_prepared(setup, seed, rulebook=ctx.rulebook, **kw)


# --------------------------------------------------------------------------- aimAndPass


def aim_and_pass(
    params: dict[str, Any], seed: int, context: TrialContext | None = None
) -> dict[str, Any]:
    """Tables 8.2/8.3: turn with the ball to a target behind, then kick."""
    res = _run(params, seed, context or TrialContext())
    kicks = res.outcome["kicks"]
    lost = res.outcome["events"].get("lost", 0) > 0
    if not kicks:
        return {
            "failed": True,
            "kicked": False,
            "lost_ball": lost,
            "time_s": math.nan,
            "error_cm": math.nan,
            "abs_error_cm": math.nan,
            "over_turned": False,
            "under_turned": False,
        }
    k = kicks[0]
    err = 100.0 * float(k.get("error", math.nan))
    return {
        "failed": False,
        "kicked": True,
        "lost_ball": lost,
        "time_s": float(k["t"]),
        "error_cm": err,
        "abs_error_cm": abs(err),
        "over_turned": err > 0,
        "under_turned": err < 0,
    }


# --------------------------------------------------------------------------- intercept


def _ball_story(res: Any, robot: str) -> tuple[bool, bool, bool]:
    """(success, bumped, missed) of one robot going for the ball (Table 8.4 classes)."""
    events = res.events
    first_capture = next(
        (e for e in events if e["kind"] == "captured" and e["robot"] == robot), None
    )
    t_cap = first_capture["t"] if first_capture else math.inf
    bumped = any(
        e["kind"] == "bumped" and e["robot"] == robot and e.get("front") and e["t"] < t_cap
        for e in events
    )
    success = res.outcome["holder"] == robot
    # a miss: the ball came to the robot and left again, untouched, before any capture
    missed, near = False, False
    for fr in res.frames:
        if fr["t"] >= t_cap:
            break
        bx, by = fr["ball"]
        me = next(r for r in fr["robots"] if r[0] == robot)
        d = math.hypot(bx - me[1], by - me[2])
        if d < _CONTACT:
            near = True
        elif near and d > _AWAY:
            missed = True
            break
    return success, bumped, missed


def _classify(success: bool, bumped: bool, missed: bool) -> dict[str, Any]:
    # Table 8.4 classes are exclusive: bump first, then miss, else ok
    cls = "bump" if bumped else ("miss" if (missed or not success) else "ok")
    return {
        "success": success,
        "bump": cls == "bump",
        "miss": cls == "miss",
        "ok": cls == "ok",
        "clean_success": success and cls == "ok",
        "success_after_bump": success and cls == "bump",
        "success_after_miss": success and cls == "miss",
        "failed": not success,
        "failed_bump": not success and cls == "bump",
        "failed_miss": not success and cls == "miss",
    }


def intercept(
    params: dict[str, Any], seed: int, context: TrialContext | None = None
) -> dict[str, Any]:
    """Table 8.4 (and 8.5 with the stationary scenario): go for the ball."""
    robot = str(params["robot"])
    extra = [f"robots.{robot}.primitive.name={_toml(str(params['primitive']))}"]
    res = _run(params, seed, context or TrialContext(), extra, record=True)
    success, bumped, missed = _ball_story(res, robot)
    cap = res.outcome["first_capture"]
    return {
        **_classify(success, bumped, missed),
        "time_s": float(cap["t"]) if success and cap else math.nan,
        "ball_out": bool(res.outcome["ball_out"]),
    }


# --------------------------------------------------------------------------- full behaviours


def _settle_time(params: dict[str, Any]) -> float:
    """How long to run on after the first commitment end, so that the partner's own end
    is seen too: it comes by the partner's confirmation or, at the latest, by its
    contact timeout. (The scenarios stop 0.5 s after the first end, which on a lossy
    radio often cuts the second robot's end off.)"""
    name = str(params["commitment"])
    timeout = float(params.get("contact.timeout", -1.0))
    if timeout < 0:
        for m in params.get("_modules", {}).values():
            c = m.commitment(name)
            if c is not None:
                timeout = c.params.contact_timeout
                break
    return 2.0 * max(timeout, 0.0) + 1.0


#: a pass is complete when the receiver holds the ball at least this long (issue 16)
HOLD_S = 1.0


def held_for(events: list[dict[str, Any]], capture: dict[str, Any], t_end: float) -> float:
    """How long the robot of ``capture`` kept the ball: until it lost or kicked it, or
    the run's end (a hold still going at the end counts only up to there)."""
    robot, t0 = capture["robot"], capture["t"]
    for e in events:
        if e["t"] > t0 and e["robot"] == robot and e["kind"] in ("lost", "kicked"):
            return e["t"] - t0
    return t_end - t0


def _commitment_run(params: dict[str, Any], seed: int, ctx: TrialContext) -> dict[str, Any]:
    extra = [] if "set.stop.after" in params else [f"stop.after={_settle_time(params)}"]
    res = _run(params, seed, ctx, extra)
    name = str(params["commitment"])
    ends = [e for e in res.ends if e["commitment"] == name]
    first_instance = ends[0]["instance"] if ends else None
    # a robot that lost a race for a role (superseded) was never a partner
    mine = [e for e in ends if e["instance"] == first_instance and e["reason"] != "superseded"]
    outcomes = {e["robot"]: e["outcome"] for e in mine}
    done = len(outcomes) >= 2 and all(o == "done" for o in outcomes.values())
    agree = len(outcomes) >= 2 and len(set(outcomes.values())) == 1
    started = min((e["started"] for e in mine), default=math.nan)
    ended = max((e["t"] for e in mine), default=math.nan)
    events = res.events
    kick = next((e for e in events if e["kind"] == "kicked"), None)
    # received: a team mate captured the kicked ball as part of the pass, i.e. before the
    # commitment's end plus ``receive_window`` (not a later pick-up by its own policy)
    deadline = (ended if mine else res.t_end) + float(params.get("receive_window", 0.5))
    captures = [
        e
        for e in events
        if kick
        and e["kind"] == "captured"
        and e["robot"] != kick["robot"]
        and kick["t"] < e["t"] <= deadline + 1e-9
    ]
    # held: one of those captures kept the ball for HOLD_S (a ball that bounced out of
    # the springs and was taken again counts, as Table 8.4's successes after a bump)
    held = any(held_for(events, e, res.t_end) >= HOLD_S for e in captures)
    capture = captures[0] if captures else None
    return {
        "committed": bool(mine),
        "done": done,
        "agreement": agree,
        "kicked": kick is not None,
        "received": capture is not None,
        "held": held,
        "transient": capture is not None and not held,
        "success": done and (held if params.get("needs_ball", True) else True),
        "time_s": ended - started if mine else math.nan,
        "lost_contact": any(e["reason"] == "lost_contact" for e in mine),
        "messages_per_s": sum(v.get("sent", 0) for v in res.summary.radio.values())
        / max(res.t_end, 1e-9),
    }


def field_pass(
    params: dict[str, Any], seed: int, context: TrialContext | None = None
) -> dict[str, Any]:
    """The simple or integrated pass on the field, from request to both ends."""
    return _commitment_run(params, seed, context or TrialContext())


def firsthome(
    params: dict[str, Any], seed: int, context: TrialContext | None = None
) -> dict[str, Any]:
    """FirstHome rounds (Tables 6.5/6.6): both home, the commitment done for both."""
    return _commitment_run({**params, "needs_ball": False}, seed, context or TrialContext())


# --------------------------------------------------------------------------- Fig 9.2


def still_ball_velocity(
    params: dict[str, Any], seed: int, context: TrialContext | None = None
) -> dict[str, Any]:
    """Fig 9.2: the estimated speed of a still ball, robot still or driving past it."""
    ctx = context or TrialContext()
    from runtime.engine import Simulation
    from runtime.field.run import build_specs, build_world, radio_config
    from runtime.field.scenario import with_overrides

    speed = float(params["robot_speed"])
    robot = str(params["robot"])
    extra = [f"estimation.method={_toml(str(params['estimator']))}"]
    if speed > 0:
        extra += [
            f"robots.{robot}.primitive.name={_toml('goTo')}",
            f"robots.{robot}.primitive.args=[[{float(params['goal_x'])}, "
            f"{float(params['path_y'])}]]",
            f"physics.robot.max_speed={speed}",
        ]
    sc = with_overrides(_scenario(str(params["scenario"]), ctx), [*overrides(params), *extra])
    engine_seed, world_seed = np.random.SeedSequence(seed).spawn(2)
    world = build_world(sc, world_seed)
    sim = Simulation(
        world,
        build_specs(sc, []),
        radio_config(sc),
        engine_seed,
        1.0 / sc.decision_rate,
        rulebook=ctx.rulebook,
    )
    speeds, moving = [], []
    warmup = float(params["warmup"])
    while sim.now < sc.duration - 1e-9:
        sim.step()
        if sim.now <= warmup:
            continue
        bb = sim.blackboard(robot)
        if bb.get("ball.visible"):
            speeds.append(float(bb.get("ball.speed", math.nan)))
            moving.append(bool(bb.get("ball.moving")))
    s = np.asarray([v for v in speeds if math.isfinite(v)])
    if s.size == 0:
        raise ValueError("the robot never saw the ball")
    return {
        "mean_speed": float(s.mean()),
        "rms_speed": float(np.sqrt(np.mean(s * s))),
        "p95_speed": float(np.quantile(s, 0.95)),
        "max_speed": float(s.max()),
        "moving_fraction": float(np.mean(moving)),
        "samples": int(s.size),
    }
