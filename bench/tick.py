"""Benchmark of the decision engine (issue 3), every figure a ratio measured in this run.

1. The relational layer's cost per robot-tick for the simple pass (``behaviours/pass.rb``)
   against the same machine written by hand as an if/elif (target: at most 3x), in
   ``transitions`` (target: ours at least 10x faster) and in ``py_trees`` (at least
   100x faster). All four run in one driver over the same blackboard values, messages
   and primitive outcomes, and are first checked to take the same states tick by tick.
   The driver's own cost (writing the blackboard, delivering, the primitive stand-in) is
   measured with an empty layer and subtracted.
2. Peak traced memory of a one-hour simulated run of the whole engine on the scripted
   world (repeated passes, trace streamed to a file) against a one-minute run (target:
   within 10 %).
3. The cost of one nested level (issue 13, ``bench/_nested_tick.py``): the give-and-go
   against the plain pass per robot-tick, for the relational layer alone, the whole
   engine on the scripted world, and the field (target: within 1.5x).

Run: ``python bench/tick.py`` (``--quick`` for a shorter, noisier run). Exit status 1
if a target is missed.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(Path(__file__).resolve().parent)]

from _pass_hand import HandPass  # noqa: E402
from _pass_pytrees import PyTreesPass  # noqa: E402
from _pass_transitions import TransitionsPass  # noqa: E402

from relbeh_dsl.compiler import compile_file  # noqa: E402
from runtime.blackboard import Blackboard  # noqa: E402
from runtime.commitment import CompiledCommitment, Relational  # noqa: E402
from runtime.conditions import ConditionCompiler, Ctx  # noqa: E402

DT = 0.1
EPS = 1e-9
TABLE = {
    ("kicker", "preparing"): "aimAndPass",
    ("kicker", "intercept"): "standBy",
    ("receiver", "preparing"): "standBy",
    ("receiver", "intercept"): "intercept",
}


def load_pass():
    res = compile_file(ROOT / "behaviours" / "pass.rb")
    if not res.ok:
        raise SystemExit(
            f"behaviours/pass.rb does not compile: {[d.message for d in res.diagnostics]}"
        )
    return res.module.commitment("pass"), res.module.vocabulary


# ------------------------------------------------------------------ the four layers


class _EngineAdapter:
    """runtime.commitment.Relational with the accessors the driver uses."""

    __slots__ = ("ctx", "decide", "ended", "events", "receive")

    def __init__(self, rel: Relational) -> None:
        self.ctx = rel.ctx
        self.receive = rel.receive
        self.decide = rel.decide
        self.events = rel.events
        self.ended = rel.ended


def make_engine(commitment, vocabulary):
    cc = CompiledCommitment(commitment, ConditionCompiler(vocabulary))

    def make(robot, bb, player_role):
        ctx = Ctx(robot, bb, None)
        ctx.player_role = player_role
        return _EngineAdapter(Relational(robot, (cc,), ctx, lambda name: None))

    return make


def make_baseline(cls, params):
    def make(robot, bb, player_role):
        impl = cls(robot, bb, params, player_role)
        impl.ctx = impl  # the driver reads state/role and writes primitive/status on .ctx
        return impl

    return make


class _Empty:
    def __init__(self, robot, bb, player_role) -> None:
        self.ctx = self
        self.state = self.role = self.primitive = None
        self.status = "invalid"
        self.events: list[str] = []
        self.ended: list = []

    def receive(self, m, now):
        pass

    def decide(self, now):
        return None


# ------------------------------------------------------------------ the driver


def drive(make, ticks: int, log: list | None = None, give_back: float | None = 1.0) -> float:
    """Run two robots through repeated passes for ``ticks``; CPU seconds spent.

    A kick hands the ball over, an interception takes it. ``give_back``: the kicker
    gets the ball back that long after a commitment of its ends (the pass); None: the
    ball stays where the last interception put it (a give-and-go comes back by itself).
    A layer with a stack of nested commitments sends its further messages (``extra``).
    """
    ids = ("k", "r")
    bbs = {r: Blackboard(r) for r in ids}
    impls = {"k": make("k", bbs["k"], "defender"), "r": make("r", bbs["r"], "attacker")}
    sensed = {
        "k": {"ball.controlled": True, "self.on_own_half": True, "ball.kicked": False},
        "r": {"self.on_own_half": False},
    }
    back_at = None
    prim = {r: [None, 0.0] for r in ids}
    inbox: dict[str, list] = {r: [] for r in ids}
    other = {"k": "r", "r": "k"}
    t0 = time.process_time()
    for k in range(ticks):
        now = round(k * DT, 9)
        if back_at is not None and now >= back_at - EPS:
            sensed["k"]["ball.controlled"], sensed["k"]["ball.kicked"] = True, False
            back_at = None
        out = []
        for rid in ids:
            impl, bb = impls[rid], bbs[rid]
            for key, v in sensed[rid].items():
                bb.set(key, v, now)
            box = inbox[rid]
            if box:
                for m in box:
                    impl.receive(m, now)
                box.clear()
            m = impl.decide(now)
            if m is not None:
                out.append((other[rid], m))
                extra = getattr(impl, "extra", None)
                if extra:
                    out.extend((other[rid], x) for x in extra)
                    extra.clear()
            ctx = impl.ctx
            name = TABLE.get((ctx.role, ctx.state))
            p = prim[rid]
            if name != p[0]:
                p[0], p[1] = name, now
            status = "invalid" if name is None else "running"
            if name == "aimAndPass" and now - p[1] >= 1.0 - EPS:
                status = "success"
                sensed[rid]["ball.kicked"], sensed[rid]["ball.controlled"] = True, False
            elif name == "intercept" and now - p[1] >= 1.5 - EPS:
                status = "success"
                sensed[rid]["ball.controlled"], sensed[rid]["ball.kicked"] = True, False
            ctx.primitive, ctx.status = name, status
            if impl.ended:
                if rid == "k" and give_back is not None:
                    back_at = now + give_back
                impl.ended.clear()
            if log is not None:
                log.append((k, rid, ctx.state, tuple(impl.events)))
            impl.events.clear()
        for dst, m in out:
            inbox[dst].append(m)
    return time.process_time() - t0


def per_robot_tick(makers: dict, ticks: dict, repeats: int) -> dict[str, float]:
    """Best-of-``repeats`` seconds per robot-tick for each layer. Rounds interleave the
    layers, so a burst of load from other processes hits them all alike; the minimum
    is the least noisy estimate of each."""
    best = dict.fromkeys(makers, float("inf"))
    for _ in range(repeats):
        for name, make in makers.items():
            best[name] = min(best[name], drive(make, ticks[name]) / (2 * ticks[name]))
    return best


# ------------------------------------------------------------------ memory


def _ball_back_every(period: float):
    """World script: the kicker gets the ball back every ``period`` seconds (a new pass)."""

    def script(w, t):
        if round(t / DT) % round(period / DT) == 0:
            w.set("k", "ball.controlled", True)
            w.set("k", "ball.kicked", False)

    return script


def peak_memory(seconds: float, commitment, vocabulary) -> tuple[int, int]:
    """Peak traced bytes of a scripted run of ``seconds`` (trace streamed to a file)."""
    from runtime.engine import Simulation
    from runtime.radio import RadioConfig
    from runtime.trace import TraceWriter

    tracemalloc.start()
    world, specs = _scripted_pass(commitment, vocabulary)
    sim = Simulation(world, specs, RadioConfig(loss=0.1, duplicate=0.05, reorder=0.05), seed=5)
    with tempfile.TemporaryDirectory() as tmp:
        with TraceWriter.open(os.path.join(tmp, "t.jsonl")) as w:
            summary = sim.run(seconds, sink=w)
        _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return peak, sum(summary.ends.values())


def _scripted_pass(commitment, vocabulary):
    """The kicker and receiver of the pass on the scripted world, the ball back every 8 s."""
    from runtime.engine import RobotSpec
    from runtime.scripted import Plan, ScriptedWorld

    world = ScriptedWorld(
        {"k": "defender", "r": "attacker"},
        values={
            "k": {"ball.controlled": True, "self.on_own_half": True},
            "r": {"self.on_own_half": False},
        },
        plans={
            "aimAndPass": Plan(1.0, on_end={"ball.kicked": True, "ball.controlled": False}),
            "intercept": Plan(1.5),
        },
        heuristics={"pass_target": lambda w, r, bb: (1.0, 2.0)},
        script=_ball_back_every(8.0),
    )
    specs = [RobotSpec(r, "blue", "", (commitment,), None, vocabulary) for r in ("k", "r")]
    return world, specs


def engine_tick(commitment, vocabulary, seconds: float) -> float:
    """Whole-engine seconds per robot-tick on the scripted world (no trace)."""
    from runtime.engine import Simulation

    world, specs = _scripted_pass(commitment, vocabulary)
    sim = Simulation(world, specs, seed=5)
    t0 = time.perf_counter()
    s = sim.run(seconds)
    return (time.perf_counter() - t0) / (2 * s.ticks)


# ------------------------------------------------------------------ main


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="shorter runs (noisier figures)")
    args = ap.parse_args(argv)
    commitment, vocabulary = load_pass()
    params = commitment.params
    impls = {
        "engine": make_engine(commitment, vocabulary),
        "hand": make_baseline(HandPass, params),
        "transitions": make_baseline(TransitionsPass, params),
        "py_trees": make_baseline(PyTreesPass, params),
    }

    # same machine: identical states and events, tick by tick, over several passes
    ref: list = []
    drive(impls["engine"], 600, ref)
    for name in ("hand", "transitions", "py_trees"):
        got: list = []
        drive(impls[name], 600, got)
        if got != ref:
            bad = next(i for i, (a, b) in enumerate(zip(got, ref, strict=False)) if a != b)
            print(f"{name} differs from the engine at record {bad}: {got[bad]} != {ref[bad]}")
            return 1
    passes = sum(1 for _, rid, _, ev in ref if rid == "r" and "end:both_ended:done" in ev)
    print(f"same machine: engine, hand, transitions, py_trees agree on 600 ticks ({passes} passes)")

    n, reps = (4000, 3) if args.quick else (20000, 7)
    makers = {"empty": lambda r, bb, pr: _Empty(r, bb, pr), **impls}
    ticks = {"empty": n, "engine": n, "hand": n, "transitions": n // 10, "py_trees": n // 20}
    raw = per_robot_tick(makers, ticks, reps)
    empty = raw.pop("empty")
    cost = {name: t - empty for name, t in raw.items()}
    us = {k: v * 1e6 for k, v in cost.items()}
    print(f"driver overhead (empty layer): {empty * 1e6:.2f} us per robot-tick (subtracted)")
    for k, v in us.items():
        print(f"relational layer, {k:<12}: {v:8.2f} us per robot-tick")
    r_hand = cost["engine"] / cost["hand"]
    r_tr = cost["transitions"] / cost["engine"]
    r_bt = cost["py_trees"] / cost["engine"]
    checks = [
        (f"engine / hand-written if-elif = {r_hand:.2f}x (target <= 3x)", r_hand <= 3.0),
        (f"transitions / engine          = {r_tr:.1f}x (target >= 10x)", r_tr >= 10.0),
        (f"py_trees / engine             = {r_bt:.1f}x (target >= 100x)", r_bt >= 100.0),
    ]

    e2e = engine_tick(commitment, vocabulary, 600.0 if not args.quick else 120.0)
    print(
        f"whole engine on the scripted world: {e2e * 1e6:.2f} us per robot-tick "
        f"({e2e / cost['hand']:.1f}x the hand-written relational layer alone)"
    )

    short_s, long_s = 60.0, 3600.0 if not args.quick else 900.0
    peak_memory(10.0, commitment, vocabulary)  # warm-up: lazy imports and caches
    p_short, n_short = peak_memory(short_s, commitment, vocabulary)
    p_long, n_long = peak_memory(long_s, commitment, vocabulary)
    ratio = p_long / p_short
    print(
        f"peak traced memory: {short_s:.0f} s run {p_short / 1024:.1f} KiB ({n_short} ends), "
        f"{long_s:.0f} s run {p_long / 1024:.1f} KiB ({n_long} ends)"
    )
    checks.append(
        (
            f"peak memory {long_s:.0f} s / {short_s:.0f} s = {ratio:.3f} (target <= 1.10)",
            ratio <= 1.10,
        )
    )

    from _nested_tick import report as nested_report  # issue 13: one nested level

    checks += nested_report(args.quick)

    ok = True
    for text, good in checks:
        print(("PASS " if good else "FAIL ") + text)
        ok &= good
    if args.quick:
        print("(quick run: shorter measurements, larger noise)")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
