"""Compiler benchmarks (issue 2 §9), each printed as a ratio against a baseline measured
in the same process, so that the figures survive a noisy machine:

1. warm: compiling ``behaviours/pass.rb`` (parse, build, resolve, lower, check) against
   parsing it with a bare Lark LALR parser of the same grammar. Target: <= 10x.
2. size: generated files of ~100, ~1,000 and ~10,000 lines (copies of a pass-like
   behaviour, comments included). Target: 1,000 lines in < 100 ms, cost linear in size —
   the ratios t(1000)/t(100) and t(10000)/t(1000) should be near 10 (the bare Lark
   parse of the same files is printed alongside as the yardstick).
3. cold: ``relbeh validate`` of three shipped files (pass, firsthome, carry) in a
   fresh process against ``python -c pass``: whole processes, each timed from outside
   (wall clock and the child's CPU time, both from the same runs). Target: <= 8x. It
   imports neither Lark (the parser runs from generated tables, ``relbeh_dsl.lalr``)
   nor pydantic (it checks the plain IR, ``relbeh_dsl.ir_plain``). Printed alongside,
   without targets: the same check through typer (``relbeh validate -- FILES``),
   ``relbeh compile behaviours/pass.rb`` (which builds the pydantic IR), ``relbeh run
   scenarios/pass.toml`` (a 5 s pass), and ``import relbeh_dsl.ir``, the floor of any
   command that builds the pydantic IR. ``--instructions`` counts each process's
   instructions with valgrind's callgrind instead (one run each): the figure that a
   loaded machine does not disturb.

   Why the figures differed (issue 10 §5): the old cold line reported CPU time of all
   six shipped files, with ``.pyc`` files written by a first run; the 0.33 s / 23x
   figure was wall time of a fresh clone on a busy machine (``python -c pass`` itself
   takes several times its idle time under load, and the ratio moves with it), and CI
   exports ``PYTHONDONTWRITEBYTECODE=1``, so a process there may recompile every module
   of the repository from source. Both clocks are printed now; the target applies to
   both clocks (issue 10 §5 states it for the median wall time).

Run: ``python bench/compile.py`` (``--quick`` for fewer repetitions, ``--wall`` for
wall-clock instead of CPU time, ``--cold`` for the cold start only). Each timing is the
least (warm, size) or the median (cold) of several runs, in CPU time by default — this
machine is shared, and wall time then mostly measures the neighbours. The cold line
also gives the range of the ratios of the interleaved runs, a measure of the noise.
Exit status 1 when a target is missed.
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BEHAVIOURS = ROOT / "behaviours"

#: one generated behaviour: pass.rb's shape with comments, renamed per copy
TEMPLATE = """\
# copy {i}: a pass-like commitment (generated for the size benchmark)
behaviour b{i} {{
  doc "generated behaviour {i}"
  roles kicker, receiver
  initiator kicker

  params {{
    contact.repeat = 0.4s
    contact.timeout = 1.5s
  }}

  setup {{
    # the defender with the ball asks
    request when player_role == defender and has_ball and on_own_half
    accept when kicker.state == request and player_role == attacker and not on_own_half
  }}

  loop {{
    preparing after accept
    intercept after preparing
  }}

  switch {{
    preparing when me == kicker and receiver.state == accept
    intercept when me == kicker and behaviour == aimAndPass and ball_kicked
    done from intercept when me == receiver and succeeded(intercept)
    failed from * when failed or time_in_state > {t}s
  }}

  table {{
    states:   preparing,               intercept
    kicker:   aimAndPass(pass_target), standBy
    receiver: goTo(receive_position),  intercept
  }}
}}
"""


def generated(lines: int) -> str:
    """A valid file of about ``lines`` lines (whole behaviours, never fewer lines)."""
    parts: list[str] = []
    count = 0
    i = 0
    while count < lines:
        text = TEMPLATE.format(i=i, t=5 + i % 7)
        parts.append(text)
        count += text.count("\n") + 1
        i += 1
    return "\n".join(parts)


def best_of(fn, repeat: int) -> float:
    """The least CPU time of ``repeat`` runs: on a shared machine, wall time mostly
    measures the other processes (``--wall`` switches to it)."""
    clock = time.perf_counter if WALL else time.process_time
    best = float("inf")
    for _ in range(repeat):
        t0 = clock()
        fn()
        best = min(best, clock() - t0)
    return best


WALL = False


def bench_warm(repeat: int) -> tuple[float, float]:
    from lark import Lark

    from relbeh_dsl.compiler import compile_source
    from relbeh_dsl.grammar import grammar_text

    text = (BEHAVIOURS / "pass.rb").read_text("utf-8")
    bare = Lark(grammar_text(), parser="lalr")
    result = compile_source(text, "pass.rb", base_dir=BEHAVIOURS)  # warm every cache
    assert result.ok, result.diagnostics
    t_bare = best_of(lambda: bare.parse(text), repeat * 5)
    t_compile = best_of(lambda: compile_source(text, "pass.rb", base_dir=BEHAVIOURS), repeat * 5)
    return t_compile, t_bare


def bench_size(repeat: int) -> list[tuple[int, float, float]]:
    from lark import Lark

    from relbeh_dsl.compiler import compile_source
    from relbeh_dsl.grammar import grammar_text

    bare = Lark(grammar_text(), parser="lalr")
    out = []
    for lines in (100, 1000, 10000):
        text = generated(lines)
        result = compile_source(text, "gen.rb")
        assert result.ok, result.diagnostics[:3]
        n = text.count("\n") + 1
        reps = repeat if lines < 10000 else max(1, repeat // 2)
        t_compile = best_of(lambda text=text: compile_source(text, "gen.rb"), reps)
        t_bare = best_of(lambda text=text: bare.parse(text), reps)
        out.append((n, t_compile, t_bare))
    return out


#: the files of the cold-start figure of issue 10 §5
COLD_FILES = ("pass.rb", "firsthome.rb", "carry.rb")


def _relbeh(*args: str) -> list[str]:
    """``relbeh ARGS`` as a user runs it: the console script next to this interpreter
    (else on PATH), else the interpreter running the CLI's entry point."""
    beside = Path(sys.executable).with_name("relbeh")
    exe = str(beside) if beside.exists() else shutil.which("relbeh")
    if exe:
        return [exe, *args]
    return [sys.executable, "-c", "from relbeh_cli import main; main()", *args]


