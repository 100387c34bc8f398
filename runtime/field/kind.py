"""The field as a :class:`~runtime.plugins.WorldKind`, and the standard registry.

The field's scenario files are :class:`runtime.field.scenario.Scenario` (no ``world``
key, or ``world = "field"``); what it provides is its primitives (:data:`PRIMITIVES`),
the native predicate ``near``, the §7.4 heuristics and the keys its sensing writes, so
a behaviour needing anything else is refused when it is loaded.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any

from runtime.field.fieldworld import TEAM_POSE_KEY
from runtime.field.pass_planning import PARTNER_HEURISTICS
from runtime.field.primitives import PRIMITIVES
from runtime.field.run import run_scenario
from runtime.field.scenario import scenario_from_data
from runtime.field.team_play import NAMES as TEAM_PLAY_HEURISTICS
from runtime.needs import Provides
from runtime.plugins import Registry, WorldKind
from runtime.scripted_run import SCRIPTED

#: the blackboard keys the field's sensing writes every tick (fieldworld.observe)
SENSED_KEYS = frozenset(
    {
        "ball.controlled",
        "ball.distance",
        "ball.kicked",
        "ball.moving",
        "ball.out",
        "ball.position",
        "ball.speed",
        "ball.velocity",
        "ball.visible",
        "self.at_home",
        "self.heading",
        "self.home",
        "self.on_own_half",
        "self.pose",
        "self.position",
        "team.closest_to_ball",
        "team.positions",
        TEAM_POSE_KEY,
    }
)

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


FIELD = WorldKind(
    "field",
    scenario_from_data,
    _provides,
    _run,
    doc="the pymunk soccer field of Chapter 7 (robots, ball, sensing, radio)",
)


def standard_registry(
    entry_points: Callable[[str], Iterable[Any]] | None = None,
) -> Registry:
    """The field, the scripted world, and every installed plug-in."""
    return Registry.installed((FIELD, SCRIPTED), entry_points)
