"""World kinds with no field: the scripted world, and plug-in worlds built the same way.

:func:`scenario_world` turns a ``build(scenario, rng, registry) -> World`` function into
a :class:`~runtime.plugins.WorldKind` whose scenario files are
:class:`~runtime.scripted_scenario.ScriptedScenario` (robots, sensed values, plans,
radio, stop rule; the world's own settings under ``[options]``). :data:`SCRIPTED` is
the built-in scripted world; a plug-in package makes its own kind the same way and
declares it in the ``relbeh.worlds`` entry-point group (docs/plugins.md).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from runtime.engine import RuleBook, Simulation
from runtime.needs import Provides
from runtime.plugins import Registry, WorldKind, check_world
from runtime.running import RunResult, Stopper, run_world
from runtime.scenario import ScenarioError, radio_config, radio_faults, validate, with_overrides
from runtime.scripted_scenario import (
    ScriptedScenario,
    build_scripted_world,
    build_specs,
    provides,
    unused_problems,
)
from runtime.trace import TickRecord
from runtime.world import World

if TYPE_CHECKING:
    from relbeh_dsl import ir

Build = Callable[[ScriptedScenario, np.random.Generator, Registry], World]


def load(
    data: dict[str, Any],
    overrides: Sequence[str] = (),
    *,
    base_dir: Any = "",
    file: str = "",
    check_files: bool = True,
) -> ScriptedScenario:
    """Validate a scripted (or plug-in world's) scenario table."""
    return validate(
        ScriptedScenario, data, overrides, base_dir=base_dir, file=file, check_files=check_files
    )


def parts(
    kind: WorldKind,
    build: Build,
    scenario: ScriptedScenario,
    seed: int,
    modules: Sequence[ir.Module],
    registry: Registry,
    rulebook: RuleBook | None = None,
) -> Simulation:
    """The simulation of a scenario: world, robots, radio, seeded like the field (one
    stream for the engine, one for the world)."""
    problems = check_world(kind, scenario, modules, registry)
    if problems:
        raise ScenarioError(problems)
    engine_seed, world_seed = np.random.SeedSequence(seed).spawn(2)
    world = build(scenario, np.random.default_rng(world_seed), registry)
    rulebook = rulebook if rulebook is not None else RuleBook()
    return Simulation(
        world,
        build_specs(scenario, modules, rulebook),
        radio_config(scenario),
        engine_seed,
        1.0 / scenario.decision_rate,
        rulebook=rulebook,
    )


def scenario_world(
    name: str,
    build: Build,
    offers: Callable[[ScriptedScenario, Registry], Provides],
    doc: str = "",
    lint: Callable[..., list[tuple[str, str]]] | None = None,
) -> WorldKind:
    """A world kind with :class:`ScriptedScenario` files, built by ``build`` and
    offering ``offers(scenario, registry)``."""

    def run(
        scenario: ScriptedScenario,
        seed: int | None = None,
        overrides: Sequence[str] = (),
        *,
        modules: Sequence[ir.Module] = (),
        registry: Registry | None = None,
        until: float | None = None,
        trace: Callable[[TickRecord], Any] | None = None,
        record: bool = False,
        rulebook: RuleBook | None = None,
        progress: Callable[[float], Any] | None = None,
        observer: Callable[..., Any] | None = None,
    ) -> RunResult:
        reg = registry or Registry([kind])
        sc = with_overrides(scenario, overrides)
        seed = sc.seed if seed is None else int(seed)
        sim = parts(kind, build, sc, seed, modules, reg, rulebook)
        rule = sc.stop
        stopper = Stopper(rule.on, rule.after, rule.robot)
        story = run_world(
            sim,
            until if until is not None else sc.duration,
            stopper,
            trace=trace,
            progress=progress,
            observer=observer,
        )
        summary = story.summary
        world = sim.world
        outcome = world.outcome() if hasattr(world, "outcome") else _sensed(world)
        return RunResult(
            scenario=sc.name,
            seed=seed,
            t_end=summary.t_end,
            stopped_by=stopper.stopped_by(summary.stopped, until),
            summary=summary,
            events=[],
            changes=story.changes,
            ends=story.ends,
            outcome=outcome,
            radio_faults=radio_faults(sc),
            world=world if record else None,
            world_kind=name,
        )

    def build_parts(
        scenario: ScriptedScenario,
        seed: int,
        modules: Sequence[ir.Module],
        registry: Registry,
    ) -> Simulation:
        return parts(kind, build, scenario, seed, modules, registry)

    kind = WorldKind(name, load, offers, run, build_parts, doc, lint, build_specs)
    return kind


def _sensed(world: Any) -> dict[str, Any]:
    values = getattr(world, "values", None)
    if not isinstance(values, dict):
        return {}
    return {"sensed": {r: {k: _json(v) for k, v in vs.items()} for r, vs in values.items()}}


def _json(v: Any) -> Any:
    return list(v) if isinstance(v, tuple) else v


def _build_scripted(
    scenario: ScriptedScenario, rng: np.random.Generator, registry: Registry
) -> World:
    return build_scripted_world(scenario, rng, registry.primitives)


def _offers(scenario: ScriptedScenario, registry: Registry) -> Provides:
    return provides(scenario, tuple(registry.primitives))


#: the built-in scripted world: sensed values, timed and triggered changes, plans
SCRIPTED = scenario_world(
    "scripted",
    _build_scripted,
    _offers,
    "sensed values over time or on events; primitives that follow plans",
    lint=unused_problems,
)
