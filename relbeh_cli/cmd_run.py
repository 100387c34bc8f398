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
from typing import TYPE_CHECKING, Any, NamedTuple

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
from relbeh_cli.plain import PlainSpec, plain_float, plain_int, plain_path

if TYPE_CHECKING:
    import typer

#: The command line of :func:`register`'s ``run`` as the typer-free path takes it (a
#: plain ``relbeh run SCENARIO ...`` never imports typer: its start-up is the cost of
#: a short run, see bench/sim.py).
PLAIN = PlainSpec(
    arguments="scenario",
    single=plain_path,
    flags={"--imports-anywhere": "imports_anywhere"},
    choices={"--output-format": ("output_format", OutputFormat)},
    values={
        "--seed": ("seed", plain_int),
        "--trace": ("trace", plain_path),
        "--plot": ("plot", plain_path),
        "--replay": ("replay", plain_path),
        "--timeline": ("timeline", plain_path),
        "--mcap": ("mcap", plain_path),
        "--until": ("until", plain_float),
    },
    lists={"--set": "set_"},
)


class _Compiler:
    """Compiles the behaviour files of a scenario and remembers every file read
    (behaviours and their imports), so that no output may overwrite one of them.

    The modules are the compiler's checked plain IR (:mod:`relbeh_dsl.ir_plain`): the
    runtime reads the IR by attribute, so a run never builds the pydantic models
    (importing them alone is about 12x ``python -c pass``, issue 17)."""

    def __init__(self, imports_anywhere: bool = False) -> None:
        self.imports_anywhere = imports_anywhere
        self.sources: list[str] = []

    def __call__(self, path: Path) -> tuple[Any, list[Any]]:
        from relbeh_dsl.compiler import compile_file

        result = compile_file(
            path, imports_anywhere=self.imports_anywhere, pause_gc=True, to_ir=False
        )
        self.sources += result.sources
        return result.checked, list(result.diagnostics)


def prepare(
    scenario_path: str | Path, overrides: tuple[str, ...] = (), imports_anywhere: bool = False
) -> tuple[Any, list[Any], list[Any]]:
    """Load a scenario and compile its behaviour files: ``(scenario, modules, diagnostics)``.

    Raises :class:`runtime.scenario.ScenarioError` for a bad scenario, or one whose
    world lacks what the behaviour needs. This is the entry point for callers that run
    a scenario many times: prepare once, then call the world's ``run`` with
    ``modules=`` per seed (:func:`prepare_any` also returns the world kind)."""
    _kind, scenario, modules, diags = prepare_any(
        scenario_path, overrides, imports_anywhere=imports_anywhere
    )
    return scenario, modules, diags


def prepare_any(
    scenario_path: str | Path,
    overrides: tuple[str, ...] = (),
    registry: Any = None,
    imports_anywhere: bool = False,
) -> tuple[Any, Any, list[Any], list[Any]]:
    """``(world kind, scenario, modules, diagnostics)`` of a scenario of any world: the
    top-level ``world`` key names it (absent: the field), looked up in ``registry``
    (default: :func:`runtime.field.kind.standard_registry`)."""
    kind, scenario, modules, diags, _ = _prepare(
        scenario_path, overrides, imports_anywhere, registry
    )
    return kind, scenario, modules, diags


def _prepare(
    scenario_path: str | Path,
    overrides: tuple[str, ...],
    imports_anywhere: bool,
    registry: Any = None,
) -> tuple[Any, Any, list[Any], list[Any], list[str]]:
    """:func:`prepare_any`, and every file it read."""
    from relbeh_dsl.compiler import SourceError, read_source
    from relbeh_dsl.diagnostics import has_errors
    from runtime.plugins import check_world
    from runtime.scenario import ScenarioError, load_modules, read_toml

    try:
        content = read_source(scenario_path)
    except SourceError as exc:
        reason = str(exc).rsplit(": ", 1)[-1]
        raise ScenarioError([("", f"cannot read scenario: {reason}")], str(scenario_path)) from None
    path = Path(scenario_path)
    data = read_toml(path, content)
    name = data.get("world", "field")
    if not isinstance(name, str):
        raise ScenarioError([("world", 'must be the name of a world, e.g. "scripted"')], str(path))
    if registry is None:
        from runtime.field.kind import standard_registry

        registry = standard_registry()
    try:
        kind = registry.world(name)
    except KeyError as exc:
        raise ScenarioError([("world", exc.args[0])], str(path)) from None
    if name == "field":
        data = {k: v for k, v in data.items() if k != "world"}
    scenario = kind.load(data, overrides, base_dir=path.parent, file=str(path))
    compiler = _Compiler(imports_anywhere)
    modules, diags = load_modules(scenario, compiler)
    if not has_errors(diags):
        problems = check_world(kind, scenario, modules, registry)
        if problems:
            raise ScenarioError(problems, str(path))
    inputs = [str(scenario_path), *map(str, scenario.behaviour_paths()), *compiler.sources]
    return kind, scenario, modules, diags, inputs


