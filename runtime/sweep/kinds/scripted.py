"""The ``scripted`` trial kind: a scenario of a world with no field, many seeds.

The trial loads the scenario file named by ``params["scenario"]`` (a scripted or
plug-in world, :mod:`runtime.scripted_scenario`), applies the ``set.<key>`` overrides
and the communication parameters, runs it with the experiment's compiled behaviour
(alias ``behaviour``; the scenario's own ``behaviours`` list is not compiled in the
worker, which has no compiler) and measures the commitment named ``commitment``
(empty: the first that ends): did both robots commit, end in done, agree; how long;
lost contact; messages per second.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from runtime.scenario import read_toml
from runtime.sweep.context import TrialContext
from runtime.sweep.kinds import data_root
from runtime.sweep.kinds.field import _settle_time, _with_comm, overrides

METRICS = {
    "committed": "bool",
    "done": "bool",
    "agreement": "bool",
    "success": "bool",
    "time_s": "float",
    "lost_contact": "bool",
    "messages_per_s": "float",
}


def _registry(ctx: TrialContext) -> Any:
    from runtime.field.kind import standard_registry

    return ctx.memo(("scripted.registry",), standard_registry)


def _scenario(path: str, ctx: TrialContext) -> tuple[Any, Any]:
    def make() -> tuple[Any, Any]:
        p = Path(path)
        if not p.is_absolute() and not p.exists():
            p = data_root() / path
        data = read_toml(p)
        kind = _registry(ctx).world(str(data.get("world", "field")))
        if kind.name == "field":
            raise ValueError(f"{path}: a field scenario (use a field trial kind)")
        return kind, kind.load(data, base_dir=p.parent, file=str(p), check_files=False)

    return ctx.memo(("scripted.scenario", path), make)


def check_point(params: dict[str, Any]) -> list[str]:
    """``key: message`` problems of one parameter point, before any trial runs: the
    scenario loads (a world with no field) and takes the point's ``set.`` overrides."""
    from runtime.scenario import ScenarioError, with_overrides

    path = str(params.get("scenario", ""))
    try:
        _kind, sc = _scenario(path, TrialContext())
        with_overrides(sc, overrides(params))
    except ScenarioError as exc:
        keys = {k[4:]: k for k in params if k.startswith("set.")}
        return [
            f"{keys[k]}: {m}" if k in keys else f"scenario {path}: {k + ': ' if k else ''}{m}"
            for k, m in exc.problems
        ]
    except (KeyError, ValueError) as exc:
        return [f"scenario {path}: {exc.args[0] if exc.args else exc}"]
    return []


def trial(params: dict[str, Any], seed: int, context: TrialContext | None = None) -> dict[str, Any]:
    """One run of the scenario; the commitment's measures."""
    ctx = context or TrialContext()
    kind, sc = _scenario(str(params["scenario"]), ctx)
    modules = [_with_comm(m, params, ctx) for m in params.get("_modules", {}).values()]
    name = str(params.get("commitment") or "")
    if not name:
        name = next((c.name for m in modules for c in m.commitments), "")
    extra = (
        []
        if "set.stop.after" in params
        else [f"stop.after={_settle_time({**params, 'commitment': name})}"]
    )
    res = kind.run(
        sc,
        seed,
        [*overrides(params), *extra],
        modules=modules,
        registry=_registry(ctx),
        rulebook=ctx.rulebook,
    )
    ends = [e for e in res.ends if e["commitment"] == name]
    first = ends[0]["instance"] if ends else None
    mine = [e for e in ends if e["instance"] == first]
    outcomes = {e["robot"]: e["outcome"] for e in mine}
    done = len(outcomes) >= 2 and all(o == "done" for o in outcomes.values())
    started = min((e["started"] for e in mine), default=math.nan)
    ended = max((e["t"] for e in mine), default=math.nan)
    return {
        "committed": bool(mine),
        "done": done,
        "agreement": len(outcomes) >= 2 and len(set(outcomes.values())) == 1,
        "success": done,
        "time_s": ended - started if mine else math.nan,
        "lost_contact": any(e["reason"] == "lost_contact" for e in mine),
        "messages_per_s": sum(v.get("sent", 0) for v in res.summary.radio.values())
        / max(res.t_end, 1e-9),
    }