def _command(*options: str) -> list[str]:
    """``relbeh validate [OPTIONS] FILES`` of the cold-start figure."""
    return _relbeh("validate", *options, *(str(BEHAVIOURS / name) for name in COLD_FILES))


def cold_commands() -> dict[str, list[str]]:
    """The processes of the cold-start figure, ``base`` (``python -c pass``) first."""
    return {
        "base": [sys.executable, "-c", "pass"],
        "plain": _command(),
        "typer": _command("--"),  # '--' is not plain: typer parses the command line
        "compile": _relbeh("compile", str(BEHAVIOURS / "pass.rb")),
        "run": _relbeh("run", str(ROOT / "scenarios" / "pass.toml")),
        "ir": [sys.executable, "-c", "import relbeh_dsl.ir"],
    }


#: label and target of each cold-start line
COLD_LINES = {
    "plain": ("relbeh validate (3 files)  ", 8.0),
    "typer": ("validate -- (through typer)", None),
    "compile": ("relbeh compile pass.rb     ", None),
    "run": ("relbeh run scenarios/pass  ", 15.0),  # issue 17
    "ir": ("python -c 'import ...ir'   ", None),
}


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def bench_cold(repeat: int) -> dict[str, list[float]]:
    """A new process each time (bytecode caches allowed, as after any install): the
    timings of each of :func:`cold_commands`, interleaved so that load changes hit all
    alike; each key's ``:wall`` twin holds wall-clock times."""
    commands = cold_commands()
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    for argv in commands.values():  # write .pyc files once
        subprocess.run(argv, capture_output=True, cwd=ROOT, env=env)
    times: dict[str, list[float]] = {n: [] for name in commands for n in (name, f"{name}:wall")}
    for _ in range(repeat):
        for name, argv in commands.items():
            t0, c0 = time.perf_counter(), _children_cpu()
            res = subprocess.run(argv, capture_output=True, cwd=ROOT, env=env)
            times[f"{name}:wall"].append(time.perf_counter() - t0)
            times[name].append(time.perf_counter() - t0 if WALL else _children_cpu() - c0)
            if res.returncode != 0:
                raise SystemExit(f"{argv[:2]} failed: {res.stderr.decode()[-500:]}")
    return times


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer repetitions")
    ap.add_argument("--wall", action="store_true", help="wall-clock instead of CPU time")
    ap.add_argument("--cold", action="store_true", help="the cold start only")
    ap.add_argument(
        "--instructions",
        action="store_true",
        help="cold start in instructions counted by valgrind (implies --cold)",
    )
    args = ap.parse_args()
    global WALL
    WALL = args.wall
    repeat = 3 if args.quick else 10
    print(f"timings: {'wall clock' if WALL else 'CPU time'} (best of runs; cold: median)")
    ok = True
    if args.instructions:
        ok = _report_instructions()
        print("all targets met" if ok else "TARGET MISSED")
        return 0 if ok else 1
    if not args.cold:
        ok &= _bench_compiler(repeat)
    ok &= _report_cold(bench_cold(repeat))
    print("all targets met" if ok else "TARGET MISSED")
    return 0 if ok else 1


