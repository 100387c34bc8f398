"""Benchmark of the simulated field (issue 4 §8), every figure a ratio measured here.

    python bench/sim.py [--repeat N]

1. ``scenarios/pass.toml`` for 10 simulated seconds (stop rule off, so the full 10 s
   run), as a multiple of real time (target >= 500x on one core);
2. the whole stack (sensing, decision engine, radio, primitives, physics) against a
   bare loop that only steps the same pymunk space with the same robots driving
   (target <= 4x). Two bare loops are timed: ``bare`` drives the robots through the
   same pymunk cffi calls the field uses, ``bare-public`` through pymunk's public
   properties (``body.angle``, ``control.velocity = ...``, ``space.step``) — the loop
   one would write from pymunk's tank example;
3. ``scenarios/eight.toml`` (eight robots) for 10 simulated seconds (target >= 100x).

Each timing is the best of ``--repeat`` runs, interleaved, so that the other processes
on the machine disturb the ratios as little as possible.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from relbeh_dsl.cli.cmd_run import prepare  # noqa: E402
from runtime.engine import RuleBook  # noqa: E402
from runtime.field import physics as field_physics  # noqa: E402
from runtime.field.run import build_world  # noqa: E402
from runtime.scenario import run_scenario  # noqa: E402

SECONDS = 10.0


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
    t0 = time.perf_counter()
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
    return time.perf_counter() - t0


def stack(scenario, modules, book, seed: int) -> float:
    t0 = time.perf_counter()
    run_scenario(scenario, seed, modules=modules, until=SECONDS, rulebook=book)
    return time.perf_counter() - t0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args(argv)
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
    for name, target_rt in (("pass", 500.0), ("eight", 100.0)):
        s = best[f"{name}.stack"]
        rows.append(
            (
                f"{name}: real time / wall (x real time)",
                SECONDS / s,
                f">= {target_rt:g}",
                SECONDS / s >= target_rt,
            )
        )
        for bare in ("bare", "bare-public"):
            ratio = s / best[f"{name}.{bare}"]
            rows.append(
                (
                    f"{name}: stack / {bare} loop",
                    ratio,
                    "<= 4" if name == "pass" else "-",
                    ratio <= 4.0 if name == "pass" else None,
                )
            )
    print(
        f"simulated {SECONDS:g} s, best of {args.repeat}; wall times (ms): "
        + ", ".join(f"{k} {1000 * v:.1f}" for k, v in sorted(best.items()))
    )
    for label, value, target, ok in rows:
        mark = "" if ok is None else ("  ok" if ok else "  MISSED")
        print(f"  {label:<44} {value:8.1f}   target {target}{mark}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
