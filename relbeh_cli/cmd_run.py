"""``relbeh run SCENARIO``: run one scenario on the simulated field and summarise it.

Prints, per commitment instance, its outcome and each robot's end reason; the time of
every state change per robot; messages sent and lost; the scenario's radio faults
(bursts, partitions, crashes); and the ball's events. Optional
outputs (each written atomically): ``--trace`` (JSON Lines tick records), ``--plot``
(PNG like thesis Figs 8.1-8.3), ``--replay`` (a self-contained HTML page to scrub the
run tick by tick).

Exit codes: 0 the run completed; 1 a behaviour file has errors; 2 bad scenario,
bad options or an I/O problem.
"""

from __future__ import annotations

import contextlib
import os
import sys
from pathlib import Path
from typing import Annotated, Any

import typer

from relbeh_cli.common import (
    EXIT_OK,
    EXIT_PROBLEMS,
    EXIT_USAGE,
    AtomicFile,
    OutputFormat,
    emit_json,
    output_problem,
    printable,
    usage_error,
    write_atomic,
)
from relbeh_cli.files import IMPORTS_ANYWHERE_HELP


class _Compiler:
    """Compiles the behaviour files of a scenario and remembers every file read
    (behaviours and their imports), so that no output may overwrite one of them."""

    def __init__(self, imports_anywhere: bool = False) -> None:
        self.imports_anywhere = imports_anywhere
        self.sources: list[str] = []

    def __call__(self, path: Path) -> tuple[Any, list[Any]]:
        from relbeh_dsl.compiler import compile_file

        result = compile_file(path, imports_anywhere=self.imports_anywhere)
        self.sources += result.sources
        return result.module, list(result.diagnostics)


def prepare(
    scenario_path: str | Path, overrides: tuple[str, ...] = (), imports_anywhere: bool = False
) -> tuple[Any, list[Any], list[Any]]:
    """Load a scenario and compile its behaviour files: ``(scenario, modules, diagnostics)``.

    Raises :class:`runtime.field.scenario.ScenarioError` for a bad scenario. This is the entry
    point for callers that run a scenario many times: prepare once, then call
    :func:`runtime.field.scenario.run_scenario` with ``modules=`` per seed."""
    scenario, modules, diags, _ = _prepare(scenario_path, overrides, imports_anywhere)
    return scenario, modules, diags


def _prepare(
    scenario_path: str | Path, overrides: tuple[str, ...], imports_anywhere: bool
) -> tuple[Any, list[Any], list[Any], list[str]]:
    """:func:`prepare`, and every file it read."""
    from relbeh_dsl.compiler import SourceError, read_source
    from runtime.field.scenario import ScenarioError, load_modules, load_scenario

    try:
        content = read_source(scenario_path)
    except SourceError as exc:
        reason = str(exc).rsplit(": ", 1)[-1]
        raise ScenarioError([("", f"cannot read scenario: {reason}")], str(scenario_path)) from None
    scenario = load_scenario(scenario_path, overrides, content=content)
    compiler = _Compiler(imports_anywhere)
    modules, diags = load_modules(scenario, compiler)
    inputs = [str(scenario_path), *map(str, scenario.behaviour_paths()), *compiler.sources]
    return scenario, modules, diags, inputs


def run_file(
    scenario_path: str | Path,
    seed: int | None = None,
    overrides: tuple[str, ...] = (),
    **kwargs: Any,
) -> Any:
    """Compile and run a scenario file once; returns a :class:`runtime.field.run.RunResult`."""
    from relbeh_dsl.diagnostics import has_errors
    from runtime.field.run import run_scenario
    from runtime.field.scenario import ScenarioError

    scenario, modules, diags = prepare(scenario_path, overrides)
    if has_errors(diags):
        raise ScenarioError(
            [("behaviours", d.message) for d in diags if d.severity.value == "error"]
        )
    return run_scenario(scenario, seed, modules=modules, **kwargs)


