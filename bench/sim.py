"""Benchmark of the simulated field (issue 4 §8), every figure a ratio measured here.

    python bench/sim.py [--repeat N]

1. ``scenarios/pass.toml`` for 10 simulated seconds (stop rule off, so the full 10 s
   run), as a multiple of real time (issue 17's target: >= 1000x on one core);
2. the whole stack (sensing, decision engine, radio, primitives, physics) against a
   bare loop that only steps the same pymunk space with the same robots driving
   (target: at most 2x the ``bare-public`` loop). Two bare loops are timed: ``bare``
   drives the robots through the same pymunk cffi calls the field uses,
   ``bare-public`` through pymunk's public properties (``body.angle``,
   ``control.velocity = ...``, ``space.step``) — the loop one would write from
   pymunk's tank example;
3. ``scenarios/eight.toml`` (eight robots) for 10 simulated seconds (target >= 400x).

The CPU-time ratios move with the load on the machine (the stack's Python code suffers
more from a busy neighbour than pymunk's C loop does); ``bench/instructions.py`` gives
the same workloads as callgrind instruction counts, repeatable under load.

Each timing is this process' CPU time (one core), the best of ``--repeat`` runs,
interleaved, so that the other processes on the machine disturb the ratios as little
as possible.

    python bench/sim.py --calibrate [--trials N] [--set KEY=VALUE ...]

prints instead the Chapter 8 figures of the field's defaults next to the thesis'
(Tables 8.2-8.5), from N seeds of each set-up (``docs/field.md`` records them).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from relbeh_cli.cmd_run import prepare  # noqa: E402
from runtime.engine import RuleBook  # noqa: E402
from runtime.field import physics as field_physics  # noqa: E402
from runtime.field.run import (  # noqa: E402
    build_world,
    run_scenario,
)

SECONDS = 10.0
#: CPU time of this process: what "on one core" means, and robust to the other
#: processes sharing the machine (wall time counts their turns too)
_clock = time.process_time


def bare_loop(scenario, public: bool) -> float:
    """Wall time of stepping the scenario's space for SECONDS with every robot driving."""
    world = build_world(scenario, 0)
    phys = world.physics
    robots = list(phys.robots.values())
    for i, r in enumerate(robots):  # a constant command: forward and turning
        phys.command(r.id, 0.4, 0.3 if i % 2 else -0.3)
    dt = phys.dt
    half = dt / 2
    steps = round(SECONDS / dt)
    lib = field_physics._lib
    space = phys.space
    t0 = _clock()
    if public or lib is None:
        for _ in range(steps):
            for r in robots:
                a = r.body.angle + r.w_cmd * half
                r.control.velocity = (r.v_cmd * math.cos(a), r.v_cmd * math.sin(a))
            space.step(dt)
    else:
        ptr = space._space
        handles = [(r.body._body, r.control._body, r.v_cmd, r.w_cmd) for r in robots]
        get_angle, set_vel, step = lib.cpBodyGetAngle, lib.cpBodySetVelocity, lib.cpSpaceStep
        for _ in range(steps):
            for b, c, v, w in handles:
                a = get_angle(b) + w * half
                set_vel(c, (v * math.cos(a), v * math.sin(a)))
            step(ptr, dt)
    return _clock() - t0


def stack(scenario, modules, book, seed: int) -> float:
    t0 = _clock()
    run_scenario(scenario, seed, modules=modules, until=SECONDS, rulebook=book)
    return _clock() - t0


def _story(res, robot: str) -> tuple[bool, str]:
    """(success, class) of a robot going for the ball: class bump, miss or ok (Table 8.4)."""
    cap = next((e["t"] for e in res.events if e["kind"] == "captured" and e["robot"] == robot), 1e9)
    bumped = any(
        e["kind"] == "bumped" and e["robot"] == robot and e.get("front") and e["t"] < cap
        for e in res.events
    )
    near = missed = False
    for fr in res.frames:
        if fr["t"] >= cap:
            break
        me = next(r for r in fr["robots"] if r[0] == robot)
        d = math.hypot(fr["ball"][0] - me[1], fr["ball"][1] - me[2])
        near = near or d < 0.45
        missed = missed or (near and d > 0.6)
    success = res.outcome["holder"] == robot
    return success, "bump" if bumped else ("miss" if missed or not success else "ok")


