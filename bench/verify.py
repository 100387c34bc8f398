"""Benchmark of ``relbeh check`` against the targets of issue 11 §4, side by side.

Each target runs in its own process (so its peak memory is its own), best of
``--repeat`` runs by wall time, CPU time beside it (the machine is shared: CPU is the
steadier figure):

* ``tests/runtime/trio.rb`` proved at L = 1 in at most 10 s, and at L = 2 in at most
  120 s, both under 2 GB;
* a four-role commitment (``tests/verify/quartet/quartet.rb``) proved at L = 1;
* ``behaviours/pass.rb`` at L = 2 with duplication and reordering in at most 1 s;
* ``behaviours/carry.rb`` at L = 2 in at most 10 s (issue 12);
* a role set of three receivers (``tests/verify/rolesets/attack4.rb``) at L = 0, and
  at L = 1 in at most 30 s (issue 13);
* states per second of our search against SPIN's (``-O2 -DBFS -DSAFETY``) on the model
  ``relbeh compile --format promela`` exports for the same options, on ``pass.rb`` at
  L = 2 with dup and reorder: both the CPU time of the search alone (ours around
  ``explore``, SPIN's of ``pan``), interleaved in one process, best of ``--repeat``.

``--fields NAME`` measures where a target's states come from instead: for each field
of the joint state, how many times more states there are than with that field blanked
(the factor it multiplies the state count by; 1.00: no two states differ only in it).

Usage::

    python bench/verify.py [--repeat 3] [--no-spin] [--only NAME] [--max-states N]
    python bench/verify.py --fields "trio L=1"
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from relbeh_dsl.compiler import compile_file  # noqa: E402
from relbeh_dsl.verify import CheckOptions, check_commitment  # noqa: E402

#: a four-role commitment (the four-role target)
QUARTET = "tests/verify/quartet/quartet.rb"

#: name -> (source, options, seconds target or None, memory target in GB)
TARGETS = {
    "trio L=1": ("tests/runtime/trio.rb", CheckOptions(loss=1), 10.0, 2.0),
    "trio L=2": ("tests/runtime/trio.rb", CheckOptions(loss=2), 120.0, 2.0),
    "quartet L=1": (QUARTET, CheckOptions(loss=1), None, 2.0),
    "pass L=2 dup+reorder": (
        "behaviours/pass.rb",
        CheckOptions(loss=2, dup=True, reorder=True),
        1.0,
        2.0,
    ),
    "carry L=2": ("behaviours/carry.rb", CheckOptions(loss=2), 10.0, 2.0),
    # issue 13: a role set of three receivers
    "attack4 L=0": ("tests/verify/rolesets/attack4.rb", CheckOptions(loss=0), None, 2.0),
    "attack4 L=1": ("tests/verify/rolesets/attack4.rb", CheckOptions(loss=1), 30.0, 2.0),
}


def _commitment(source: str):
    (c,) = compile_file(ROOT / source).module.commitments
    return c


def one(name: str, repeat: int, max_states: int) -> dict:
    """Run one target ``repeat`` times in this process; its figures as a dict."""
    source, opts, _, _ = TARGETS[name]
    opts = CheckOptions(**{**opts.__dict__, "max_states": max_states})
    c = _commitment(source)
    best = None
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        r = check_commitment(c, opts)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        if best is None or wall < best["wall"]:
            best = {
                "wall": wall,
                "cpu": cpu,
                "search": r.search_seconds,
                "states": r.states,
                "complete": r.complete,
                "verdict": "all proved"
                if r.ok
                else ("NOT PROVED (budget)" if not r.complete else "")
                + " ".join(f"{p.name} violated" for p in r.violated),
            }
    best["rss_gb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6
    return best


def fields(name: str, max_states: int) -> None:
    """Print, per field of the joint state of target ``name``, the factor by which it
    multiplies the stored states (states / states with that field blanked)."""
    from relbeh_dsl.verify.explore import explore
    from relbeh_dsl.verify.team import TeamModel

    source, opts, _, _ = TARGETS[name]
    opts = CheckOptions(**{**opts.__dict__, "max_states": max_states})
    g = explore(TeamModel(_commitment(source), opts))
    states = [g.layout.decode(c) for c in g.codes]
    n = len(states)
    print(f"{name}: {n:,} states{'' if g.complete else ' (budget reached)'}")

    def factor(blank) -> float:
        return n / len({blank(s) for s in states})

    for f in states[0].locs[0]._fields:
        x = factor(lambda s, f=f: (tuple(lc._replace(**{f: None}) for lc in s.locs), *s[1:]))
        print(f"  robot.{f:<8} {x:6.2f}x")
    for f in states[0].chans[0]._fields:
        x = factor(lambda s, f=f: (s.locs, tuple(ch._replace(**{f: 0}) for ch in s.chans), *s[2:]))
        print(f"  channel.{f:<8} {x:6.2f}x")
    print(f"  alone          {factor(lambda s: s[:3]):6.2f}x")


def spin_rate(repeat: int) -> dict | None:
    """States per second of our search and of SPIN's on pass L=2 dup+reorder, timed the
    same way (CPU time of the search alone: ours around ``explore``, SPIN's of ``pan``,
    without compiling) and interleaved in this one process, best of ``repeat`` each."""
    from relbeh_dsl.export.promela import to_promela
    from relbeh_dsl.verify import spin as spin_runner
    from relbeh_dsl.verify.explore import explore
    from relbeh_dsl.verify.team import TeamModel

    if not spin_runner.available():
        return None
    _, opts, _, _ = TARGETS["pass L=2 dup+reorder"]
    c = _commitment("behaviours/pass.rb")
    text = to_promela(c, opts)
    ours, theirs = [], []
    for _ in range(repeat):
        c0 = time.process_time()
        states = len(explore(TeamModel(c, opts)).codes)
        ours.append((time.process_time() - c0, states))
        sp = spin_runner.run_spin(text, None, opt="-O2", hash_bits=24)
        theirs.append((sp.cpu_seconds, sp.states))
    o, s = min(ours), min(theirs)
    return {"ours": o[1] / o[0], "spin": s[1] / s[0], "same": o[1] == s[1]}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--no-spin", action="store_true")
    ap.add_argument("--only", help="run one target (used for the child processes)")
    ap.add_argument("--max-states", type=int, default=30_000_000)
    ap.add_argument("--fields", metavar="NAME", help="where a target's states come from")
    args = ap.parse_args()
    if args.fields:
        fields(args.fields, args.max_states)
        return 0
    if args.only:
        print(json.dumps(one(args.only, args.repeat, args.max_states)))
        return 0
    print(f"{'target':<22} {'states':>10} {'wall s':>8} {'CPU s':>8} {'GB':>5}  target  verdict")
    rows = {}
    for name, (_, _, secs, gb) in TARGETS.items():
        out = subprocess.run(
            [sys.executable, __file__, "--only", name, "--repeat", str(args.repeat),
             "--max-states", str(args.max_states)],
            capture_output=True, text=True, check=False,
        )  # fmt: skip
        if out.returncode != 0:
            print(f"{name:<22} failed: {out.stderr.strip().splitlines()[-1:]}")
            continue
        r = rows[name] = json.loads(out.stdout)
        want = f"<={secs:g}s" if secs else "proved"
        met = r["complete"] and r["rss_gb"] <= gb and (secs is None or r["wall"] <= secs)
        print(
            f"{name:<22} {r['states']:>10,} {r['wall']:>8.2f} {r['cpu']:>8.2f} "
            f"{r['rss_gb']:>5.2f}  {want:<7} {r['verdict']} [{'met' if met else 'NOT met'}]"
        )
    sp = None if args.no_spin else spin_rate(args.repeat)
    if sp:
        same = "same state count" if sp["same"] else "STATE COUNTS DIFFER"
        print(
            f"states/s on pass L=2 dup+reorder (search CPU, best of {args.repeat}): relbeh "
            f"{sp['ours']:,.0f}, SPIN {sp['spin']:,.0f} ({same}) -> ratio "
            f"{sp['ours'] / sp['spin']:.2f} (need >= 1)"
        )
    elif not args.no_spin:
        print("SPIN not available: states/s comparison skipped")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