class _LazyProgress:
    """A rich progress bar on stderr that appears only once a run has taken
    ``after`` seconds of wall time (short runs finish before it would show)."""

    def __init__(self, total: float, after: float = 1.5) -> None:
        import time

        self.total, self.after = total, after
        self._clock = time.perf_counter
        self._t0 = self._clock()
        self._bar: Any = None
        self._task: Any = None

    def __call__(self, t: float) -> None:
        if self._bar is None:
            if self._clock() - self._t0 < self.after:
                return
            from rich.console import Console
            from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

            self._bar = Progress(
                TextColumn("[bold]simulating"),
                BarColumn(),
                TextColumn("{task.completed:.1f}/{task.total:.1f} s"),
                TimeElapsedColumn(),
                console=Console(stderr=True),
                transient=True,
            )
            self._task = self._bar.add_task("run", total=self.total)
            self._bar.start()
        self._bar.update(self._task, completed=min(t, self.total))

    def stop(self) -> None:
        if self._bar is not None:
            self._bar.stop()


def _progress(enabled: bool, total: float) -> tuple[Any, Any]:
    if not enabled:
        return None, None
    bar = _LazyProgress(total)
    return bar, bar


def _summary_text(res: Any) -> str:
    j = res.to_json()
    out = [
        f"scenario {j['scenario']}  seed {j['seed']}  ran {j['t_end']:.1f} s ({j['ticks']} ticks)"
        + f", stopped by {j['stopped_by']}"
    ]
    if not j["commitments"]:
        out.append("commitments: none ended")
    for c in j["commitments"]:
        out.append(f"commitment {c['commitment']} [{c['instance']}]: {c['outcome']}")
        for rid, r in c["robots"].items():
            out.append(
                f"  {rid:<12} {r['role']:<10} {r['outcome']:<7} {r['reason']:<14}"
                f" {r['started']:.1f}-{r['t']:.1f} s"
            )
    out.append("state changes:")
    for rid, changes in j["changes"].items():
        steps = []
        for t, commitment, state, primitive in changes:
            where = f"{commitment}.{state}" if commitment else "-"
            steps.append(f"{t:.1f} {where}:{primitive or '-'}")
        out.append(f"  {rid:<12} " + ", ".join(steps))
    out.append("radio:")
    for rid, r in sorted(j["radio"].items()):
        out.append(
            f"  {rid:<12} sent {int(r.get('sent', 0)):>4}  lost {int(r.get('lost', 0)):>4}"
            f"  delivered {int(r.get('delivered', 0)):>4}"
        )
    faults = j.get("radio_faults") or []
    if faults:
        out.append("radio faults:")
    for f in faults:
        out.append("  " + _fault_text(f, list(j["changes"])))
    out.append("ball events:" if j["events"] else "ball events: none")
    for e in j["events"]:
        extra = ""
        if e["kind"] == "kicked" and "error" in e:
            extra = f"  error at target {100 * e['error']:+.1f} cm"
        elif e["kind"] == "bumped":
            extra = f"  closing {e['speed']:.2f} m/s" + (" (front)" if e.get("front") else "")
        out.append(
            f"  {e['t']:6.2f} s  {e['kind']:<8} {e['robot'] or '':<12} at ({e['x']:.2f}, {e['y']:.2f}){extra}"
        )
    return "\n".join(out)


def _fault_text(f: dict[str, Any], robots: list[str]) -> str:
    """One radio fault of the scenario, as the summary prints it (``robots``: the run's)."""
    if f["kind"] == "burst":
        return (
            f"burst loss   good {f['mean_good']:g} s / bad {f['mean_bad']:g} s on average,"
            f" {100 * f['loss']:g} % lost while bad"
        )
    if f["kind"] == "partition":
        groups = " | ".join(", ".join(g) for g in f["groups"])
        alone = [r for r in robots if not any(r in g for g in f["groups"])]
        rest = f" | each alone: {', '.join(alone)}" if alone else ""
        return f"partition    {f['from']:.1f}-{f['until']:.1f} s  {groups}{rest}"
    until = "for good" if f["until"] is None else f"until {f['until']:.1f} s"
    return f"{f['kind']:<12} {f['robot']} from {f['at']:.1f} s {until}"