def _bench_compiler(repeat: int) -> bool:
    """The warm and size benchmarks (1 and 2); True when their targets are met."""
    ok = True
    t_compile, t_bare = bench_warm(repeat)
    ratio = t_compile / t_bare
    ok &= ratio <= 10
    print(
        f"warm  pass.rb compile {t_compile * 1e3:7.2f} ms / bare Lark LALR parse "
        f"{t_bare * 1e3:6.2f} ms = {ratio:5.2f}x  (target <= 10x)"
    )

    sizes = bench_size(repeat)
    for n, tc, tb in sizes:
        print(
            f"size  {n:6d} lines  compile {tc * 1e3:8.1f} ms  bare Lark {tb * 1e3:8.1f} ms"
            f"  ({tc / tb:4.2f}x)  {tc / n * 1e6:6.1f} us/line"
        )
    (n1, c1, b1), (n2, c2, b2), (n3, c3, b3) = sizes
    ok &= c2 < 0.100
    print(f"size  1,000-line file compiles in {c2 * 1e3:.1f} ms  (target < 100 ms)")
    for (na, ca, ba), (nb, cb, bb) in (((n1, c1, b1), (n2, c2, b2)), ((n2, c2, b2), (n3, c3, b3))):
        print(
            f"size  t({nb})/t({na}) = {cb / ca:5.2f} for {nb / na:4.1f}x the lines "
            f"(per-line cost ratio {(cb / nb) / (ca / na):4.2f}; bare Lark {bb / ba:5.2f})"
        )
    ok &= (c3 / n3) / (c1 / n1) < 2.0  # linear, within the noise of a shared machine
    return ok


def _report_cold(times: dict[str, list[float]]) -> bool:
    """Print the cold-start ratios (whole processes); True when validate (issue 10) and
    run (issue 17) meet their targets in both CPU and wall time."""
    ok = True
    for clock in ("", ":wall"):
        base = statistics.median(times["base" + clock])
        for name, (label, target) in COLD_LINES.items():
            t = statistics.median(times[name + clock])
            ratio = t / base
            runs = [a / b for a, b in zip(times[name + clock], times["base" + clock], strict=True)]
            goal = f"(target <= {target:g}x)" if target else "(no target)"
            print(
                f"cold{clock or ':cpu ':5} {label} {t * 1e3:6.0f} ms / python -c pass"
                f" {base * 1e3:5.0f} ms = {ratio:5.2f}x  {goal}  runs {min(runs):.1f}-{max(runs):.1f}x"
            )
            if target:  # the issue states it for wall time; CPU time is steadier here
                ok &= ratio <= target
    print(f"load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    return ok


def instructions(argv: list[str], env: dict[str, str]) -> int:
    """The instructions the process ``argv`` executes (valgrind's callgrind)."""
    res = subprocess.run(
        ["valgrind", "--tool=callgrind", "--callgrind-out-file=/dev/null", *argv],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env=env,
    )
    found = [line for line in res.stderr.splitlines() if "Collected :" in line]
    if not found:
        raise SystemExit(f"callgrind gave no count for {argv[:2]}: {res.stderr[-500:]}")
    return int(found[-1].rsplit(":", 1)[1])


def _report_instructions() -> bool:
    """The cold-start ratios in instructions; True when validate meets its target."""
    if shutil.which("valgrind") is None:
        raise SystemExit("--instructions needs valgrind on PATH")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    commands = cold_commands()
    for argv in commands.values():  # write .pyc files once
        subprocess.run(argv, capture_output=True, cwd=ROOT, env=env)
    base = instructions(commands["base"], env)
    ok = True
    for name, (label, target) in COLD_LINES.items():
        n = instructions(commands[name], env)
        goal = f"(target <= {target:g}x)" if target else "(no target)"
        print(
            f"cold:instr {label} {n / 1e6:7.1f} M / python -c pass {base / 1e6:5.1f} M"
            f" = {n / base:5.2f}x  {goal}"
        )
        if target:
            ok &= n / base <= target
    return ok


if __name__ == "__main__":
    raise SystemExit(main())
