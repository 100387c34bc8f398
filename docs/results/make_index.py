"""Write docs/results/README.md: every Chapter 8 figure next to ours, one table.

    python docs/results/make_index.py

Reads the stored results of each experiment directory here (nothing reruns) through
the same code as ``relbeh report`` and lists every report row that has a thesis figure.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from runtime.sweep.report import _fmt, render  # noqa: E402
from runtime.sweep.stats import Interval  # noqa: E402
from runtime.sweep.store import load_results  # noqa: E402

HERE = Path(__file__).resolve().parent
ORDER = [
    "latency",
    "comm_sweep",
    "comm_random",
    "aimandpass",
    "intercept",
    "stationary",
    "ball_velocity",
    "ball_velocity_model",
    "full_pass",
    "integrated_pass",
    "integrated_pass_received",
    "dropout",
    "firsthome",
    "firsthome_comm",
    "bottlenecks",
    "beyond_pass",
    "beyond_ablation",
    "beyond_integrated",
    "attack3",
    "attack3_plain",
    "give_and_go",
    "give_and_go_beyond",
    "calibrate_aimandpass",
    "calibrate_ball_noise",
]
#: per experiment, the points shown in the index (the rest are in its report)
SHOW = {"comm_sweep": {"contact.repeat": 0.4, "contact.timeout": 1.5, "repeat.max": 5}}


FINDINGS = """## Beyond the thesis

- **Commitments inside commitments** (§9.1.2's second extension, issue 13): a
  give-and-go whose two states each run the pass as an inner commitment, against the
  plain pass, in [give_and_go.md](give_and_go.md): with the thesis' software the one-two
  is done in [give_and_go](give_and_go/report.md), with the pass of beyond_pass in
  [give_and_go_beyond](give_and_go_beyond/report.md).

- **The integrated pass's done rule.** Table 6.4 ends the integrated pass (done) as
  soon as the receiver's behaviour is intercept, that is right after the kick; the
  receiver's individual policy then takes over and rarely goes for the ball, so the
  integrated pass almost never ends with the ball received, even with the kicker's speed
  controlled and no sensing noise ([integrated_pass](integrated_pass/report.md)).
  Giving it the simple pass's done rule (Table 6.2: the receiver's intercept succeeded;
  `behaviours/integrated_pass_received.rb`, proved by `relbeh check` like the original)
  makes that set-up succeed almost always
  ([integrated_pass_received](integrated_pass_received/report.md)); with the thesis'
  imperfections in play it still fails nearly always. What each of the four §9.2
  bottlenecks costs, alone and together, is measured on paired seeds in
  [bottlenecks](bottlenecks/report.md); the software that makes the pass work on the
  same hardware is in the table above.