def run(
    scenario: Annotated[
        Path | None, typer.Argument(help="Scenario file (TOML).", show_default=False)
    ] = None,
    seed: Annotated[
        int | None, typer.Option("--seed", min=0, help="Seed (default: the scenario's).")
    ] = None,
    set_: Annotated[
        list[str] | None,
        typer.Option("--set", help="Override a scenario key: KEY=VALUE (repeatable)."),
    ] = None,
    trace: Annotated[
        Path | None, typer.Option("--trace", help="Write the tick records (JSON Lines).")
    ] = None,
    plot: Annotated[
        Path | None, typer.Option("--plot", help="Write a PNG of paths, ball and intercept points.")
    ] = None,
    replay: Annotated[
        Path | None, typer.Option("--replay", help="Write a self-contained HTML replay.")
    ] = None,
    until: Annotated[
        float | None,
        typer.Option(
            "--until", min=0.0, help="Simulated seconds (default: the scenario's duration)."
        ),
    ] = None,
    output_format: Annotated[
        OutputFormat, typer.Option("--output-format", help="text or json.")
    ] = OutputFormat.text,
    from_trace: Annotated[
        Path | None,
        typer.Option(
            "--from-trace",
            help="Replay a counterexample of `relbeh check --save-trace` in the runtime.",
        ),
    ] = None,
    imports_anywhere: Annotated[
        bool, typer.Option("--imports-anywhere", help=IMPORTS_ANYWHERE_HELP)
    ] = False,
) -> None:
    """Run a scenario on the simulated field and print what happened.

    With --from-trace, replay a verifier counterexample in the real runtime instead (a
    scripted world and radio make the trace's rules fire and its messages get lost), and
    compare the runtime's states with the trace's tick by tick: exit 0 when reproduced.
    """
    try:
        if from_trace is not None:
            if scenario is not None:
                code = usage_error("give a SCENARIO or --from-trace, not both", output_format)
            else:
                code = _replay_trace(from_trace, trace, output_format)
        elif scenario is None:
            code = usage_error("missing SCENARIO (a scenario .toml file)", output_format)
        else:
            code = _run(
                scenario,
                seed,
                tuple(set_ or ()),
                trace,
                plot,
                replay,
                until,
                output_format,
                imports_anywhere,
            )
    except BrokenPipeError:  # the reader went away (`| head`): the run itself was fine
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        code = EXIT_OK
    raise typer.Exit(code)


def _replay_trace(path: Path, trace: Path | None, fmt: OutputFormat) -> int:
    from relbeh_cli.replay import ReplayError, render_replay, run_from_trace

    if trace is not None:
        problem = output_problem(trace, [path])
        if problem is not None:
            return usage_error(problem, fmt)
    try:
        result = run_from_trace(path)
    except (ReplayError, OSError) as exc:
        return usage_error(f"cannot replay {path}: {exc}", fmt)
    if trace is not None:
        from runtime.trace import TraceWriter

        try:
            with AtomicFile(trace) as out:
                writer = TraceWriter(out.stream, {"replay_of": str(path)})
                for rec in result.records:
                    writer.write(rec)
        except OSError as exc:
            return usage_error(f"cannot write the trace: {exc.strerror or exc}", fmt)
    if fmt is OutputFormat.json:
        emit_json({"ok": result.reproduced, **result.to_json()})
    else:
        sys.stdout.write(render_replay(result) + "\n")
    return EXIT_OK if result.reproduced else EXIT_PROBLEMS


