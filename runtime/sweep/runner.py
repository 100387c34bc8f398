"""Running an experiment: plan the trials, skip finished ones, execute, stream, finish.

:func:`run_experiment` is the one entry point (the CLI's ``relbeh experiment`` is a thin
shell over it). The plan is every ``(point, replicate)`` in order, each with its seed
from :mod:`runtime.sweep.seeding`; trials already in the store (``resume``) are
skipped; the rest are cut into batches sized so that every worker gets many of them
(load balance) while each task still carries many trials (overhead).
"""

from __future__ import annotations

import hashlib
import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from runtime.finite import number_problems
from runtime.sweep.executors import Executor, Task, make_executor
from runtime.sweep.kinds import KindRegistry, TrialKind, data_root, default_kinds
from runtime.sweep.spec import ExperimentSpec, SpecError
from runtime.sweep.store import ResultStore
from runtime.sweep.worker import Item

ProgressFn = Callable[[int, int], None]  # (done this run, total this run)


@dataclass
class RunOutcome:
    """What a run did; ``table`` is the complete result table (pyarrow)."""

    out: Path
    executor: str
    workers: int
    planned: int  # trials in the whole experiment
    skipped: int  # already finished (resume)
    ran: int  # run now
    errors: int  # error rows in the whole result table
    elapsed_s: float
    table: Any = field(repr=False, default=None)
    #: trials in the result table (== planned when the run is complete)
    recorded: int = 0
    #: parts dropped on resume (missing, unreadable, other columns), with why
    dropped: list[str] = field(default_factory=list)
    #: trials the manifest counted that no part held, run again
    recovered: int = 0

    @property
    def complete(self) -> bool:
        """Every planned trial has its row (a partial result is never a clean run)."""
        return self.recorded == self.planned

    def as_dict(self) -> dict[str, Any]:
        return {
            "out": str(self.out),
            "executor": self.executor,
            "workers": self.workers,
            "planned": self.planned,
            "skipped": self.skipped,
            "ran": self.ran,
            "recorded": self.recorded,
            "complete": self.complete,
            "errors": self.errors,
            "dropped_parts": self.dropped,
            "recovered": self.recovered,
            "elapsed_s": round(self.elapsed_s, 3),
        }


def check_against_kind(spec: ExperimentSpec, kinds: KindRegistry | None = None) -> TrialKind:
    """Check that the kind exists in ``kinds`` (default: the built-in kinds) and accepts
    every parameter the spec sets."""
    try:
        kind = (kinds if kinds is not None else default_kinds()).get(spec.kind)
    except KeyError as exc:
        raise SpecError("<experiment>", [f"kind: {exc.args[0]}"]) from None
    problems = [
        f"{where}.{name}: trial kind {kind.name!r} takes no parameter {name!r}"
        for where, names in (("params", spec.params), ("vary.params", spec.vary.params))
        for name in names
        if not kind.accepts(name)
    ]
    problems += [
        f"behaviours.{alias}: trial kind {kind.name!r} takes no behaviour {alias!r}"
        for alias in spec.behaviours
        if alias not in kind.behaviours
    ]
    metrics = set(kind.metrics)
    for i, row in enumerate(spec.report.rows):
        for key in ("metric", "where"):
            value = getattr(row, key)
            if value is not None and value not in metrics:
                problems.append(f"report.rows.{i}.{key}: no metric {value!r} in {kind.name!r}")
    for i, plot in enumerate(spec.report.plots):
        for key in ("metric", "where", "x_metric"):
            value = getattr(plot, key)
            if value is not None and value not in metrics:
                problems.append(f"report.plots.{i}.{key}: no metric {value!r} in {kind.name!r}")
        for name in plot.fixed:
            if name not in spec.vary.params:
                problems.append(f"report.plots.{i}.fixed.{name}: not a varied parameter")
        for key in ("x", "group"):
            value = getattr(plot, key)
            if value is not None and value not in spec.vary.params:
                problems.append(f"report.plots.{i}.{key}: {value!r} is not a varied parameter")
    if problems:
        raise SpecError("<experiment>", problems)
    return kind


def ship_modules(kind: TrialKind, modules: Mapping[str, Any]) -> dict[str, tuple[str, str]]:
    """The compiled behaviours a kind needs, as ``alias -> (sha256, IR JSON)``."""
    missing = [a for a in kind.behaviours if a not in modules]
    if missing:
        raise SpecError(
            "<experiment>",
            [
                f"behaviours.{a}: trial kind {kind.name!r} needs a compiled behaviour"
                for a in missing
            ],
        )
    bad = [
        f"behaviours.{alias}: {msg}"
        for alias in kind.behaviours
        for msg in number_problems(modules[alias])[:5]
    ]
    if bad:
        raise SpecError("<experiment>", bad)
    out = {}
    for alias in kind.behaviours:
        text = modules[alias].model_dump_json()
        out[alias] = (hashlib.sha256(text.encode()).hexdigest(), text)
    return out