def run_file(
    scenario_path: str | Path,
    seed: int | None = None,
    overrides: tuple[str, ...] = (),
    **kwargs: Any,
) -> Any:
    """Compile and run a scenario file of any world once; returns a
    :class:`runtime.running.RunResult`."""
    from relbeh_dsl.diagnostics import has_errors
    from runtime.field.kind import standard_registry
    from runtime.scenario import ScenarioError

    registry = standard_registry()
    kind, scenario, modules, diags = prepare_any(scenario_path, overrides, registry)
    if has_errors(diags):
        raise ScenarioError(
            [("behaviours", d.message) for d in diags if d.severity.value == "error"]
        )
    return kind.run(scenario, seed, modules=modules, registry=registry, **kwargs)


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
    if j.get("world", "field") != "field":
        return "\n".join(out)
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
    scenario: Path | None = None,
    seed: int | None = None,
    set_: list[str] | None = None,
    trace: Path | None = None,
    plot: Path | None = None,
    replay: Path | None = None,
    mcap: Path | None = None,
    live: bool = False,
    port: int = 8765,
    live_host: str = "127.0.0.1",
    timeline: Path | None = None,
    until: float | None = None,
    output_format: OutputFormat = OutputFormat.text,
    from_trace: Path | None = None,
    imports_anywhere: bool = False,
) -> int:
    """Run a scenario (on the simulated field, or a scripted or plug-in world) and print
    what happened; the exit status.

    With ``from_trace``, replay a verifier counterexample in the real runtime instead (a
    scripted world and radio make the trace's rules fire and its messages get lost), and
    compare the runtime's states with the trace's tick by tick: 0 when reproduced.
    """
    # One run does no linear algebra: numpy's OpenBLAS need not start its worker
    # threads, whose start-up costs about 2x ``python -c pass`` of CPU (issue 17).
    # Set before numpy is first imported; a value the user chose is kept.
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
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
                timeline,
                _Extra(mcap, (live_host, port) if live else None),
            )
    except BrokenPipeError:  # the reader went away (`| head`): the run itself was fine
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        code = EXIT_OK
    return code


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


class _Extra(NamedTuple):
    """``--mcap`` and ``--live`` (host, port) of a run (None: not asked for)."""

    mcap: Path | None = None
    live: tuple[str, int] | None = None


def _run(*args: Any) -> int:
    """:func:`_run_in` with an exit stack for the live view's server."""
    with contextlib.ExitStack() as stack:
        return _run_in(*args, stack=stack)