def calibrate(trials: int, sets: list[str]) -> int:
    book = RuleBook()

    def load(name, extra=()):
        sc, modules, _ = prepare(ROOT / "scenarios" / f"{name}.toml", (*sets, *extra))
        return sc, modules

    sc, modules = load("ch8_aimandpass")
    times, errors, fails = [], [], 0
    for seed in range(trials):
        kicks = run_scenario(sc, seed, modules=modules, rulebook=book).outcome["kicks"]
        if not kicks:
            fails += 1
            continue
        times.append(kicks[0]["t"])
        errors.append(100 * kicks[0]["error"])
    n = len(errors)
    print(
        f"aimAndPass, 4.5 m target 133 deg behind ({trials} trials; thesis Table 8.3 in brackets)"
    )
    print(
        f"  failures {fails}/{trials} [2/10]   mean time {sum(times) / max(n, 1):.2f} s [3.28 s]"
        f"   mean |error| {sum(map(abs, errors)) / max(n, 1):.1f} cm [13.4 cm]"
        f"   over-turned {sum(e > 0 for e in errors)}/{n} [3/8]"
    )
    for name, robot, prim, thesis in (
        ("ch8_intercept", "receiver", "intercept", "5/12: 2 after bump, 1 after miss, 2 clean"),
        ("ch8_stationary", "receiver", "getClose2Ball", "4/5 clean"),
        ("ch8_stationary", "receiver", "intercept", "2/5: 1 after bump, 1 clean"),
    ):
        sc, modules = load(name, (f"robots.{robot}.primitive.name={prim}",))
        counts: dict[str, int] = {}
        for seed in range(trials):
            res = run_scenario(sc, seed, modules=modules, rulebook=book, record=True)
            ok, cls = _story(res, robot)
            key = f"{'success' if ok else 'failed'} {cls}"
            counts[key] = counts.get(key, 0) + 1
        wins = sum(v for k, v in counts.items() if k.startswith("success"))
        detail = ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))
        print(f"{name} with {prim}: success {wins}/{trials} ({detail}) [thesis {thesis}]")
    sc, modules = load("pass")
    received = 0
    for seed in range(trials):
        events = run_scenario(sc, seed, modules=modules, rulebook=book).events
        kick = next((e for e in events if e["kind"] == "kicked"), None)
        received += bool(kick) and any(
            e["kind"] == "captured" and e["robot"] != kick["robot"] and e["t"] > kick["t"]
            for e in events
        )
    print(
        f"pass (full simple pass): ball received {received}/{trials} [thesis: only exceptionally]"
    )
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--calibrate", action="store_true", help="print the Chapter 8 figures instead")
    ap.add_argument("--trials", type=int, default=30)
    ap.add_argument("--set", dest="sets", action="append", default=[], help="scenario override")
    args = ap.parse_args(argv)
    if args.calibrate:
        return calibrate(args.trials, args.sets)
    book = RuleBook()
    cases = {}
    for name in ("pass", "eight"):
        sc, modules, _ = prepare(ROOT / "scenarios" / f"{name}.toml", ("stop.on=[]",))
        cases[name] = (sc, modules)
        stack(sc, modules, book, 0)  # warm-up: imports, condition compilation
    best: dict[str, float] = {}

    def keep(key: str, value: float) -> None:
        best[key] = min(best.get(key, math.inf), value)

    for k in range(args.repeat):
        for name, (sc, modules) in cases.items():
            keep(f"{name}.stack", stack(sc, modules, book, k))
            keep(f"{name}.bare", bare_loop(sc, public=False))
            keep(f"{name}.bare-public", bare_loop(sc, public=True))
    rows = []
    for name, target_rt in (("pass", 1000.0), ("eight", 400.0)):
        s = best[f"{name}.stack"]
        rows.append(
            (
                f"{name}: simulated / CPU time (x real time)",
                SECONDS / s,
                f">= {target_rt:g}",
                SECONDS / s >= target_rt,
            )
        )
        for bare in ("bare", "bare-public"):
            ratio = s / best[f"{name}.{bare}"]
            gated = name == "pass" and bare == "bare-public"
            rows.append(
                (
                    f"{name}: stack / {bare} loop",
                    ratio,
                    "<= 2" if gated else "-",
                    ratio <= 2.0 if gated else None,
                )
            )
    print(
        f"simulated {SECONDS:g} s, best of {args.repeat}; CPU times (ms): "
        + ", ".join(f"{k} {1000 * v:.1f}" for k, v in sorted(best.items()))
    )
    for label, value, target, ok in rows:
        mark = "" if ok is None else ("  ok" if ok else "  MISSED")
        print(f"  {label:<44} {value:8.1f}   target {target}{mark}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
