"""Scenario files for worlds with no field: the scripted world and plug-in worlds.

A scenario with a top-level ``world = "scripted"`` (or the name of an installed
plug-in world) describes, per robot, what it senses and how its primitives go, in the
behaviour's own vocabulary (no soccer needed)::

    name = "carry"
    world = "scripted"
    behaviours = ["../behaviours/carry.rb"]
    duration = 30.0

    [plans.lift]                       # every robot's plan for `lift` ...
    duration = { uniform = [1.0, 2.0] }
    success = 0.95                     # probability that it succeeds (else it fails)
    on_success = { "self.holding" = true }

    [[robots]]
    id = "left"
    player_role = "porter"
    sensed = { "box.seen" = true }     # blackboard keys sensed from the start
    [robots.plans.walk]                # ... or one robot's own plan
    duration = 3.0
    [[robots.at]]                      # sensed values that change over time
    t = 2.0
    set = { "box.seen" = false }
    [[robots.on]]                      # ... or on an event
    event = "success:lift"             # start:P, success:P, failure:P, state:S
    robot = "right"                    # whose sensing changes (default: this robot)
    after = 0.5
    set = { "partner.lifted" = true }

Native predicates and heuristics of a scripted world read the sensed value of their
own name. The radio and its faults are the ``[radio]`` section every world shares
(:class:`runtime.scenario_models.RadioSection`). TOML never names code: ``plans.X.primitive``
and ``world`` name primitives and worlds registered by installed packages
(:mod:`runtime.plugins`).
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping, Sequence
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import Field, StrictBool, StrictFloat, StrictInt, model_validator

from relbeh_dsl import ir
from runtime.engine import RobotSpec, RuleBook
from runtime.needs import Needs, Provides
from runtime.scenario import KeyedProblems, RobotEntry, merged_vocabulary, robot_specs
from runtime.scenario_models import BehaviourFiles, Model, RadioSection
from runtime.scripted import Plan, ScriptedWorld, Trigger
from runtime.units import Duration, Probability, Rate
from runtime.world import Status

#: a sensed value: a truth value, a number, a name, or a point [x, y]
Sensed = StrictBool | StrictInt | StrictFloat | str | tuple[float, float]
Values = dict[str, Sensed]

_MAX_T = 1.0e6  # seconds: every time in a scenario is finite and bounded


class Distribution(Model):
    """A duration drawn when a primitive starts: exactly one of ``uniform = [lo, hi]``,
    ``normal = [mean, std]`` (cut at 0) or ``exponential = mean``."""

    uniform: tuple[Duration, Duration] | None = None
    normal: tuple[Duration, Annotated[Duration, Field(ge=0)]] | None = None
    exponential: Annotated[Duration, Field(gt=0)] | None = None

    @model_validator(mode="after")
    def _one(self) -> Distribution:
        given = [k for k in ("uniform", "normal", "exponential") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(
                "give exactly one of uniform = [lo, hi], normal = [mean, std], exponential = mean"
            )
        if self.uniform is not None and not (0 <= self.uniform[0] <= self.uniform[1]):
            raise ValueError("uniform must be [lo, hi] with 0 <= lo <= hi")
        return self

    def draw(self, rng: np.random.Generator) -> float:
        if self.uniform is not None:
            lo, hi = self.uniform
            return float(lo + (hi - lo) * rng.random())
        if self.normal is not None:
            m, s = self.normal
            return max(0.0, float(rng.normal(m, s)))
        assert self.exponential is not None  # exactly one of the three is given
        return float(rng.exponential(self.exponential))


class PlanSection(Model):
    """How a primitive goes: RUNNING for ``duration`` (seconds, a distribution, or
    ``"inf"``), then success with probability ``success`` (else failure), setting
    ``on_start`` / ``on_success`` / ``on_failure`` in the robot's sensed values.
    ``primitive``: run a registered primitive (a plug-in's code) instead."""

    duration: Annotated[Duration, Field(ge=0, le=_MAX_T)] | Literal["inf"] | Distribution = "inf"
    success: Probability = 1.0
    on_start: Values = Field(default_factory=dict)
    on_success: Values = Field(default_factory=dict)
    on_failure: Values = Field(default_factory=dict)
    primitive: str | None = None

    def draw(self, rng: np.random.Generator) -> Plan:
        d = self.duration
        duration = math.inf if d == "inf" else d.draw(rng) if isinstance(d, Distribution) else d
        ok = self.success >= 1.0 or rng.random() < self.success
        return Plan(
            duration=float(duration),
            result=Status.SUCCESS if ok else Status.FAILURE,
            on_start=self.on_start,
            on_end=self.on_success if ok else self.on_failure,
        )


class TimedSet(Model):
    """At ``t`` seconds (the first tick at or after it) set these sensed values."""

    t: Annotated[Duration, Field(ge=0, le=_MAX_T)]
    set: Values


class OnEvent(Model):
    """On ``event`` of this robot (``start:P``, ``success:P``, ``failure:P``,
    ``state:S``) set values in ``robot``'s sensing (default: this robot's) ``after``
    seconds later; ``once`` (default) only the first time."""

    event: Annotated[str, Field(pattern=r"^(start|success|failure|state):[A-Za-z_][\w.]*$")]
    set: Values
    after: Annotated[Duration, Field(ge=0, le=_MAX_T)] = 0.0
    robot: str | None = None
    once: bool = True


class ScriptedRobot(Model):
    id: Annotated[str, Field(min_length=1, max_length=64)]
    team: str = "blue"
    player_role: str = ""
    #: restrict the robot to these commitments (default: all in the behaviour files)
    commitments: tuple[str, ...] | None = None
    sensed: Values = Field(default_factory=dict)
    at: tuple[TimedSet, ...] = ()
    on: tuple[OnEvent, ...] = ()
    plans: dict[str, PlanSection] = Field(default_factory=dict)


StopEvent = Literal["commitment_end", "primitive_end"]


class ScriptedStop(Model):
    """Stop when any of ``on`` happens (then run ``after`` seconds more), or at the
    scenario's duration; ``robot`` restricts the events to one robot."""

    on: tuple[StopEvent, ...] = ("commitment_end",)
    after: Annotated[Duration, Field(ge=0, le=_MAX_T)] = 0.0
    robot: str | None = None


class ScriptedScenario(BehaviourFiles):
    """A scenario of a world with no field (``world``: ``scripted`` or a plug-in's name;
    ``options``: that world's own settings, checked by it)."""

    world: Annotated[str, Field(min_length=1, max_length=64)] = "scripted"
    options: dict[str, Any] = Field(default_factory=dict)
    duration: Annotated[Duration, Field(gt=0, le=_MAX_T)] = 20.0
    seed: Annotated[int, Field(ge=0, lt=2**63)] = 0
    decision_rate: Annotated[Rate, Field(gt=0, le=1000)] = 10.0
    radio: RadioSection = RadioSection()
    stop: ScriptedStop = ScriptedStop()
    plans: dict[str, PlanSection] = Field(default_factory=dict)
    robots: Annotated[tuple[ScriptedRobot, ...], Field(min_length=1, max_length=256)]

    @model_validator(mode="after")
    def _consistent(self) -> ScriptedScenario:
        ids = [r.id for r in self.robots]
        problems: list[tuple[str, str]] = []
        dup = sorted({i for i in ids if ids.count(i) > 1})
        if dup:
            problems.append(("robots", f"robot ids must be unique (repeated: {', '.join(dup)})"))
        for i, r in enumerate(self.robots):
            for j, ev in enumerate(r.on):
                if ev.robot is not None and ev.robot not in ids:
                    problems.append((f"robots[{i}].on[{j}].robot", _no_robot(ev.robot, ids)))
        if self.stop.robot is not None and self.stop.robot not in ids:
            problems.append(("stop.robot", _no_robot(self.stop.robot, ids)))
        problems += self.radio.fault_problems(ids)
        if problems:
            raise KeyedProblems(problems)
        return self

    def plan(self, robot: str, primitive: str) -> PlanSection | None:
        """The plan of ``robot`` for ``primitive``: its own, else the scenario's."""
        r = next(x for x in self.robots if x.id == robot)
        return r.plans.get(primitive) or self.plans.get(primitive)


def _no_robot(name: str, ids: Sequence[str]) -> str:
    close = difflib.get_close_matches(name, ids, n=1)
    return f"names no robot: {name!r}" + (f" (did you mean {close[0]!r}?)" if close else "")


# --------------------------------------------------------------------------- building


def build_scripted_world(
    scenario: ScriptedScenario,
    rng: np.random.Generator,
    primitives: Mapping[str, Any] | None = None,
) -> ScriptedWorld:
    """The scripted world of a scenario; ``rng`` draws the plans' durations and outcomes;
    ``primitives``: registered primitive factories by name (for ``plans.X.primitive``)."""
    table = dict(primitives or {})

    def planner(robot: str, call: ir.PrimitiveCall) -> Plan:
        spec = scenario.plan(robot, call.name)
        return Plan() if spec is None else spec.draw(rng)

    code: dict[str, Any] = {}
    for r in scenario.robots:
        for name in {*scenario.plans, *r.plans}:
            spec = scenario.plan(r.id, name)
            if spec is not None and spec.primitive is not None:
                code[name] = table[spec.primitive]
    triggers = [
        Trigger(r.id, ev.event, dict(ev.set), ev.after, ev.robot, ev.once)
        for r in scenario.robots
        for ev in r.on
    ]
    world = ScriptedWorld(
        {r.id: r.player_role for r in scenario.robots},
        values={r.id: dict(r.sensed) for r in scenario.robots},
        planner=planner,
        primitives=code,
        triggers=triggers,
        sensed_natives=True,
    )
    for r in scenario.robots:
        for ts in r.at:
            for k, v in ts.set.items():
                world.at(ts.t, r.id, k, v)
    return world


def provides(scenario: ScriptedScenario, registered: Sequence[str] = ()) -> Provides:
    """What a scripted world offers: the primitives with a plan (scenario-wide, or every
    robot's own), natives and heuristics by sensed name, any sensed key."""
    planned = set(scenario.plans)
    if scenario.robots:
        planned |= set.intersection(*(set(r.plans) for r in scenario.robots))
    unknown = sorted(
        {p.primitive for p in _all_plans(scenario) if p.primitive is not None} - set(registered)
    )
    if unknown:
        raise ValueError(f"no registered primitive {', '.join(map(repr, unknown))}")
    sensed = _sensed_names(scenario)
    return Provides(
        world="scripted",
        primitives=frozenset(planned),
        natives=frozenset(sensed),
        heuristics=frozenset(sensed),
        keys=None,
    )


def _all_plans(scenario: ScriptedScenario) -> list[PlanSection]:
    return [*scenario.plans.values(), *(p for r in scenario.robots for p in r.plans.values())]


def _sensed_names(scenario: ScriptedScenario) -> set[str]:
    names: set[str] = set()
    for r in scenario.robots:
        names |= set(r.sensed)
        for ts in r.at:
            names |= set(ts.set)
        for ev in r.on:
            names |= set(ev.set)
    for p in _all_plans(scenario):
        names |= set(p.on_start) | set(p.on_success) | set(p.on_failure)
    return names


def unused_problems(scenario: ScriptedScenario, need: Needs) -> list[tuple[str, str]]:
    """Plans and sensed keys the behaviour never uses (typos, with did-you-mean). A
    scenario running registered primitives (code, which may read any sensed key) is
    not checked for unused keys."""
    out = []
    code = any(p.primitive is not None for p in _all_plans(scenario))
    used_keys = set(need.keys) | set(need.natives) | set(need.heuristics)
    for where, plans in [("plans", scenario.plans)] + [
        (f"robots[{i}].plans", r.plans) for i, r in enumerate(scenario.robots)
    ]:
        for name in plans:
            if name not in need.primitives:
                out.append((f"{where}.{name}", _unknown("primitive", name, need.primitives)))
    for i, r in enumerate(scenario.robots):
        for k in () if code else r.sensed:
            if k not in used_keys:
                out.append((f"robots[{i}].sensed.{k}", _unknown("key", k, used_keys)))
    return out


def _unknown(kind: str, name: str, known: Any) -> str:
    close = difflib.get_close_matches(name, list(known), n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    return f"the behaviour uses no {kind} {name!r}{hint}"


def build_specs(
    scenario: ScriptedScenario, modules: Sequence[ir.Module], rulebook: RuleBook | None = None
) -> list[RobotSpec]:
    """One engine RobotSpec per scenario robot (its commitments and its policy)."""
    return robot_specs(
        [RobotEntry(r.id, r.team, r.player_role, r.commitments) for r in scenario.robots],
        modules,
        rulebook=rulebook,
    )


__all__ = [
    "Distribution",
    "OnEvent",
    "PlanSection",
    "ScriptedRobot",
    "ScriptedScenario",
    "ScriptedStop",
    "TimedSet",
    "build_scripted_world",
    "build_specs",
    "merged_vocabulary",
    "provides",
    "unused_problems",
]