def _run_in(
    scenario_path: Path,
    seed: int | None,
    overrides: tuple[str, ...],
    trace: Path | None,
    plot: Path | None,
    replay: Path | None,
    until: float | None,
    fmt: OutputFormat,
    imports_anywhere: bool = False,
    timeline: Path | None = None,
    extra: _Extra = _Extra(),
    *,
    stack: contextlib.ExitStack,
) -> int:
    from relbeh_dsl.diagnostics import has_errors, render_all_text, render_json
    from runtime.field.kind import standard_registry
    from runtime.field.load import check_until
    from runtime.scenario import ScenarioError

    registry = standard_registry()
    named = (
        ("--trace", trace),
        ("--plot", plot),
        ("--replay", replay),
        ("--timeline", timeline),
        ("--mcap", extra.mcap),
    )
    outputs = {k: v for k, v in named if v}
    if len({os.path.realpath(v) for v in outputs.values()}) < len(outputs):
        return usage_error(f"{', '.join(outputs)} name the same file", fmt)
    try:
        if until is not None:
            check_until(until)
        kind, sc, modules, diags, inputs = _prepare(
            scenario_path, overrides, imports_anywhere, registry
        )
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
    if extra.live is not None and kind.name != "field":
        return usage_error(f"--live draws the field; this scenario's world is {kind.name!r}", fmt)
    from runtime.trace import TraceWriter

    radio_warnings = _radio_outside_proofs(sc)
    if fmt is OutputFormat.text:
        for w in radio_warnings:
            sys.stderr.write(f"relbeh: warning: the radio is outside every proof: {w}\n")
    out = log = session = None
    duration = until if until is not None else sc.duration
    show_progress = sys.stderr.isatty() and fmt is OutputFormat.text and extra.live is None
    progress, report = _progress(show_progress, duration)
    meta = {
        "scenario": sc.name,
        "seed": sc.seed if seed is None else seed,
        "overrides": list(overrides),
        "world": kind.name,
    }
    try:
        writer = None
        if trace is not None:
            out = AtomicFile(trace)
            writer = TraceWriter(out.stream, meta)
        if extra.mcap is not None:
            log = _open_mcap(extra.mcap, meta, sc, kind.name == "field")
        if extra.live is not None:
            session = _open_live(extra.live, sc, seed, stack)
        observer = _all([o.observe for o in (log, session) if o is not None])
        res = kind.run(
            sc,
            seed,
            modules=modules,
            registry=registry,
            until=until,
            trace=writer,
            record=(plot is not None or replay is not None) and kind.name == "field",
            progress=report,
            **({} if observer is None else {"observer": observer}),
        )
        for done in (out, log):
            if done is not None:
                done.commit()
        out = log = None
    except OSError as exc:
        what = "the trace" if extra.mcap is None else "the trace or the MCAP log"
        return usage_error(f"cannot write {what}: {exc.strerror or exc}", fmt)
    except (ScenarioError, ValueError) as exc:  # e.g. a primitive the field lacks
        lines = exc.lines() if isinstance(exc, ScenarioError) else [str(exc)]
        return usage_error("; ".join(lines), fmt)
    finally:  # an error, SIGINT or SIGTERM: no temporary output is left behind
        for left in (out, log):
            if left is not None:
                left.abort()
        if progress is not None:
            progress.stop()
    written: dict[str, str] = {}
    on_field = kind.name == "field"
    try:
        if plot is not None:
            if on_field:
                from relbeh_cli.render.plot import plot_png

                write_atomic(plot, plot_png(res))
            else:  # no field to draw: one lane per robot, states and primitives over time
                from relbeh_cli.render.timeline import timeline_png

                write_atomic(plot, timeline_png(res))
            written["plot"] = str(plot)
        if timeline is not None:
            from relbeh_cli.render.timeline import timeline_png

            write_atomic(timeline, timeline_png(res))
            written["timeline"] = str(timeline)
        if replay is not None:
            if on_field:
                from relbeh_cli.render.html import replay_html

                write_atomic(replay, replay_html(res))
            else:
                from relbeh_cli.render.timeline import timeline_html

                write_atomic(replay, timeline_html(res))
            written["replay"] = str(replay)
    except OSError as exc:
        return usage_error(f"cannot write an output file: {exc.strerror or exc}", fmt)
    if trace is not None:
        written["trace"] = str(trace)
    if extra.mcap is not None:
        written["mcap"] = str(extra.mcap)
    summary = _summary_text(res)
    if fmt is OutputFormat.json:
        emit_json({"ok": True, **res.to_json(), "files": written, "radio_warnings": radio_warnings})
    else:
        sys.stdout.write(printable(summary) + "\n")
        for what, name in written.items():
            sys.stdout.write(printable(f"wrote {what}: {name}") + "\n")
    if session is not None:
        from relbeh_cli.live.run import linger

        session.finish(summary)
        linger()
    return EXIT_OK


