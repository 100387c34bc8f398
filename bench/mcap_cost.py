"""Benchmark: the cost of ``relbeh run --mcap`` against ``--trace`` (issue 15 §5).

    python bench/mcap_cost.py [--scenario scenarios/eight.toml] [--repeat N] [--seconds S]

Runs the scenario for S simulated seconds (stop rule off) three ways, interleaved,
best of N, each timed in this process' CPU time: no output, ``--trace`` (JSON Lines)
and ``--mcap`` (per robot state, radio and blackboard, and the scene). Prints each time
and the ratio mcap / trace (target <= 1.20) and the files' sizes.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from relbeh_cli.cmd_run import _open_mcap, prepare  # noqa: E402
from runtime.engine import RuleBook  # noqa: E402
from runtime.field.run import run_scenario  # noqa: E402
from runtime.trace import TraceWriter  # noqa: E402

_clock = time.process_time


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenario", default=str(ROOT / "scenarios" / "eight.toml"))
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--seconds", type=float, default=10.0)
    args = ap.parse_args()
    sc, modules, _ = prepare(args.scenario, ("stop.on=[]",))
    book = RuleBook()
    out = Path(tempfile.mkdtemp(prefix="relbeh-bench-mcap-"))
    meta = {"scenario": sc.name, "seed": sc.seed}
    best = {"none": float("inf"), "trace": float("inf"), "mcap": float("inf")}

    def once(kind: str) -> float:
        writer = log = None
        if kind == "trace":
            writer = TraceWriter.open(out / "t.jsonl", meta)
        if kind == "mcap":
            log = _open_mcap(out / "t.mcap", meta, sc, True)
        t0 = _clock()
        run_scenario(
            sc,
            modules=modules,
            until=args.seconds,
            rulebook=book,
            trace=writer,
            observer=None if log is None else log.observe,
        )
        if writer is not None:
            writer.close()
        if log is not None:
            log.commit()
        return _clock() - t0

    once("none")  # warm up (imports, rule compilation)
    for _ in range(args.repeat):
        for kind in best:
            best[kind] = min(best[kind], once(kind))
    sim_s = args.seconds
    for kind, t in best.items():
        print(
            f"{kind:<6} {t * 1000:8.1f} ms CPU for {sim_s:g} simulated s ({sim_s / t:,.0f}x real time)"
        )
    print(
        f"mcap / trace = {best['mcap'] / best['trace']:.3f}  (target <= 1.20); "
        f"over no output: trace +{100 * (best['trace'] / best['none'] - 1):.1f} %, "
        f"mcap +{100 * (best['mcap'] / best['none'] - 1):.1f} %"
    )
    print(
        f"sizes: trace {(out / 't.jsonl').stat().st_size / 1024:.0f} KiB, "
        f"mcap {(out / 't.mcap').stat().st_size / 1024:.0f} KiB"
    )


if __name__ == "__main__":
    main()
