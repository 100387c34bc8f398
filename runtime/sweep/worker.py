"""Running a batch of trials: the function every executor ships to its workers.

A task is ``(kind, root seed, {point index: params}, [(point, replicate), ...],
{alias: (digest, IR JSON)})``, the kind being its :class:`TrialKind` record: a few
hundred bytes for a batch of trials plus the compiled behaviours (kilobytes per batch,
not per trial), so per-trial overhead stays tiny whatever the executor. Each trial's seed is derived here, in the worker, from
the root and its coordinates (:mod:`runtime.sweep.seeding`): the main process of a
million-trial sweep neither spends seconds planning seeds nor ships them. The kind's
function and the parsed IR modules are kept in the caller's
:class:`runtime.sweep.context.TrialContext` (one per worker). A trial that raises
becomes an error row with its seed; it never stops the batch.
"""

from __future__ import annotations

import math
import time
import traceback
from typing import Any

from runtime.sweep.context import TrialContext
from runtime.sweep.kinds import TrialKind
from runtime.sweep.seeding import Root, seed_for

Item = tuple[int, int]  # (point, replicate)
RowDict = dict[str, Any]

_COERCE = {"bool": bool, "int": int, "float": float, "str": str}


def _error_text(exc: BaseException) -> str:
    frames = traceback.extract_tb(exc.__traceback__)
    where = f" (at {frames[-1].filename.rsplit('/', 1)[-1]}:{frames[-1].lineno})" if frames else ""
    return f"{type(exc).__name__}: {exc}{where}"


def _check(kind: TrialKind, out: Any) -> dict[str, Any]:
    if not isinstance(out, dict):
        raise TypeError(f"trial returned {type(out).__name__}, not a dict of metrics")
    missing = [m for m in kind.metrics if m not in out]
    extra = [m for m in out if m not in kind.metrics]
    if missing or extra:
        raise ValueError(f"trial metrics differ from the kind's: missing {missing}, extra {extra}")
    row = {}
    for name, typ in kind.metrics.items():
        value = out[name]
        if typ == "float" and value is None:
            value = math.nan
        row[name] = _COERCE[typ](value)
    return row


def run_batch(
    kind: TrialKind,
    root_seed: Root,
    points: dict[int, dict[str, Any]],
    items: list[Item],
    modules: dict[str, tuple[str, str]] | None = None,
    context: TrialContext | None = None,
) -> list[RowDict]:
    """Run every trial of one batch; return one row per trial (metrics or error).

    ``root_seed`` is a :data:`runtime.sweep.seeding.Root`: ``(root, True)`` pairs the
    seeds (replicate r has one seed at every point). ``context`` is the worker's shared
    :class:`TrialContext` (a fresh one if omitted)."""
    ctx = context if context is not None else TrialContext()
    spec = kind
    fn = ctx.trial_fn(kind)
    defaults: dict[str, Any] = dict(spec.params)
    mods = {alias: ctx.module(digest, text) for alias, (digest, text) in (modules or {}).items()}
    if mods:
        defaults["_modules"] = mods
    rows: list[RowDict] = []
    merged = {p: {**defaults, **params} for p, params in points.items()}
    for point, replicate in items:
        seed = seed_for(root_seed, point, replicate)
        t0 = time.perf_counter()
        c0 = time.process_time()
        try:
            metrics = _check(spec, fn(dict(merged[point]), seed, ctx))
            status, error = "ok", ""
        except Exception as exc:  # a trial's failure is data, not a crash
            metrics = {}
            status, error = "error", _error_text(exc)
        rows.append(
            {
                "point": point,
                "replicate": replicate,
                "seed": seed,
                "status": status,
                "error": error,
                "wall_s": time.perf_counter() - t0,
                "cpu_s": time.process_time() - c0,
                **metrics,
            }
        )
    return rows
