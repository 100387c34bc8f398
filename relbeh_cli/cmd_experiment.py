"""``relbeh experiment FILE``: run a Monte Carlo experiment (trials x parameter points).

Results stream to ``--out`` (Parquet parts + manifest; ``results.parquet``/``.csv`` and
``report.md`` with PNG plots at the end). ``--resume`` continues a killed run and ends
with exactly the results of an uninterrupted one. Executors: a process pool over
every core (default), ``--serial``, or Dask (``--dask local`` / ``--dask tcp://HOST:PORT``).

Exit codes: 0 every trial ran clean; 1 some trials raised (recorded as error rows,
with their seeds) or the result is not complete; 2 bad experiment file, bad options,
an --out in use by another run, changed inputs on --resume, or an I/O problem.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated, Any

import typer

from relbeh_cli.common import (
    EXIT_OK,
    EXIT_PROBLEMS,
    EXIT_USAGE,
    OutputFormat,
    emit_json,
    usage_error,
)


def _progress_bar(enabled: bool) -> tuple[Any, Any]:
    """A rich progress bar with ETA on stderr, as ``(context, callback)``."""
    if not enabled:
        return None, None
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    progress = Progress(
        TextColumn("[bold]trials"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("elapsed"),
        TimeElapsedColumn(),
        TextColumn("ETA"),
        TimeRemainingColumn(),
        console=Console(stderr=True),
        transient=False,
    )
    state: dict[str, Any] = {"task": None}

    def update(done: int, total: int) -> None:
        if state["task"] is None:
            progress.start()
            state["task"] = progress.add_task("trials", total=total)
        progress.update(state["task"], completed=done, total=total)

    return progress, update


def experiment(
    file: Annotated[Path, typer.Argument(help="Experiment file (TOML).", show_default=False)],
    trials: Annotated[
        int | None, typer.Option("--trials", "-n", min=1, help="Trials per parameter point.")
    ] = None,
    workers: Annotated[
        int | None,
        typer.Option("--workers", "-j", min=1, help="Worker processes (default: every core)."),
    ] = None,
    out: Annotated[
        Path | None, typer.Option("--out", "-o", help="Results directory (default: out/<name>).")
    ] = None,
    resume: Annotated[
        bool, typer.Option("--resume", help="Skip the trials already in --out.")
    ] = False,
    dask: Annotated[
        str | None,
        typer.Option("--dask", help="Run on Dask: 'local' (LocalCluster) or tcp://HOST:PORT."),
    ] = None,
    serial: Annotated[bool, typer.Option("--serial", help="Run in this process, no pool.")] = False,
    report: Annotated[
        bool, typer.Option("--report/--no-report", help="Write report.md and plots at the end.")
    ] = True,
    progress: Annotated[
        bool, typer.Option("--progress/--no-progress", help="Progress bar with ETA on stderr.")
    ] = True,
    flush_every: Annotated[
        int,
        typer.Option("--flush-every", min=1, help="Write a Parquet part every N finished trials."),
    ] = 2000,
    output_format: Annotated[
        OutputFormat, typer.Option("--output-format", help="text or json.")
    ] = OutputFormat.text,
) -> None:
    """Run an experiment: every trial of every parameter point, streamed to disk."""
    fmt = output_format
    if dask is not None and serial:
        raise typer.Exit(usage_error("--serial and --dask exclude each other", fmt))
    if dask is not None and dask != "local" and "://" not in dask:
        raise typer.Exit(
            usage_error(
                f"--dask takes 'local' or a scheduler address like tcp://HOST:PORT, not {dask!r}",
                fmt,
            )
        )
    from runtime.sweep.executors import ExecutorError
    from runtime.sweep.kinds import default_kinds
    from runtime.sweep.runner import check_against_kind, run_experiment
    from runtime.sweep.spec import SpecError, load_spec
    from runtime.sweep.store import StoreError

    kinds = default_kinds()
    try:
        spec = load_spec(file).with_trials(trials)
        check_against_kind(spec, kinds)
        inputs: dict[str, Path] = {}
        modules = compile_behaviours(spec, file, kinds, inputs)
    except SpecError as exc:
        exc.path = str(file)
        raise typer.Exit(_spec_error(exc, fmt)) from None
    except OSError as exc:
        raise typer.Exit(usage_error(f"cannot read {file}: {exc.strerror or exc}", fmt)) from None
    target = out if out is not None else Path("out") / spec.name
    bar, update = _progress_bar(progress)
    try:
        outcome = run_experiment(
            spec,
            target,
            executor="dask" if dask else ("serial" if serial else "pool"),
            workers=workers,
            dask=dask,
            resume=resume,
            progress=update,
            flush_rows=flush_every,
            modules=modules,
            kinds=kinds,
            base_dir=file.resolve().parent,
            input_files=inputs,
        )
    except SpecError as exc:
        exc.path = str(file)
        raise typer.Exit(_spec_error(exc, fmt)) from None
    except (StoreError, ExecutorError) as exc:
        raise typer.Exit(usage_error(str(exc), fmt)) from None
    except OSError as exc:
        raise typer.Exit(usage_error(f"I/O error: {exc}", fmt)) from None
    finally:
        if bar is not None:
            bar.stop()
    payload: dict[str, Any] = {
        "ok": outcome.errors == 0 and outcome.complete,
        "experiment": spec.name,
        **outcome.as_dict(),
    }
    table_lines: list[str] = []
    if report:
        from runtime.sweep.report import build_report

        built = build_report(target)
        table_lines = [ln for ln in built.markdown.splitlines() if ln.startswith("|")]
        payload["report"] = str(target / "report.md")
        payload["files"] = [str(p) for p in built.files]
        payload["summary"] = built.summary
    if fmt is OutputFormat.json:
        emit_json(payload)
    else:
        sys.stdout.write(
            f"{spec.name}: {outcome.planned} trials planned, {outcome.skipped} already done, "
            f"{outcome.ran} run on {outcome.executor} x{outcome.workers} in "
            f"{outcome.elapsed_s:.1f} s; {outcome.errors} error rows\n"
            f"results: {target / 'results.parquet'} (+ .csv, manifest.json)\n"
        )
        if report:
            sys.stdout.write(f"report:  {target / 'report.md'}\n")
            if 0 < len(table_lines) <= 40:  # the thesis-vs-simulation table, when it is short
                sys.stdout.write("\n" + "\n".join(table_lines) + "\n")
        for note in outcome.dropped:
            sys.stderr.write(
                f"relbeh: warning: dropped a results part, its trials ran again: {note}\n"
            )
        if outcome.errors:
            sys.stderr.write(
                f"relbeh: {outcome.errors} trial(s) raised; see the error rows (with seeds) "
                f"in {target / 'results.csv'}\n"
            )
        if not outcome.complete:
            sys.stderr.write(
                f"relbeh: error: the result is partial: {outcome.recorded} of "
                f"{outcome.planned} trials recorded; run again with --resume\n"
            )
    clean = outcome.errors == 0 and outcome.complete
    raise typer.Exit(EXIT_OK if clean else EXIT_PROBLEMS)


def compile_behaviours(
    spec: Any, experiment_file: Path, kinds: Any = None, sources: dict[str, Path] | None = None
) -> dict[str, Any]:
    """Compile the ``.rb`` files an experiment's trial kind needs: ``alias -> ir.Module``.

    Paths in the experiment's ``behaviours`` table are relative to the experiment file;
    a kind's defaults are relative to the repository (or the current directory).
    Raises :class:`runtime.sweep.spec.SpecError` naming ``behaviours.<alias>`` with the
    rendered compiler diagnostics. ``sources``, if given, receives every file compiled
    (each behaviour and its imports) for the resume check.
    """
    from relbeh_dsl.compiler import SourceError, compile_file
    from relbeh_dsl.diagnostics import render_all_text
    from runtime.sweep.kinds import data_root, default_kinds
    from runtime.sweep.spec import SpecError

    kind = (kinds if kinds is not None else default_kinds()).get(spec.kind)
    repo = data_root()
    modules: dict[str, Any] = {}
    problems: list[str] = []
    for alias, default in kind.behaviours.items():
        if alias in spec.behaviours:
            path = (experiment_file.parent / spec.behaviours[alias]).resolve()
        else:
            path = repo / default if (repo / default).exists() else Path(default)
        try:
            result = compile_file(path, pause_gc=True)
        except SourceError as exc:
            problems.append(f"behaviours.{alias}: cannot read {path}: {exc}")
            continue
        if not result.ok:
            text = render_all_text(result.errors, result.sources)
            problems.append(f"behaviours.{alias}: {path} does not compile:\n{text}")
            continue
        modules[alias] = result.module
        if sources is not None:
            for name in sorted(result.sources):
                if Path(name).is_file():
                    sources[f"behaviours.{alias}:{name}"] = Path(name)
    if problems:
        raise SpecError(str(experiment_file), problems)
    return modules


def _spec_error(exc: Any, fmt: OutputFormat) -> int:
    if fmt is OutputFormat.json:
        emit_json(
            {
                "ok": False,
                "error": {"kind": "experiment", "file": exc.path, "messages": exc.messages},
            }
        )
    else:
        for msg in exc.messages:
            sys.stderr.write(f"{exc.path}: error: {msg}\n")
    return EXIT_USAGE


def register(app: typer.Typer) -> None:
    app.command("experiment")(experiment)