def _radio_outside_proofs(sc: Any) -> list[str]:
    """Where the scenario's radio leaves every proof `relbeh check` can give
    (:func:`relbeh_dsl.proof_radio.outside`)."""
    from relbeh_dsl.proof_radio import outside

    r = sc.radio
    why = outside(r.latency[1], r.reorder, r.reorder_delay[1], 1.0 / sc.decision_rate)
    return [why] if why else []


def _all(observers: list[Any]) -> Any:
    """One observer calling each of ``observers`` (None when there are none)."""
    if not observers:
        return None
    if len(observers) == 1:
        return observers[0]

    def observe(record: Any, sim: Any, world: Any) -> None:
        for o in observers:
            o(record, sim, world)

    return observe


def _open_mcap(path: Path, meta: dict[str, Any], scenario: Any, on_field: bool) -> Any:
    """An MCAP log of a run of ``scenario``: robots in the scenario's order; on the field
    with its blackboards and scene (the drawing meta comes from a world of the scenario,
    built without running it)."""
    from relbeh_cli.mcaplog.writer import McapLog

    if not on_field:
        return McapLog.open(path, meta, [r.id for r in scenario.robots])
    from relbeh_cli.render.html import field_meta
    from runtime.field.run import build_world

    world = build_world(scenario, 0)
    return McapLog.open(path, meta, list(world.robot_ids), field_meta(world))


def _open_live(where: tuple[str, int], sc: Any, seed: int | None, stack: Any) -> Any:
    """Start the live view's server (closed with ``stack``); its session."""
    from relbeh_cli.live.run import open_live

    return open_live(where, sc, sc.seed if seed is None else seed, stack)


def register(app: typer.Typer) -> None:
    import typer

    @app.command("run")
    def run_command(
        scenario: Path | None = typer.Argument(
            None, help="Scenario file (TOML).", show_default=False
        ),
        seed: int | None = typer.Option(
            None, "--seed", min=0, help="Seed (default: the scenario's)."
        ),
        set_: list[str] | None = typer.Option(
            None, "--set", help="Override a scenario key: KEY=VALUE (repeatable)."
        ),
        trace: Path | None = typer.Option(
            None, "--trace", help="Write the tick records (JSON Lines)."
        ),
        plot: Path | None = typer.Option(
            None, "--plot", help="Write a PNG of paths, ball and intercept points."
        ),
        replay: Path | None = typer.Option(
            None, "--replay", help="Write a self-contained HTML replay."
        ),
        mcap: Path | None = typer.Option(
            None, "--mcap", help="Write an MCAP log (states, radio, blackboards, scene)."
        ),
        live: bool = typer.Option(
            False, "--live", help="Watch the run in a browser: pause, step, speed, breakpoints."
        ),
        port: int = typer.Option(
            8765, "--port", min=0, max=65535, help="--live: the port (0: any free one)."
        ),
        live_host: str = typer.Option(
            "127.0.0.1", "--live-host", help="--live: the address to listen on."
        ),
        timeline: Path | None = typer.Option(
            None,
            "--timeline",
            help="Write a PNG state timeline (one lane per robot: states and primitives).",
        ),
        until: float | None = typer.Option(
            None, "--until", min=0.0, help="Simulated seconds (default: the scenario's duration)."
        ),
        output_format: OutputFormat = typer.Option(
            OutputFormat.text, "--output-format", help="text or json."
        ),
        from_trace: Path | None = typer.Option(
            None,
            "--from-trace",
            help="Replay a counterexample of `relbeh check --save-trace` in the runtime.",
        ),
        imports_anywhere: bool = typer.Option(
            False, "--imports-anywhere", help=IMPORTS_ANYWHERE_HELP
        ),
    ) -> None:
        """Run a scenario (on the simulated field, or a scripted or plug-in world) and
        print what happened.

        With --from-trace, replay a verifier counterexample in the real runtime instead (a
        scripted world and radio make the trace's rules fire and its messages get lost), and
        compare the runtime's states with the trace's tick by tick: exit 0 when reproduced.
        """
        raise typer.Exit(
            run(
                scenario,
                seed,
                set_,
                trace,
                plot,
                replay,
                mcap,
                live,
                port,
                live_host,
                timeline,
                until,
                output_format,
                from_trace,
                imports_anywhere,
            )
        )
