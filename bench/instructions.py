"""Instruction counts of the field's hot paths under callgrind: repeatable under load.

    python bench/instructions.py [--case pass|eight|bare|bare-public|trial ...] [--runs N]
                                 [--root TREE]

CPU time on a machine shared with other processes swings by tens of per cent; the
number of instructions a run executes does not (it moves by well under 1 % between
runs). Each case runs in its own ``valgrind --tool=callgrind`` process: the set-up and
one warm-up run first, then ``--runs`` measured runs between two calls of
``os.getppid()``; callgrind dumps its counters on entering ``getppid``
(``--dump-before``), so the second dump holds exactly the measured runs. The objects
made before them are frozen out of the garbage collector's view (``gc.freeze``): a
full collection over the imported modules landing inside the measured runs or not
would otherwise move the count by millions between two trees. Printed:
millions of instructions (Ir) per run, and the stack / bare-loop ratios.

Cases (the workloads of ``bench/sim.py``, and one sweep trial):

* ``pass``, ``eight``: ``scenarios/pass.toml`` / ``eight.toml`` for 10 simulated seconds
  with the stop rule off (``bench/sim.py``'s stack);
* ``bare``, ``bare-public``: ``bench/sim.py``'s bare pymunk loops over the pass' space
  (cffi calls, or pymunk's public properties);
* ``trial``: one trial of ``experiments/full_pass.toml`` through its trial kind, set-up
  of the field included (what a sweep worker does per trial);
* ``trace``, ``mcap``: ``bench/mcap_cost.py``'s runs (``eight.toml``, 10 simulated s, its
  own seed) writing ``--trace`` / ``--mcap`` (each file opened before the measured runs,
  closed in them); printed with their ratio, issue 15's ``--mcap`` cost;
* ``process``: the whole process ``relbeh run scenarios/pass.toml`` (imports, compiling,
  the run, the summary) against ``python -c pass``: the instructions of each process
  from start to exit, and their ratio (the cold-start figure of issue 17, repeatable).
"""

from __future__ import annotations

import argparse
import gc
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
CASES = ("pass", "eight", "bare", "bare-public", "trial", "trace", "mcap", "process")


def _workload(case: str, root: Path = ROOT, runs: int = 1):
    """A function running ``case`` once (its argument: the run's index, a seed) on the
    source tree ``root``, ``runs`` + 1 times (a warm-up, then the measured runs)."""
    sys.path[:0] = [str(root), str(root / "bench")]
    import sim

    from relbeh_cli.cmd_run import prepare
    from runtime.engine import RuleBook

    if case == "trial":
        from relbeh_cli.cmd_experiment import compile_behaviours
        from runtime.sweep.context import TrialContext
        from runtime.sweep.kinds import default_kinds
        from runtime.sweep.spec import load_spec

        path = root / "experiments" / "full_pass.toml"
        spec = load_spec(path)
        kind = default_kinds().get(spec.kind)
        trial = kind.resolve()
        ctx = TrialContext()
        params = {**kind.params, **spec.points()[0]}
        params["_modules"] = compile_behaviours(spec, path)
        params["scenario"] = str(ROOT / "scenarios" / "pass.toml")
        return lambda k: trial(dict(params), 1000 + k, ctx)
    if case in ("trace", "mcap"):
        return _logged(case, root, runs + 1)
    name = "eight" if case == "eight" else "pass"
    sc, modules, _ = prepare(root / "scenarios" / f"{name}.toml", ("stop.on=[]",))
    if case.startswith("bare"):
        public = case == "bare-public"
        return lambda k: sim.bare_loop(sc, public=public)
    book = RuleBook()
    return lambda k: sim.stack(sc, modules, book, k)


def _logged(case: str, root: Path, n: int):
    """``n`` runs of ``bench/mcap_cost.py`` writing a trace or an MCAP log: the outputs
    are opened now (the MCAP log builds a world for its drawing meta), each run writes
    and closes one."""
    from relbeh_cli.cmd_run import _open_mcap, prepare
    from runtime.engine import RuleBook
    from runtime.field.run import run_scenario
    from runtime.trace import TraceWriter

    sc, modules, _ = prepare(root / "scenarios" / "eight.toml", ("stop.on=[]",))
    book = RuleBook()
    out = Path(tempfile.mkdtemp(prefix="relbeh-instructions-"))
    meta = {"scenario": sc.name, "seed": sc.seed}
    opened: list[tuple[Any, Any]]
    if case == "trace":
        opened = [(TraceWriter.open(out / f"{k}.jsonl", meta), None) for k in range(n)]
    else:
        opened = [(None, _open_mcap(out / f"{k}.mcap", meta, sc, True)) for k in range(n)]

    def run(k: int) -> None:
        writer, log = opened[k]
        run_scenario(
            sc,
            modules=modules,
            until=10.0,
            rulebook=book,
            trace=writer,
            observer=None if log is None else log.observe,
        )
        if writer is not None:
            writer.close()
        else:
            log.commit()

    return run


