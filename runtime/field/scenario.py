"""Scenario files: a run described in TOML, its keys defined by pydantic models.

A scenario names the field, the robots (team, player role, start pose, home), the
behaviour files, the ball, the radio, the sensing noise, the decision rate, the
duration, the seed and the stop rule. ``--set KEY=VALUE`` overrides are applied to the
raw TOML data first and validated with the file, so an override can never produce a
scenario the file could not. Every problem is reported as ``key: message`` (a
:class:`ScenarioError`), never as a traceback.

Behaviour files are compiled by the caller (the CLI injects the compiler, because
``runtime`` does not import it); ``.json`` files holding an IR module load directly.
Running is :func:`run_scenario` (see :mod:`runtime.field.run`).

These models are the one definition of the field's scenario keys. A run does not build
them: :mod:`runtime.field.scenario_plain` is generated from them (``python -m
runtime.field.generate``) and :mod:`runtime.field.load` validates into it, asking these
models only for the problems of a bad file (see :mod:`runtime.plain_models`).
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import Field, field_validator, model_validator

from runtime.field.config import (
    BOUNDS,
    Angle,
    ControlConfig,
    Duration,
    EstimationConfig,
    FieldGeometry,
    Length,
    NoiseConfig,
    PhysicsConfig,
    Rate,
    Speed,
)
from runtime.field.load import (  # noqa: F401  (re-exported: the field's callers use them)
    check_until,
    load_scenario,
    primitive_call,
    scenario_from_data,
)
from runtime.scenario import (  # noqa: F401  (re-exported: the field's callers use them)
    KeyedProblems,
    ScenarioError,
    apply_override,
    load_modules,
    parse_override,
    read_toml,
    validate,
    with_overrides,
)
from runtime.scenario_models import (  # noqa: F401  (re-exported)
    BehaviourFiles,
    BurstSection,
    CrashSection,
    Model,
    PartitionSection,
    RadioSection,
)

Point = tuple[Length, Length]
#: robots in one scenario at most (an MSL team is 4-6; the integrated pass uses 4)
MAX_ROBOTS = 64


class PrimitiveSpec(Model):
    """A primitive a robot runs on its own (the Chapter 8 set-ups), replacing its policy.

    ``args``: a point ``[x, y]``, a number, or a name (a heuristic such as
    ``pass_target`` or a point symbol such as ``opponent_goal``)."""

    name: str
    args: tuple[Any, ...] = Field(default=(), max_length=16)

    @field_validator("args")
    @classmethod
    def _finite(cls, v: tuple[Any, ...]) -> tuple[Any, ...]:
        for a in v:
            numbers = a if isinstance(a, list | tuple) else [a]
            for x in numbers:
                if isinstance(x, bool) or not isinstance(x, int | float):
                    continue
                if not math.isfinite(x) or abs(x) > BOUNDS["length"]:
                    raise ValueError(
                        f"a number argument must be finite and at most {BOUNDS['length']:g} "
                        f"in size, got {x!r}"
                    )
        return v


class RobotConfig(Model):
    id: Annotated[str, Field(min_length=1)]
    team: str = "blue"
    player_role: str
    #: start pose [x, y, heading]; heading in radians or with a unit ("90deg")
    pose: tuple[Length, Length, Angle]
    home: Point | None = None
    #: restrict the robot to these commitments (default: all in the behaviour files)
    commitments: tuple[str, ...] | None = None
    primitive: PrimitiveSpec | None = None


class BallConfig(Model):
    position: Point = (0.0, 0.0)
    velocity: tuple[Speed, Speed] = (0.0, 0.0)
    #: start with the ball in this robot's springs (position is then ignored)
    held_by: str | None = None


StopEvent = Literal[
    "commitment_end", "kicked", "captured", "bumped", "lost", "out", "goal", "primitive_end"
]


class StopRule(Model):
    """Stop when any of ``on`` happens (then run ``after`` seconds more), or at the
    scenario's duration. ``robot`` restricts robot events (``captured``, ``kicked``,
    ``primitive_end``) to one robot."""

    on: tuple[StopEvent, ...] = ("commitment_end",)
    after: Annotated[Duration, Field(ge=0)] = 0.0
    robot: str | None = None


class Scenario(BehaviourFiles):
    """One scenario file, validated."""

    name: str
    description: str = ""
    behaviours: tuple[str, ...] = ()
    duration: Annotated[Duration, Field(gt=0)] = 20.0
    seed: Annotated[int, Field(ge=0, lt=2**63)] = 0
    decision_rate: Annotated[Rate, Field(gt=0, le=1000)] = 10.0
    field: FieldGeometry = FieldGeometry()
    physics: PhysicsConfig = PhysicsConfig()
    noise: NoiseConfig = NoiseConfig()
    estimation: EstimationConfig = EstimationConfig()
    control: ControlConfig = ControlConfig()
    radio: RadioSection = RadioSection()
    ball: BallConfig = BallConfig()
    robots: Annotated[tuple[RobotConfig, ...], Field(min_length=1, max_length=MAX_ROBOTS)]
    stop: StopRule = StopRule()
    #: which way each team attacks: 1 towards +x (default), -1 towards -x
    attack: dict[str, Literal[1, -1]] = Field(default_factory=dict)
    #: the receive positions of §7.4 (default (3, ±1.2) scaled with the field)
    receive_positions: tuple[Point, ...] | None = None

    @model_validator(mode="after")
    def _consistent(self) -> Scenario:
        ids = [r.id for r in self.robots]
        problems = []
        dup = sorted({i for i in ids if ids.count(i) > 1})
        if dup:
            problems.append(f"robot ids must be unique (repeated: {', '.join(dup)})")
        g = self.field
        for i, r in enumerate(self.robots):
            x, y, _ = r.pose
            if not g.inside(x, y):
                problems.append(
                    f"robots[{i}] ({r.id}) starts off the field at ({x:g}, {y:g}); "
                    f"the field is {g.length:g} x {g.width:g} m centred on (0, 0)"
                )
            if r.home is not None and not g.inside(*r.home):
                problems.append(f"robots[{i}] ({r.id}) has its home off the field")
        if self.ball.held_by is not None and self.ball.held_by not in ids:
            problems.append(f"ball.held_by names no robot: {self.ball.held_by!r}")
        if self.ball.held_by is None and not g.inside(*self.ball.position):
            problems.append("ball.position is off the field")
        if self.stop.robot is not None and self.stop.robot not in ids:
            problems.append(f"stop.robot names no robot: {self.stop.robot!r}")
        keyed = [("", m) for m in problems] + self.radio.fault_problems(ids)
        if keyed:
            raise KeyedProblems(keyed)
        return self
