"""Write docs/results/README.md: every Chapter 8 figure next to ours, one table.

    python docs/results/make_index.py

Reads the stored results of each experiment directory here (nothing reruns) through
the same code as ``relbeh report`` and lists every report row that has a thesis figure.
"""

from __future__ import annotations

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
    "calibrate_aimandpass",
    "calibrate_ball_noise",
]
#: per experiment, the points shown in the index (the rest are in its report)
SHOW = {"comm_sweep": {"contact.repeat": 0.4, "contact.timeout": 1.5, "repeat.max": 5}}


FINDINGS = """## Beyond the thesis

- **The integrated pass's done rule.** Table 6.4 ends the integrated pass (done) as
  soon as the receiver's behaviour is intercept, that is right after the kick; the
  receiver's individual policy then takes over and rarely goes for the ball, so the
  integrated pass almost never ends with the ball received, even with the kicker's speed
  controlled and no sensing noise ([integrated_pass](integrated_pass/report.md)).
  Giving it the simple pass's done rule (Table 6.2: the receiver's intercept succeeded;
  `behaviours/integrated_pass_received.rb`, proved by `relbeh check` like the original)
  makes that set-up succeed almost always
  ([integrated_pass_received](integrated_pass_received/report.md)); with the thesis'
  sensing noise the pass still fails nearly always, the bottleneck §9.2 names.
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
`[params]` (field kinds take any scenario key as `"set.<key>" = value`), what varies
(`[vary] mode = "grid"` with lists, or `mode = "random"` with `samples` and
`{uniform = [a, b]}`, `{loguniform = [a, b]}`, `{randint = [a, b]}`, `{choice = [...]}`),
`trials` per point, the root `seed` (trial seeds: `SeedSequence(seed).spawn` per point
and per trial, recorded in the results), and the `[report]`: `[[report.rows]]` (metric,
`proportion` or `mean`, optional `where` filter, the thesis' figure) and
`[[report.plots]]` (`bar`, `line`, `hist`, `tradeoff`; `fixed` selects points).
Results: `DIR/manifest.json`, `DIR/parts/*.parquet` (streamed), `DIR/results.parquet`
and `results.csv` (sorted by point and replicate; identical whatever the executor and
after `--resume`); a trial that raises is an error row with its seed. Exit status: 0
clean, 1 some trials raised, 2 bad file or options.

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
        rows = {(r["label"], r["point"]): r for r in summary}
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
    lines += ["", *FINDINGS, "", "## Reports", "", *index, "", *USAGE, *kinds_table()]
    (HERE / "README.md").write_text("\n".join(lines), encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
