"""The cost of one nested level per robot-tick (issue 13, target: within 1.5x of the
plain pass), for bench/tick.py.

Two figures, each a ratio measured in one run with the two cases interleaved, best of
N rounds (CPU time):

1. *relational layer*: bench/tick.py's driver (two robots, their sensed values, their
   messages delivered the next tick, their primitives played: a kick takes 1 s and hands
   the ball over, an interception 1.5 s and takes it); the give-and-go runs its stack
   (runtime/stack.py) with one nested pass at a time, the pass a plain
   :class:`~runtime.commitment.Relational`. The driver's own cost (an empty layer) is
   subtracted from both.
2. *whole engine*: ``Simulation`` on the scripted world, repeated attacks against
   repeated passes.
"""

from __future__ import annotations

import time
from pathlib import Path

from relbeh_dsl.compiler import compile_file
from runtime.commitment import CompiledCommitment
from runtime.conditions import ConditionCompiler, Ctx
from runtime.stack import make_relational

ROOT = Path(__file__).resolve().parents[1]
DT = 0.1
EPS = 1e-9
#: (inner role, state) -> primitive, the pass's table (Table 6.1)
TABLE = {
    ("kicker", "preparing"): "aimAndPass",
    ("kicker", "intercept"): "standBy",
    ("receiver", "preparing"): "standBy",
    ("receiver", "intercept"): "intercept",
}


def load(name: str):
    res = compile_file(ROOT / "behaviours" / f"{name}.rb")
    if not res.ok:
        raise SystemExit(f"behaviours/{name}.rb does not compile")
    return res.module.commitment(name), res.module.vocabulary


def maker(commitment, vocabulary):
    comp = ConditionCompiler(vocabulary)
    cc = CompiledCommitment(commitment, comp)

    def make(robot, bb, player_role):
        ctx = Ctx(robot, bb, None)
        ctx.player_role = player_role
        return make_relational(
            robot, (cc,), ctx, lambda name: None, lambda c: CompiledCommitment(c, comp)
        )

    return make


def relational_ratio(ticks: int, repeats: int) -> dict[str, float]:
    """Best-of-``repeats`` CPU seconds per robot-tick (driver cost subtracted) for the
    plain pass and the give-and-go, interleaved, on bench/tick.py's driver: the pass's
    kicker gets the ball back as soon as the pass ends, the one-two brings it back."""
    from tick import _Empty, drive

    cases = {
        "empty": (lambda r, bb, pr: _Empty(r, bb, pr), 0.0),
        "pass": (maker(*load("pass")), 0.0),
        "give_and_go": (maker(*load("give_and_go")), None),
    }
    best = dict.fromkeys(cases, float("inf"))
    for _ in range(repeats):
        for name, (make, back) in cases.items():
            best[name] = min(best[name], drive(make, ticks, give_back=back) / (2 * ticks))
    empty = best.pop("empty")
    out = {k: v - empty for k, v in best.items()}
    out["driver"] = empty
    return out


def engine_ratio(seconds: float, repeats: int) -> dict[str, float]:
    """Whole-engine CPU seconds per robot-tick on the scripted world, best of
    ``repeats``, interleaved: repeated passes against repeated one-twos."""
    from runtime.engine import RobotSpec, Simulation
    from runtime.scripted import Plan, ScriptedWorld

    def world():
        def script(w, t):  # the plain pass: the kicker gets the ball back every 3 s
            if round(t / DT) % 30 == 0:
                w.set("k", "ball.controlled", True)
                w.set("k", "ball.kicked", False)

        return ScriptedWorld(
            {"k": "defender", "r": "attacker"},
            values={
                "k": {"ball.controlled": True, "self.on_own_half": True},
                "r": {"self.on_own_half": False, "ball.controlled": False},
            },
            plans={
                "aimAndPass": Plan(
                    1.0,
                    on_start={"ball.kicked": False},
                    on_end={"ball.kicked": True, "ball.controlled": False},
                ),
                "intercept": Plan(1.5, on_end={"ball.controlled": True, "ball.kicked": False}),
            },
            heuristics={"pass_target": lambda w, r, bb: (1.0, 2.0)},
            script=script,
        )

    best = {"pass": float("inf"), "give_and_go": float("inf")}
    for _ in range(repeats):
        for name in best:
            c, voc = load(name)
            w = world()
            specs = [RobotSpec(r, "blue", "", (c,), None, voc) for r in ("k", "r")]
            sim = Simulation(w, specs, seed=5)
            t0 = time.process_time()
            s = sim.run(seconds)
            best[name] = min(best[name], (time.process_time() - t0) / (2 * s.ticks))
    return best


def field_ratio(seconds: float, seeds: int) -> dict[str, float]:
    """Field CPU seconds per robot-tick (physics, sensing, all three layers), best
    per seed over the seeds' order interleaved: scenarios/pass.toml against
    scenarios/give_and_go.toml, both run for ``seconds`` with no stop rule, so the
    give-and-go spends most ticks with its inner pass running."""
    from relbeh_dsl.compiler import compile_file as cf
    from runtime.field.run import prepare_run, run_prepared
    from runtime.field.scenario import load_scenario

    setups = {}
    for name in ("pass", "give_and_go"):
        sc = load_scenario(ROOT / "scenarios" / f"{name}.toml")
        mods = [cf(ROOT / p.removeprefix("../")).module for p in ("behaviours/" + name + ".rb",)]
        mods.append(cf(ROOT / "behaviours" / "soccer_policies.rb").module)
        setups[name] = prepare_run(sc, ["stop.on=[]", f"duration={seconds}"], mods)
    best = dict.fromkeys(setups, float("inf"))
    for seed in range(1, seeds + 1):
        for name, setup in setups.items():
            t0 = time.process_time()
            res = run_prepared(setup, seed)
            ticks = round(res.t_end / DT)
            best[name] = min(best[name], (time.process_time() - t0) / (2 * ticks))
    return best


def report(quick: bool) -> list[tuple[str, bool]]:
    """Print both figures; the checks for tick.py's summary."""
    n, reps = (4000, 3) if quick else (20000, 7)
    rel = relational_ratio(n, reps)
    r1 = rel["give_and_go"] / rel["pass"]
    print(f"relational layer, pass        : {rel['pass'] * 1e6:8.2f} us per robot-tick")
    print(
        f"relational layer, give_and_go : {rel['give_and_go'] * 1e6:8.2f} us per robot-tick "
        "(a stack with one nested pass)"
    )
    eng = engine_ratio(120.0 if quick else 600.0, 3 if quick else 5)
    r2 = eng["give_and_go"] / eng["pass"]
    print(
        f"whole engine, pass {eng['pass'] * 1e6:.2f} us, give_and_go "
        f"{eng['give_and_go'] * 1e6:.2f} us per robot-tick"
    )
    fld = field_ratio(10.0 if quick else 20.0, 2 if quick else 4)
    r3 = fld["give_and_go"] / fld["pass"]
    print(
        f"field, pass {fld['pass'] * 1e6:.1f} us, give_and_go "
        f"{fld['give_and_go'] * 1e6:.1f} us per robot-tick"
    )
    return [
        (f"nested relational layer / plain pass = {r1:.2f}x (target <= 1.5x)", r1 <= 1.5),
        (f"nested whole engine / plain pass     = {r2:.2f}x (target <= 1.5x)", r2 <= 1.5),
        (f"nested on the field / plain pass     = {r3:.2f}x (target <= 1.5x)", r3 <= 1.5),
    ]


if __name__ == "__main__":
    for text, good in report(quick=True):
        print(("PASS " if good else "FAIL ") + text)