def _type_name(v: Any) -> str:
    if isinstance(v, bool):
        return "true/false"
    return "a number" if isinstance(v, int | float) else "a string"


def resolve_files(
    kind: TrialKind, points: list[dict[str, Any]], base_dir: Path | None
) -> list[dict[str, Any]]:
    """The points as the trials get them: every file parameter of the kind an absolute
    path (set by the experiment: relative to ``base_dir``, the experiment file's folder;
    defaulted: the kind's shipped file)."""
    if not kind.files:
        return points
    base = base_dir if base_dir is not None else Path.cwd()
    out = []
    for point in points:
        point = dict(point)
        for name in kind.files:
            if name in point:
                path = Path(str(point[name])).expanduser()
                point[name] = str(path if path.is_absolute() else (base / path).resolve())
            elif name in kind.params:
                point[name] = str(data_root() / str(kind.params[name]))
        out.append(point)
    return out


def check_points(kind: TrialKind, points: list[dict[str, Any]], limit: int = 20) -> None:
    """Check every point before the first trial: parameter types against the kind's
    defaults, input files present, and the kind's own check (a scenario that does not
    load, a probability above 1). Raises :class:`SpecError` with the first ``limit``
    problems, each naming its point."""
    problems: list[str] = []
    check = kind.checker()
    seen: set[str] = set()
    for i, point in enumerate(points):
        merged = {**kind.params, **point}
        found = [
            f"{name}: {kind.name!r} takes {_type_name(kind.params[name])}, got {value!r}"
            for name, value in point.items()
            if name in kind.params
            and _type_name(value) != _type_name(kind.params[name])
            and not (isinstance(value, int | float) and isinstance(kind.params[name], float))
        ]
        for name in kind.files:
            path = Path(str(merged.get(name, "")))
            if not path.is_file():
                found.append(f"{name}: no such file: {path}")
        if not found and check is not None:
            key = repr(sorted(merged.items()))
            if key in seen:
                continue
            seen.add(key)
            found = check(merged)
        varied = ", ".join(f"{k}={v!r}" for k, v in point.items() if k not in kind.files)
        where = f"point {i}" + (f" ({varied})" if varied and len(points) > 1 else "")
        problems += [f"{where}: {msg}" for msg in found]
        if len(problems) >= limit:
            problems = [*problems[:limit], "(more problems not shown)"]
            break
    if problems:
        raise SpecError("<experiment>", list(dict.fromkeys(problems)))


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def input_digests(
    kind: TrialKind, points: list[dict[str, Any]], extra: Mapping[str, Path] | None = None
) -> dict[str, str]:
    """``file -> sha256`` of every input file: the kind's file parameters of every point,
    and ``extra`` (the behaviour sources and their imports, named by the caller)."""
    files = {str(p[name]) for p in points for name in kind.files if name in p}
    out = {f"file:{f}": _sha256(Path(f)) for f in sorted(files)}
    for label, path in sorted((extra or {}).items()):
        out[label] = _sha256(Path(path))
    return out


def plan(spec: ExperimentSpec, points: list[dict[str, Any]]) -> list[Item]:
    """Every trial of the experiment, in (point, replicate) order (the worker derives
    each one's seed from ``spec.seed`` and these coordinates)."""
    return [(p, r) for p in range(len(points)) for r in range(spec.trials)]


def batches(
    items: list[Item],
    workers: int,
    *,
    max_size: int = 250,
    min_size: int = 8,
    fraction: float = 0.25,
) -> list[list[Item]]:
    """Cut ``items`` into batches that shrink towards the end (guided self-scheduling).

    Each batch takes ``fraction`` of a worker's fair share of what is left, clamped to
    ``[min_size, max_size]``: big batches early keep per-task overhead low, small ones
    at the end let every worker finish within a few trials of the others, so the last
    batch does not leave cores idle (with equal batches the tail costs up to one batch
    time on a short sweep). Which trials share a batch never changes a result.
    """
    if not items:
        return []
    workers = max(1, workers)
    max_size = max(1, max_size)
    # a short sweep still gets about 8 batches per worker
    min_size = max(1, min(min_size, max_size, math.ceil(len(items) / (8 * workers))))
    out: list[list[Item]] = []
    i = 0
    while i < len(items):
        left = len(items) - i
        size = max(min_size, min(max_size, math.ceil(fraction * left / workers)))
        out.append(items[i : i + size])
        i += size
    return out