def _run(
    scenario_path: Path,
    seed: int | None,
    overrides: tuple[str, ...],
    trace: Path | None,
    plot: Path | None,
    replay: Path | None,
    until: float | None,
    fmt: OutputFormat,
    imports_anywhere: bool = False,
) -> int:
    from relbeh_dsl.diagnostics import has_errors, render_all_text, render_json
    from runtime.field.run import run_scenario
    from runtime.field.scenario import ScenarioError, check_until

    outputs = {k: v for k, v in (("--trace", trace), ("--plot", plot), ("--replay", replay)) if v}
    if len({os.path.realpath(v) for v in outputs.values()}) < len(outputs):
        return usage_error(f"{', '.join(outputs)} name the same file", fmt)
    try:
        if until is not None:
            check_until(until)
        sc, modules, diags, inputs = _prepare(scenario_path, overrides, imports_anywhere)
    except ScenarioError as exc:
        if fmt is OutputFormat.json:
            emit_json(
                {
                    "ok": False,
                    "error": {
                        "kind": "scenario",
                        "file": exc.file,
                        "problems": [{"key": k, "message": m} for k, m in exc.problems],
                    },
                }
            )
        else:
            for line in exc.lines():
                sys.stderr.write(f"relbeh: error: {printable(line)}\n")
        return EXIT_USAGE
    except OSError as exc:
        return usage_error(f"cannot read a behaviour file: {exc}", fmt)
    for path in outputs.values():
        problem = output_problem(path, inputs)
        if problem is not None:
            return usage_error(problem, fmt)
    if has_errors(diags):
        if fmt is OutputFormat.json:
            sys.stdout.write(render_json(diags, ok=False) + "\n")
        else:
            sources = {}
            for d in diags:
                with contextlib.suppress(OSError):
                    sources[d.file] = Path(d.file).read_text(encoding="utf-8")
            sys.stderr.write(render_all_text(diags, sources) + "\n")
        return EXIT_PROBLEMS
    from runtime.trace import TraceWriter

    radio_warnings = _radio_outside_proofs(sc)
    if fmt is OutputFormat.text:
        for w in radio_warnings:
            sys.stderr.write(f"relbeh: warning: the radio is outside every proof: {w}\n")
    out = None
    duration = until if until is not None else sc.duration
    progress, report = _progress(sys.stderr.isatty() and fmt is OutputFormat.text, duration)
    try:
        writer = None
        if trace is not None:
            out = AtomicFile(trace)
            meta = {
                "scenario": sc.name,
                "seed": sc.seed if seed is None else seed,
                "overrides": list(overrides),
            }
            writer = TraceWriter(out.stream, meta)
        res = run_scenario(
            sc,
            seed,
            modules=modules,
            until=until,
            trace=writer,
            record=plot is not None or replay is not None,
            progress=report,
        )
        if out is not None:
            out.commit()
            out = None
    except OSError as exc:
        return usage_error(f"cannot write the trace: {exc.strerror or exc}", fmt)
    except (ScenarioError, ValueError) as exc:  # e.g. a primitive the field lacks
        lines = exc.lines() if isinstance(exc, ScenarioError) else [str(exc)]
        return usage_error("; ".join(lines), fmt)
    finally:  # an error, SIGINT or SIGTERM: no temporary trace is left behind
        if out is not None:
            out.abort()
        if progress is not None:
            progress.stop()
    written: dict[str, str] = {}
    try:
        if plot is not None:
            from relbeh_cli.render.plot import plot_png

            write_atomic(plot, plot_png(res))
            written["plot"] = str(plot)
        if replay is not None:
            from relbeh_cli.render.html import replay_html

            write_atomic(replay, replay_html(res))
            written["replay"] = str(replay)
    except OSError as exc:
        return usage_error(f"cannot write an output file: {exc.strerror or exc}", fmt)
    if trace is not None:
        written["trace"] = str(trace)
    if fmt is OutputFormat.json:
        emit_json({"ok": True, **res.to_json(), "files": written, "radio_warnings": radio_warnings})
    else:
        sys.stdout.write(printable(_summary_text(res)) + "\n")
        for kind, path in written.items():
            sys.stdout.write(printable(f"wrote {kind}: {path}") + "\n")
    return EXIT_OK


def _radio_outside_proofs(sc: Any) -> list[str]:
    """Where the scenario's radio leaves every proof `relbeh check` can give
    (:func:`relbeh_dsl.verify.radio.outside`)."""
    from relbeh_dsl.verify.radio import outside

    r = sc.radio
    why = outside(r.latency[1], r.reorder, r.reorder_delay[1], 1.0 / sc.decision_rate)
    return [why] if why else []


def register(app: typer.Typer) -> None:
    app.command("run")(run)
