"""Benchmark of the experiment machinery (issue 5), every figure a ratio measured in this run.

    python bench/experiment.py [--kind pass_protocol] [--trials 10000] [--quick]

Measures, on the simple pass (the ``pass_protocol`` trial kind: the compiled
``behaviours/pass.rb`` on the engine over a lossy radio; ``--kind field_pass`` for the
simple pass on the pymunk field when that kind is available):

1. the process pool on every core, ``--trials`` trials end to end (target <= 60 s);
2. the pool's speed-up on 2 workers over the serial executor, same trials (>= 1.7x);
3. Dask on a LocalCluster against the pool on 1,000 trials (<= 1.3x), both executors
   started and warmed up first (what a long sweep sees); the cold figure, cluster
   start-up included, is printed too.

Figures 2 and 3 are each the best of ``--reps`` (5) interleaved repetitions of both
sides: the machine's neighbours swing single runs by 30 %, and interleaving makes a
burst of their load hit both sides alike.

Every run goes through :func:`runtime.sweep.run_experiment` (planning, batching,
Parquet streaming, manifest), not a bare loop, so the figures are what users get.

The machine is shared with other engineers' test runs, so each wall-clock ratio is
printed with the load average and the cores each executor actually obtained (trial
CPU time / wall time, from the manifest's per-trial CPU accounting); the "projected"
lines scale each run to full use of its cores, a contention-free estimate. They are
labelled (info) and never replace the wall-clock figure.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from relbeh_cli.cmd_experiment import compile_behaviours  # noqa: E402
from runtime.sweep.executors import DaskExecutor, PoolExecutor, SerialExecutor  # noqa: E402
from runtime.sweep.runner import run_experiment  # noqa: E402
from runtime.sweep.spec import parse_spec  # noqa: E402


def _spec(kind: str, trials: int, name: str):
    data = {
        "name": name,
        "title": f"bench {name}",
        "kind": kind,
        "trials": trials,
        "seed": 4242,
        "params": {"loss": 0.1} if kind == "pass_protocol" else {},
    }
    return parse_spec(data)


_CPU: dict[Path, float] = {}  # out dir -> CPU seconds its trials took (from the manifest)


def _timed(spec, executor, modules, out: Path) -> float:
    t0 = time.perf_counter()
    result = run_experiment(spec, out, pool=executor, modules=modules)
    elapsed = time.perf_counter() - t0
    assert result.ran == spec.trials and result.errors == 0, result.as_dict()
    manifest = json.loads((out / "manifest.json").read_text())
    _CPU[out] = float(manifest["timing"]["trial_cpu_s"])
    return elapsed


def _fmt(times: list[float]) -> str:
    return "[" + ", ".join(f"{t:.2f}" for t in times) + "] s"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--kind", default="pass_protocol")
    ap.add_argument("--trials", type=int, default=10_000)
    ap.add_argument("--speedup-trials", type=int, default=2_000)
    ap.add_argument("--dask-trials", type=int, default=1_000)
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--quick", action="store_true", help="a tenth of every size (smoke test)")
    args = ap.parse_args()
    if args.quick:
        args.trials //= 10
        args.speedup_trials //= 10
        args.dask_trials //= 10
    probe = _spec(args.kind, 1, "probe")
    modules = compile_behaviours(probe, ROOT / "experiments" / "bench.toml")
    tmp = Path(tempfile.mkdtemp(prefix="relbeh-bench-"))
    print(f"load average before: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    figures: list[tuple[str, float, str, bool]] = []

    serial = SerialExecutor()
    pool2 = PoolExecutor(2)
    _timed(_spec(args.kind, 20, "warm-serial"), serial, modules, tmp / "w0")
    _timed(_spec(args.kind, 40, "warm-pool"), pool2, modules, tmp / "w1")

    # Interleaved repetitions, best of each: other engineers share these 2 cores, and the
    # minimum is the run least disturbed by them.
    serial_times, pool_times = [], []
    for rep in range(args.reps):
        serial_times.append(
            _timed(
                _spec(args.kind, args.speedup_trials, f"s{rep}"), serial, modules, tmp / f"s{rep}"
            )
        )
        pool_times.append(
            _timed(
                _spec(args.kind, args.speedup_trials, f"p{rep}"), pool2, modules, tmp / f"p{rep}"
            )
        )
    t_serial, t_pool2 = min(serial_times), min(pool_times)
    best_s, best_p = serial_times.index(t_serial), pool_times.index(t_pool2)
    cpu_s, cpu_p = _CPU[tmp / f"s{best_s}"], _CPU[tmp / f"p{best_p}"]
    speedup = t_serial / t_pool2
    print(
        f"serial: {args.speedup_trials} trials, best of {args.reps}: {t_serial:.2f} s "
        f"({1000 * t_serial / args.speedup_trials:.2f} ms/trial); all {_fmt(serial_times)}"
    )
    print(f"pool x2: best {t_pool2:.2f} s; all {_fmt(pool_times)}")
    print(
        f"cores obtained (trial CPU / wall): serial {cpu_s / t_serial:.2f}, "
        f"pool x2 {cpu_p / t_pool2:.2f}; trial CPU per trial: serial "
        f"{1000 * cpu_s / args.speedup_trials:.2f} ms, pool {1000 * cpu_p / args.speedup_trials:.2f} ms"
    )
    figures.append(
        ("pool(2) speed-up over serial (wall clock)", speedup, ">= 1.7x", speedup >= 1.7)
    )
    # What the same runs give once the cores the other engineers took are accounted for:
    # each executor's wall time scaled to full use of its cores (1 for serial, 2 for the pool).
    projected = (t_serial * min(1.0, cpu_s / t_serial)) / (t_pool2 * min(2.0, cpu_p / t_pool2) / 2)
    figures.append(
        ("  same, projected to free cores (CPU accounting, info)", projected, "(info)", True)
    )
    pool2.close()

    t0 = time.perf_counter()
    pool = PoolExecutor()  # every core
    _timed(_spec(args.kind, args.trials, "big"), pool, modules, tmp / "big")
    t_big_total = time.perf_counter() - t0
    print(
        f"pool x{pool.workers}: {args.trials} trials in {t_big_total:.2f} s (pool start included)"
    )
    limit = 60.0 * args.trials / 10_000
    figures.append(
        (
            f"{args.trials} trials with the pool / {limit:.0f} s budget",
            t_big_total / limit,
            "<= 1.0",
            t_big_total <= limit,
        )
    )

    t0 = time.perf_counter()
    dask = DaskExecutor("local", pool.workers)
    t_start = time.perf_counter() - t0
    t_dask_first = _timed(_spec(args.kind, 20, "warm-dask"), dask, modules, tmp / "wd")
    # Interleaved again, best of each: both executors stay started (what a long sweep
    # sees) and take turns, so a burst of someone else's load hits both alike.
    pool_1k, dask_1k = [], []
    for rep in range(args.reps):
        pool_1k.append(
            _timed(_spec(args.kind, args.dask_trials, f"pk{rep}"), pool, modules, tmp / f"pk{rep}")
        )
        dask_1k.append(
            _timed(_spec(args.kind, args.dask_trials, f"dk{rep}"), dask, modules, tmp / f"dk{rep}")
        )
    dask.close()
    pool.close()
    t_pool_1k, t_dask = min(pool_1k), min(dask_1k)
    best_p, best_d = pool_1k.index(t_pool_1k), dask_1k.index(t_dask)
    ratio = t_dask / t_pool_1k
    cold = (t_start + t_dask_first + t_dask) / t_pool_1k
    print(
        f"pool: {args.dask_trials} trials, best {t_pool_1k:.2f} s, all {_fmt(pool_1k)}; "
        f"dask LocalCluster: best {t_dask:.2f} s, all {_fmt(dask_1k)} "
        f"(cluster start {t_start:.2f} s, first batch {t_dask_first:.2f} s)"
    )
    cpu_pool, cpu_dask = _CPU[tmp / f"pk{best_p}"], _CPU[tmp / f"dk{best_d}"]
    print(
        f"cores obtained: pool {cpu_pool / t_pool_1k:.2f}, dask {cpu_dask / t_dask:.2f}; "
        f"trial CPU per trial: pool {1000 * cpu_pool / args.dask_trials:.2f} ms, "
        f"dask {1000 * cpu_dask / args.dask_trials:.2f} ms"
    )
    figures.append(("dask LocalCluster / pool, warm (wall clock)", ratio, "<= 1.3x", ratio <= 1.3))
    projected_d = (t_dask * min(2.0, cpu_dask / t_dask)) / (
        t_pool_1k * min(2.0, cpu_pool / t_pool_1k)
    )
    figures.append(
        ("  same, projected to free cores (CPU accounting, info)", projected_d, "(info)", True)
    )
    figures.append(("dask LocalCluster / pool, cold (start-up included)", cold, "(info)", True))

    print(f"load average after: {os.getloadavg()[0]:.2f}")
    print()
    print(f"{'figure':58s} {'ratio':>8s}  target")
    for name, value, target, ok in figures:
        print(f"{name:58s} {value:8.2f}  {target:8s} {'PASS' if ok else 'FAIL'}")
    return 0 if all(ok for *_, ok in figures) else 1


if __name__ == "__main__":
    sys.exit(main())
