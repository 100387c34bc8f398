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

ROOT = Path(__file__).resolve().parents[1]
CASES = ("pass", "eight", "bare", "bare-public", "trial", "process")


def _workload(case: str, root: Path = ROOT):
    """A function running ``case`` once (its argument: the run's index, a seed) on the
    source tree ``root``."""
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
    name = "eight" if case == "eight" else "pass"
    sc, modules, _ = prepare(root / "scenarios" / f"{name}.toml", ("stop.on=[]",))
    if case.startswith("bare"):
        public = case == "bare-public"
        return lambda k: sim.bare_loop(sc, public=public)
    book = RuleBook()
    return lambda k: sim.stack(sc, modules, book, k)


def _inner(case: str, runs: int, root: Path) -> None:
    run = _workload(case, root)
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
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
