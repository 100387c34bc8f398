"""Running a batch of trials: the function every executor ships to its workers.

A task is ``(kind name, root seed, {point index: params}, [(point, replicate), ...],
{alias: (digest, IR JSON)})``: a few hundred bytes for a batch of trials plus the
compiled behaviours (kilobytes per batch, not per trial), so per-trial overhead stays
tiny whatever the executor. Each trial's seed is derived here, in the worker, from
the root and its coordinates (:mod:`runtime.sweep.seeding`): the main process of a
million-trial sweep neither spends seconds planning seeds nor ships them. The kind's
function and the parsed IR modules are cached per process (by digest). A trial that raises becomes an error row with its seed; it
never stops the batch.
"""

from __future__ import annotations

import math
import time
import traceback
from typing import Any

from runtime.sweep.kinds import TrialFn, TrialKind, get_kind
from runtime.sweep.seeding import Root, seed_for

Item = tuple[int, int]  # (point, replicate)
RowDict = dict[str, Any]

_CACHE: dict[str, tuple[TrialKind, TrialFn]] = {}
_MODULES: dict[str, Any] = {}  # digest -> ir.Module (per-process cache)

_COERCE = {"bool": bool, "int": int, "float": float, "str": str}


def _resolve(kind: str) -> tuple[TrialKind, TrialFn]:
    hit = _CACHE.get(kind)
    if hit is None:
        spec = get_kind(kind)
        hit = _CACHE[kind] = (spec, spec.resolve())
    return hit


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


def _modules(shipped: dict[str, tuple[str, str]] | None) -> dict[str, Any]:
    if not shipped:
        return {}
    from relbeh_dsl.ir import Module

    out = {}
    for alias, (digest, text) in shipped.items():
        mod = _MODULES.get(digest)
        if mod is None:
            mod = _MODULES[digest] = Module.model_validate_json(text)
        out[alias] = mod
    return out


def run_batch(
    kind: str,
    root_seed: Root,
    points: dict[int, dict[str, Any]],
    items: list[Item],
    modules: dict[str, tuple[str, str]] | None = None,
) -> list[RowDict]:
    """Run every trial of one batch; return one row per trial (metrics or error).

    ``root_seed`` is a :data:`runtime.sweep.seeding.Root`: ``(root, True)`` pairs the
    seeds (replicate r has one seed at every point)."""
    spec, fn = _resolve(kind)
    defaults = dict(spec.params)
    mods = _modules(modules)
    if mods:
        defaults["_modules"] = mods
    rows: list[RowDict] = []
    merged = {p: {**defaults, **params} for p, params in points.items()}
    for point, replicate in items:
        seed = seed_for(root_seed, point, replicate)
        t0 = time.perf_counter()
        c0 = time.process_time()
        try:
            metrics = _check(spec, fn(dict(merged[point]), seed))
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