def run_experiment(
    spec: ExperimentSpec,
    out: str | Path,
    *,
    executor: str = "pool",
    workers: int | None = None,
    dask: str | None = None,
    resume: bool = False,
    progress: ProgressFn | None = None,
    batch_size: int | None = None,
    flush_rows: int = 2000,
    flush_seconds: float = 5.0,
    pool: Executor | None = None,
    modules: Mapping[str, Any] | None = None,
    kinds: KindRegistry | None = None,
    base_dir: str | Path | None = None,
    input_files: Mapping[str, Path] | None = None,
) -> RunOutcome:
    """Run (or resume) ``spec`` into ``out``; return a :class:`RunOutcome`.

    ``modules`` maps the behaviour aliases the kind needs to compiled ``ir.Module``
    objects (the CLI compiles them: runtime never imports the compiler).
    ``kinds`` is the registry the spec's kind is looked up in (default: the built-in
    kinds). ``base_dir`` is where file parameters the spec sets resolve (the experiment
    file's folder; default: the current directory). ``input_files`` (``label -> path``)
    are further inputs whose content a ``resume`` must find unchanged (the behaviour
    sources and their imports). Every point is checked before the first trial. ``pool`` lets a caller reuse a started executor (benchmarks); it is not closed.
    Raises :class:`SpecError`, :class:`runtime.sweep.store.StoreError` or
    :class:`runtime.sweep.executors.ExecutorError` for problems a user can fix.
    """
    t0 = time.perf_counter()
    kind = check_against_kind(spec, kinds)
    shipped = ship_modules(kind, modules or {})
    points = spec.points()
    runnable = resolve_files(kind, points, Path(base_dir) if base_dir is not None else None)
    check_points(kind, runnable)
    try:
        inputs = input_digests(kind, runnable, input_files)
    except OSError as exc:
        raise SpecError("<experiment>", [f"cannot read an input file: {exc}"]) from None
    # the executor first: one that cannot start (a Dask address nobody answers) must
    # leave no results folder behind
    ex = pool or make_executor(executor, workers, dask)
    try:
        store = ResultStore(
            Path(out),
            spec,
            kind,
            points,
            resume=resume,
            flush_rows=flush_rows,
            flush_seconds=flush_seconds,
            behaviours={alias: digest for alias, (digest, _) in shipped.items()},
            inputs=inputs,
        )
        try:
            return _run(spec, store, kind, runnable, shipped, t0, ex, progress, batch_size)
        finally:
            store.close()
    finally:
        if pool is None:
            ex.close()


def _run(
    spec: ExperimentSpec,
    store: ResultStore,
    kind: TrialKind,
    points: list[dict[str, Any]],
    shipped: dict[str, tuple[str, str]],
    t0: float,
    ex: Executor,
    progress: ProgressFn | None,
    batch_size: int | None,
) -> RunOutcome:
    items = plan(spec, points)
    todo = [it for it in items if not store.is_finished(it[0], it[1])]
    chunks = batches(
        todo,
        ex.workers,
        max_size=batch_size or 250,
        min_size=ex.min_batch,
        fraction=ex.batch_fraction,
    )
    needed: list[Task] = []
    for chunk in chunks:
        used = {p for p, _ in chunk}
        root = (spec.seed, True) if spec.paired else spec.seed
        needed.append((kind, root, {p: points[p] for p in used}, chunk, shipped))
    done = 0
    if progress:
        progress(0, len(todo))
    try:
        for rows in ex.run(needed):
            store.add(rows)
            done += len(rows)
            if progress:
                progress(done, len(todo))
    except BaseException:
        store.flush()  # keep every finished trial for --resume (Ctrl-C, crash)
        raise
    elapsed = time.perf_counter() - t0
    table = store.finish(
        {"executor": ex.name, "workers": ex.workers, "ran": len(todo), "elapsed_s": elapsed}
    )
    errors = int(sum(1 for s in table.column("status").to_pylist() if s != "ok"))
    return RunOutcome(
        out=store.out,
        executor=ex.name,
        workers=ex.workers,
        planned=len(items),
        skipped=len(items) - len(todo),
        ran=len(todo),
        errors=errors,
        elapsed_s=elapsed,
        table=table,
        recorded=table.num_rows,
        dropped=list(store.dropped),
        recovered=store.recovered,
    )
