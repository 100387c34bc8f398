"""The field as a :class:`~runtime.plugins.WorldKind`, and the standard registry.

The field's scenario files are :class:`runtime.field.scenario.Scenario` (no ``world``
key, or ``world = "field"``); what it provides is its primitives (:data:`PRIMITIVES`),
the native predicate ``near``, the §7.4 heuristics and the keys its sensing writes, so
a behaviour needing anything else is refused when it is loaded.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any

from runtime.field.fieldworld import OBSERVED_KEYS, TEAM_POSE_KEY
from runtime.field.load import scenario_from_data
from runtime.field.pass_planning import PARTNER_HEURISTICS
from runtime.field.primitives import PRIMITIVES
from runtime.field.run import run_scenario
from runtime.field.team_play import NAMES as TEAM_PLAY_HEURISTICS
from runtime.needs import Provides
from runtime.plugins import Registry, WorldKind

#: the blackboard keys the field's sensing writes every tick (fieldworld.observe)
SENSED_KEYS = OBSERVED_KEYS | {TEAM_POSE_KEY}

_PROVIDES = Provides(
    world="field",
    primitives=frozenset(PRIMITIVES),
    natives=frozenset({"near"}),
    heuristics=frozenset({"pass_target", "pass_partner", "receive_position"})
    | frozenset(PARTNER_HEURISTICS)
    | frozenset(TEAM_PLAY_HEURISTICS),
    keys=SENSED_KEYS,
)


def _provides(_scenario: Any, _registry: Registry) -> Provides:
    return _PROVIDES


def _run(scenario: Any, seed: int | None = None, overrides: Any = (), **kw: Any) -> Any:
    kw.pop("registry", None)
    return run_scenario(scenario, seed, overrides, **kw)


def _build(scenario: Any, seed: int, modules: Any, _registry: Any = None) -> Any:
    """The parts of a run without running it (the field as its own process,
    :mod:`runtime.deploy`): seeded as :func:`runtime.field.run.run_prepared` seeds them."""
    import numpy as np

    from runtime.engine import Simulation
    from runtime.field.run import build_world, prepare_run

    setup = prepare_run(scenario, (), modules)
    engine_seed, world_seed = np.random.SeedSequence(int(seed)).spawn(2)
    world = build_world(setup.scenario, world_seed, modules=setup.modules)
    return Simulation(
        world, setup.specs, setup.radio, engine_seed, 1.0 / setup.scenario.decision_rate
    )


def _specs(scenario: Any, modules: Any) -> Any:
    from runtime.field.run import build_specs

    return build_specs(scenario, modules)


FIELD = WorldKind(
    "field",
    scenario_from_data,
    _provides,
    _run,
    _build,
    doc="the pymunk soccer field of Chapter 7 (robots, ball, sensing, radio)",
    specs=_specs,
)


def _scripted(part: str) -> Callable[..., Any]:
    """``runtime.scripted_run.SCRIPTED``'s ``part``, imported when first called: a run
    on the field then never imports the scripted world (its scenario models cost a
    tenth of ``relbeh run``'s start-up on the runtime side)."""

    def call(*args: Any, **kwargs: Any) -> Any:
        from runtime.scripted_run import SCRIPTED

        return getattr(SCRIPTED, part)(*args, **kwargs)

    return call


#: the built-in scripted world (:data:`runtime.scripted_run.SCRIPTED`), loaded on first use
SCRIPTED = WorldKind(
    "scripted",
    _scripted("load"),
    _scripted("provides"),
    _scripted("run"),
    _scripted("build"),
    doc="sensed values over time or on events; primitives that follow plans",
    lint=_scripted("lint"),
)


def standard_registry(
    entry_points: Callable[[str], Iterable[Any]] | None = None,
) -> Registry:
    """The field, the scripted world, and every installed plug-in."""
    return Registry.installed((FIELD, SCRIPTED), entry_points)