def _inner(case: str, runs: int, root: Path) -> None:
    run = _workload(case, root, runs)
    run(0)  # warm-up: imports, caches, condition compilation
    # The objects made so far (modules, compiled rules) leave the collector's view: a
    # full collection traversing them, which lands inside the measured runs or not
    # depending on the allocation history, would move the count by millions.
    gc.collect()
    gc.freeze()
    os.getppid()  # callgrind dumps here: everything before is the first part
    for k in range(runs):
        run(k + 1)
    os.getppid()  # and here: the second part is the measured runs


def _totals(path: Path) -> int:
    text = path.read_text(errors="replace")
    m = re.search(r"^(?:summary|totals): (\d+)", text, re.MULTILINE)
    if m is None:
        raise SystemExit(f"no totals in {path}")
    return int(m.group(1))


def measure(case: str, runs: int, root: Path = ROOT) -> float:
    """Instructions per run of ``case`` (millions) on the tree ``root``, under callgrind."""
    with tempfile.TemporaryDirectory(prefix="relbeh-callgrind-") as tmp:
        out = Path(tmp) / "cg.out"
        cmd = [
            "valgrind",
            "--tool=callgrind",
            "--dump-before=getppid",
            "--dump-instr=no",
            "--compress-strings=no",
            f"--callgrind-out-file={out}",
            sys.executable,
            str(Path(__file__).resolve()),
            "--inner",
            case,
            "--runs",
            str(runs),
            "--root",
            str(root),
        ]
        env = {**os.environ, "PYTHONHASHSEED": "0"}
        res = subprocess.run(cmd, capture_output=True, text=True, env=env)
        if res.returncode != 0:
            raise SystemExit(
                f"callgrind of {case} failed ({res.returncode}):\n{res.stderr[-2000:]}"
            )
        parts = sorted(Path(tmp).glob("cg.out.*"), key=lambda p: int(p.name.rsplit(".", 1)[1]))
        if len(parts) < 2:
            raise SystemExit(f"callgrind of {case}: expected two dumps, found {len(parts)}")
        return _totals(parts[1]) / runs / 1e6


def measure_process(argv: list[str], root: Path = ROOT) -> float:
    """Instructions (millions) of the whole process ``argv``, run in ``root``, once its
    modules' bytecode is written (a first run, outside callgrind: this machine exports
    ``PYTHONDONTWRITEBYTECODE=1``, and a module recompiled from source in every process
    would be counted as start-up, as an installed package never pays it)."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env.update(PYTHONHASHSEED="0", PYTHONPATH=str(root))
    subprocess.run(argv, capture_output=True, env=env, cwd=root, check=False)
    with tempfile.TemporaryDirectory(prefix="relbeh-callgrind-") as tmp:
        out = Path(tmp) / "cg.out"
        cmd = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", *argv]
        res = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=root)
        if res.returncode != 0:
            raise SystemExit(
                f"callgrind of {argv} failed ({res.returncode}):\n{res.stderr[-2000:]}"
            )
        return _totals(out) / 1e6


def _process(root: Path) -> tuple[float, float]:
    """(relbeh run scenarios/pass.toml, python -c pass): instructions of each process."""
    relbeh = [sys.executable, "-c", "from relbeh_cli import main; main()"]
    run = measure_process([*relbeh, "run", "scenarios/pass.toml"], root)
    bare = measure_process([sys.executable, "-c", "pass"], root)
    return run, bare


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", action="append", choices=CASES, help="default: all")
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument(
        "--root", type=Path, default=ROOT, help="the source tree to measure (default: this one)"
    )
    ap.add_argument("--inner", choices=CASES, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    root = args.root.resolve()
    if args.inner:
        _inner(args.inner, args.runs, root)
        return 0
    if shutil.which("valgrind") is None:
        raise SystemExit("valgrind is not installed")
    cases = args.case or list(CASES)
    got = {}
    for case in cases:
        if case == "process":
            run, bare = _process(root)
            print(
                f"  process      relbeh run scenarios/pass.toml {run:8.1f} M instructions,"
                f" python -c pass {bare:6.1f} M: {run / bare:5.1f}x",
                flush=True,
            )
            continue
        got[case] = measure(case, args.runs, root)
        print(f"  {case:<12} {got[case]:8.2f} M instructions per run", flush=True)
    for bare in ("bare", "bare-public"):
        if "pass" in got and bare in got:
            print(f"  pass / {bare:<12} {got['pass'] / got[bare]:6.2f}")
    if "trace" in got and "mcap" in got:
        print(f"  mcap / trace        {got['mcap'] / got['trace']:6.3f}  (target <= 1.20)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