- **A radio dropout during the pass** ([dropout](dropout/report.md)): a silence longer
  than about contact.timeout - contact.repeat - latency ends the commitment with lost
  contact (contact counts from the last message's send stamp); a shorter one keeps it but releases the receiver late, and how late matters non-monotonically
  (a receiver released while the ball is close bumps it; one released later meets a
  slowed ball).
- **Protocol defects found by `relbeh check`** and fixed in `behaviours/` (each fix
  commented "Not in the thesis"): the done/failed split with no loss, conflicts between
  the failed rule and the intercept and done rules, and FirstHome's missing reaction
  when both agents get home in the same tick (docs/verification.md).
""".splitlines()


USAGE = """## Running experiments

```
relbeh experiment experiments/comm_sweep.toml            # process pool on every core
relbeh experiment FILE --trials 50 --out out/x --serial  # in this process
relbeh experiment FILE --dask local                      # Dask LocalCluster
relbeh experiment FILE --dask tcp://HOST:8786            # a running Dask scheduler
relbeh experiment FILE --out out/x --resume              # after a kill: finish the rest
relbeh report out/x                                      # rebuild report.md + PNGs only
```

An experiment file (TOML, every key checked) names a trial `kind` (see
`runtime/sweep/kinds/__init__.py`: `ball_velocity`, `pass_protocol`, `aim_and_pass`,
`intercept`, `field_pass`, `integrated_pass`, `firsthome`, `still_ball_velocity`), fixed
`[params]` (field kinds take any scenario key as `"set.<key>" = value`; a `scenario`
path is relative to the experiment file), what varies
(`[vary] mode = "grid"` with lists, or `mode = "random"` with `samples` and
`{uniform = [a, b]}`, `{loguniform = [a, b]}`, `{randint = [a, b]}`, `{choice = [...]}`),
`trials` per point, the root `seed` (trial seeds: `SeedSequence(seed).spawn` per point
and per trial, recorded in the results), and the `[report]`: `[[report.rows]]` (metric,
`proportion` or `mean`, optional `where` filter, the thesis' figure) and
`[[report.plots]]` (`bar`, `line`, `hist`, `tradeoff`; `fixed` selects points).
Every number must be finite; a grid holds at most 100,000 points and an experiment at
most 10,000,000 trials; every point is checked before the first trial (parameter
types, the kind's bounds, the scenario loading with the point's `set.` overrides), so
a bad value is one message naming its key, not an error row per trial.
Results: `DIR/manifest.json`, `DIR/parts/*.parquet` (streamed), `DIR/results.parquet`
and `results.csv` (sorted by point and replicate; identical whatever the executor and
after `--resume`); a trial that raises is an error row with its seed, and so is a trial
whose worker process dies (a crash in C code): the sweep goes on. One run at a time
writes into `DIR` (a second one exits 2 naming the first one's pid; a killed run leaves
no stale lock). `--resume` reads the stored parts back and reruns every trial that no
readable part holds, and refuses (exit 2, naming the files) when an input file changed:
the scenarios, the behaviour files and their imports. Killing the run (SIGKILL,
SIGTERM, Ctrl-C) takes its pool workers with it. Exit status: 0 clean, 1 some trials
raised or the result is partial, 2 bad file or options, folder in use, changed inputs.

### Executors

The trials are cut into batches that shrink towards the end of a run (guided
self-scheduling), so no worker waits long for the last one; each worker derives its
trials' seeds from the root seed, so the main process only plans coordinates. A Dask
task costs about 5 ms of CPU across client, scheduler and worker, against well under
1 ms for the process pool, so Dask gets fewer, larger batches (at least 32 trials). A
LocalCluster started by `--dask local` runs without the workers' sampling profiler and
with slow monitor timers, which on a small machine take the GIL from millisecond
trials; a remote scheduler (`tcp://`) keeps its operator's configuration.
`python bench/experiment.py` measures all three targets in one run (10,000 trials with
the pool; pool on 2 workers against serial; Dask LocalCluster against the pool on
1,000 trials), each as a best of five interleaved repetitions.
""".splitlines()


def kinds_table() -> list[str]:
    """The registered trial kinds: what each runs, its parameters and metrics."""
    from runtime.sweep.kinds import default_kinds

    out = [
        "",
        "## Trial kinds",
        "",
        "| kind | what | parameters (defaults) | metrics |",
        "|---|---|---|---|",
    ]
    for k in default_kinds():
        params = ", ".join(f"`{n}`={v!r}" for n, v in k.params.items())
        if k.open_prefixes:
            params += ", any `" + "`/`".join(p + "<key>" for p in k.open_prefixes) + "`"
        metrics = ", ".join(f"`{n}`" for n in k.metrics)
        needs = f" Needs {', '.join(k.behaviours.values())}." if k.behaviours else ""
        out.append(f"| `{k.name}` | {k.doc}{needs} | {params} | {metrics} |")
    return [*out, ""]


SUMMARIES: dict[str, list[dict]] = {}
SUCCESS = "Complete success (done + held 1 s)"
#: (set-up, thesis, reproduction (experiment, point), improvement experiment or None)
BEYOND = [
    (
        "Simple pass (Tables 6.1/6.2)",
        '"only exceptionally" (§8.1; no count given)',
        ("full_pass", {"set.physics.kicker.controlled": False, "set.noise.enabled": True}),
        "beyond_pass",
    ),
    (
        "Integrated pass, committed until received (Table 6.2's done rule)",
        '"only exceptionally" (§8.1)',
        (
            "integrated_pass_received",
            {"set.physics.kicker.controlled": False, "set.noise.enabled": True},
        ),
        "beyond_integrated",
    ),
    (
        "Integrated pass, Table 6.4's done rule",
        '"only exceptionally" (§8.1)',
        ("integrated_pass", {"set.physics.kicker.controlled": False, "set.noise.enabled": True}),
        None,
    ),
]


def _figure(name: str, label: str, params: dict) -> str:
    for r in SUMMARIES.get(name, []):
        if r.get("label") == label and all(r["params"].get(k) == v for k, v in params.items()):
            iv = Interval(r["estimate"], r["low"], r["high"], r["n"], r["method"])
            return f"{_fmt(iv, r['stat'], 1.0, '')} ([{name}]({name}/report.md))"
    return "not run"


def _shapley(name: str) -> list[str]:
    out = []
    for r in SUMMARIES.get(name, []):
        if "shapley" in r:
            sh = r["shapley"]
            spec = json.loads((HERE / name / "manifest.json").read_text())["spec"]
            label = spec["report"]["ablation"]["labels"].get(r["factor"], r["factor"])
            out.append(
                f"{label} {100 * sh['estimate']:+.1f} [{100 * sh['low']:+.1f},"
                f" {100 * sh['high']:+.1f}]"
            )
    return out


def beyond_table() -> list[str]:
    """Thesis, reproduction, software-only improvement: each with its interval."""
    lines = [
        "## Beyond the thesis: the same hardware, better software",
        "",
        "The reproduction runs the thesis' software on the calibrated field; the",
        "improvement changes only software (behaviours/pass_beyond.rb and",
        "behaviours/integrated_pass_beyond.rb name softPass, receive and",
        "pass_target_direct) and keeps the fixed 2.2 m/s kick, the springs that hold only",
        "below 0.55 m/s and the thesis' sensing noise. Success: both done and the receiver",
        "holds the ball >= 1 s. Reproduce a figure with `relbeh experiment",
        "experiments/NAME.toml --out out/NAME` (NAME as linked), or all with",
        "`docs/results/run_all.sh`.",
        "",
        "| set-up | thesis | reproduction | software-only improvement |",
        "|---|---|---|---|",
    ]
    for setup, thesis, (rep, params), better in BEYOND:
        improved = _figure(better, SUCCESS, {}) if better else "–"
        lines.append(f"| {setup} | {thesis} | {_figure(rep, SUCCESS, params)} | {improved} |")
    lines.append(
        '| FirstHome (Tables 6.5/6.6), clean radio | "good" (§8.1) | '
        + _figure("firsthome", "Round success (both done)", {"set.radio.loss": 0.0})
        + " | – (no ball: nothing for the pass software to change) |"
    )
    lines.append("")
    for name, what in (
        ("bottlenecks", "Shapley values of the four §9.2 bottlenecks (removing each)"),
        ("beyond_ablation", "Shapley values of the pieces of the new software"),
    ):
        values = _shapley(name)
        if values:
            lines.append(
                f"- {what}, percentage points of complete success, paired 95 % intervals"
                f" ([{name}]({name}/report.md)): " + "; ".join(values) + "."
            )
    return [*lines, ""]


def team_table() -> list[str]:
    """The three-robot attack (a role set) against the plain pass on its field."""
    lanes = ((0.95, "the lane to (3, 1.2)"), (-0.3, "the lane to (3, -1.2)"))
    lines = [
        "## Team plays: a role set against the plain pass",
        "",
        "scenarios/attack3.toml: a defender with the ball, two attackers and a red",
        "goalkeeper guarding one pass lane. The attack (behaviours/attack3.rb) commits both",
        "attackers as `receivers[2]` and passes to the open one; the plain pass",
        "(behaviours/pass_beyond.rb, the same pass software) takes the first attacker to",
        "accept. Success: all done and a receiver holds the ball >= 1 s.",
        "",
        "| opponent guards | plain pass | three-robot attack |",
        "|---|---|---|",
    ]
    for y, where in lanes:
        point = {"set.robots.opponent.home.1": y}
        plain, attack = (_figure(n, SUCCESS, point) for n in ("attack3_plain", "attack3"))
        lines.append(f"| {where} | {plain} | {attack} |")
    return [*lines, ""]


def main() -> int:
    lines = [
        "# Chapter 8 in simulation: the thesis' figures and ours",
        "",
        "Every report here was produced from a real run (`docs/results/run_all.sh`); each",
        "directory holds the run's `manifest.json` (spec, versions, git commit, root seed,",
        "finished trial ids) and `results.parquet`, so `relbeh report docs/results/NAME`",
        "rebuilds its report without rerunning anything. Intervals are 95 % (Wilson for",
        "proportions, Student t for means); where the thesis gives its counts or values, its",
        "own interval follows its figure and ✓ / ✗ says whether our estimate lies inside it.",
        "Field parameters were calibrated once: [calibration.md](calibration.md).",
        "",
        "| experiment | measure | point | thesis | simulation |",
        "|---|---|---|---|---|",
    ]
    index = []
    for name in ORDER:
        d = HERE / name
        if not (d / "manifest.json").exists():
            continue
        manifest, table = load_results(d)
        _, _, summary = render(manifest, table)
        spec = manifest["spec"]
        index.append(f"- [{spec['title']}]({name}/report.md)")
        if name.startswith("calibrate"):
            continue
        SUMMARIES[name] = summary
        rows = {(r["label"], r["point"]): r for r in summary if "label" in r}
        want = SHOW.get(name, {})
        for (label, _point), r in rows.items():
            if not r["thesis"] or any(r["params"].get(k, v) != v for k, v in want.items()):
                continue
            point = ", ".join(f"{k}={v}" for k, v in r["params"].items() if k not in want) or "–"
            row_spec = next(x for x in spec["report"]["rows"] if x["label"] == label)
            iv = Interval(r["estimate"], r["low"], r["high"], r["n"], r["method"])
            scale = row_spec.get("scale", 1.0)
            ours = _fmt(iv, r["stat"], scale, row_spec.get("unit", ""))
            ours += {True: " ✓", False: " ✗", None: ""}[r.get("inside_thesis_interval")]
            thesis = r["thesis"]
            ti = r.get("thesis_interval")
            if ti:
                k = 100.0 if r["stat"] == "proportion" else scale
                thesis += f" [{ti['low'] * k:.3g}, {ti['high'] * k:.3g}]"
            lines.append(f"| [{name}]({name}/report.md) | {label} | {point} | {thesis} | {ours} |")
    lines += [
        "",
        *beyond_table(),
        *team_table(),
        *FINDINGS,
        "",
        "## Reports",
        "",
        *index,
        "",
        *USAGE,
    ]
    lines += kinds_table()
    (HERE / "README.md").write_text("\n".join(lines), encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
