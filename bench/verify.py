"""Benchmark of ``relbeh check`` (issue 6 §7), every figure a ratio to a baseline run here.

1. Proving ``behaviours/pass.rb`` for L = 2 with duplication and reordering: seconds
   (whole check: exploration, every property, the trap search), as a ratio to the 2 s
   target (must be < 1).
2. States per second beside SPIN's on the same exported Promela model, same run (SPIN
   at -O2, breadth-first, its search time only, the same state count): the ratio ours /
   SPIN's must be > 0.2 (within 5x).
3. The state budget bounds memory: peak traced memory of a run capped at 10% of the
   states, as a ratio to the full run's.

Timings are the best of ``--repeat`` runs (the machine is shared). Usage::

    python bench/verify.py [--repeat 3] [--no-spin]
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
import tracemalloc
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from relbeh_dsl.compiler import compile_file  # noqa: E402
from relbeh_dsl.export.promela import to_promela  # noqa: E402
from relbeh_dsl.verify import CheckOptions, check_commitment  # noqa: E402
from relbeh_dsl.verify import spin as spin_runner  # noqa: E402

TARGET_S = 2.0


def best_check(commitment, opts: CheckOptions, repeat: int):
    """Best wall and CPU time of ``repeat`` full checks (the machine is shared)."""
    best, cpu, res = float("inf"), float("inf"), None
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        res = check_commitment(commitment, opts)
        best = min(best, time.perf_counter() - t0)
        cpu = min(cpu, time.process_time() - c0)
    return best, cpu, res


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--no-spin", action="store_true")
    args = ap.parse_args()
    (c,) = compile_file(ROOT / "behaviours" / "pass.rb").module.commitments
    opts = CheckOptions(loss=2, dup=True, reorder=True)

    secs, cpu, res = best_check(c, opts, args.repeat)
    assert res.complete
    verdict = "all proved" if res.ok else f"{len(res.violated)} violated"
    print(
        f"pass.rb, L=2, dup+reorder: {res.states} states, {res.transitions} transitions, {verdict}"
    )
    print(
        f"  1. check time {secs:.2f}s wall ({cpu:.2f}s CPU) = {secs / TARGET_S:.2f} x the "
        f"{TARGET_S:.0f} s target (need < 1)"
    )

    ours_rate = res.states / res.seconds  # exploration only, like SPIN's search time
    if not args.no_spin and spin_runner.available():
        text = to_promela(c, opts)
        runs = [
            spin_runner.run_spin(text, None, opt="-O2", hash_bits=24) for _ in range(args.repeat)
        ]
        sp = min(runs, key=lambda r: r.seconds)
        assert sp.states == res.states and not sp.violated, (sp.states, res.states)
        rate_ratio = ours_rate / sp.states_per_second
        print(
            f"  2. states/s: relbeh {ours_rate:,.0f} (explore {res.seconds:.2f}s), SPIN {sp.states_per_second:,.0f} "
            f"(search {sp.seconds:.2f}s, {sp.states} states, {sp.stored} stored incl. atomic steps; "
            f"gcc {sp.compile_seconds:.1f}s) -> ratio {rate_ratio:.2f} (need > 0.2)"
        )
    else:
        print("  2. SPIN not available: states/s comparison skipped")

    tracemalloc.start()
    check_commitment(c, opts)
    full_peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    tracemalloc.start()
    capped = check_commitment(c, dataclasses.replace(opts, max_states=res.states // 10))
    cap_peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert not capped.complete and capped.states == res.states // 10
    print(
        f"  3. state budget {res.states // 10}: peak memory {cap_peak / 1e6:.1f} MB vs {full_peak / 1e6:.1f} MB "
        f"for the full run -> ratio {cap_peak / full_peak:.2f} (verdict: not proved, exit 2)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
