"""The pydantic models every world's scenario file shares: the ``[radio]`` section and
its faults, and the keys of any scenario (a name, the behaviour files).

Each world's model (:class:`runtime.field.scenario.Scenario`, the scripted world's)
holds these. The helpers that need no pydantic (errors, overrides, reading a file, the
radio configuration, pydantic's errors as ``(key, message)`` problems) are
:mod:`runtime.scenario`.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from runtime.scenario import KeyedProblems
from runtime.units import Duration, Probability


class Model(BaseModel):
    # inf and nan are refused everywhere (the physics engine's C code aborts on them)
    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)


class BurstSection(Model):
    """Gilbert-Elliott burst loss (:class:`runtime.radio.BurstLoss`), one channel for
    the whole team: good for ``mean_good`` seconds on average, then bad for
    ``mean_bad`` seconds, losing each copy with probability ``loss`` while bad."""

    mean_good: Annotated[Duration, Field(gt=0)] = 10.0
    mean_bad: Annotated[Duration, Field(gt=0)] = 1.0
    loss: Probability = 1.0


class PartitionSection(Model):
    """From ``from`` until ``until`` (seconds) robots in different ``groups`` cannot
    hear each other (:class:`runtime.radio.Partition`); a robot in no group is alone.
    Whether a copy crosses is decided when it is sent."""

    start: Annotated[Duration, Field(ge=0, alias="from")]
    until: Annotated[Duration, Field(ge=0)]
    groups: tuple[tuple[str, ...], ...]

    @model_validator(mode="after")
    def _window(self) -> PartitionSection:
        problems = []
        if self.until <= self.start:
            problems.append(
                ("until", f"must be after from ({self.start:g} s), got {self.until:g} s")
            )
        if not self.groups:
            problems.append(("groups", "must name at least one group of robots"))
        seen: set[str] = set()
        for i, g in enumerate(self.groups):
            if not g:
                problems.append((f"groups[{i}]", "a group must name at least one robot"))
            twice = sorted({r for r in g if r in seen or g.count(r) > 1})
            if twice:
                problems.append(
                    (f"groups[{i}]", f"a robot can be in one group only: {', '.join(twice)}")
                )
            seen.update(g)
        if problems:
            raise KeyedProblems(problems)
        return self


CrashKind = Literal["crashed", "silent", "deaf"]


class CrashSection(Model):
    """Robot ``robot``'s radio fails at ``at`` until ``until`` (absent: for good), see
    :class:`runtime.radio.Crash`. ``kind``: ``crashed`` (the robot stops deciding,
    sending and receiving), ``silent`` (it decides and hears but its transmitter is
    dead) or ``deaf`` (it decides and sends but hears nothing)."""

    robot: Annotated[str, Field(min_length=1)]
    at: Annotated[Duration, Field(ge=0)]
    kind: CrashKind = "crashed"
    until: Annotated[Duration, Field(ge=0)] | None = None

    @model_validator(mode="after")
    def _window(self) -> CrashSection:
        if self.until is not None and self.until <= self.at:
            raise KeyedProblems(
                [("until", f"must be after at ({self.at:g} s), got {self.until:g} s")]
            )
        return self


class RadioSection(Model):
    """The engine's radio (:class:`runtime.radio.RadioConfig`): latency range, loss,
    duplication, reordering, and the correlated faults: burst loss (``[radio.burst]``),
    timed partitions (``[[radio.partition]]``) and failing robots (``[[radio.crash]]``)."""

    latency: tuple[Duration, Duration] = (0.1, 0.2)
    loss: Probability = 0.0
    duplicate: Probability = 0.0
    reorder: Probability = 0.0
    reorder_delay: tuple[Duration, Duration] = (0.2, 0.6)
    burst: BurstSection | None = None
    partition: tuple[PartitionSection, ...] = ()
    crash: tuple[CrashSection, ...] = ()

    @field_validator("latency", "reorder_delay")
    @classmethod
    def _range(cls, v: tuple[float, float]) -> tuple[float, float]:
        if v[0] < 0 or v[1] < v[0]:
            raise ValueError("must be [low, high] with 0 <= low <= high")
        return v

    def fault_problems(self, ids: Sequence[str]) -> list[tuple[str, str]]:
        """``(key, message)`` for every robot the faults name that is not in ``ids``,
        and for partitions that split nobody (every robot in one group)."""
        known = set(ids)
        out = []
        for i, p in enumerate(self.partition):
            for j, g in enumerate(p.groups):
                unknown = [r for r in g if r not in known]
                if unknown:
                    out.append(
                        (
                            f"radio.partition[{i}].groups[{j}]",
                            f"names no robot: {', '.join(map(repr, unknown))}",
                        )
                    )
            if any(known <= set(g) for g in p.groups):
                out.append(
                    (
                        f"radio.partition[{i}].groups",
                        "every robot is in one group: the partition splits nobody",
                    )
                )
        for i, c in enumerate(self.crash):
            if c.robot not in known:
                out.append((f"radio.crash[{i}].robot", f"names no robot: {c.robot!r}"))
        return out


class BehaviourFiles(Model):
    """The keys a scenario of any world has: a name, the behaviour files (paths relative
    to the scenario file's folder, ``base_dir``, set by the loader)."""

    name: str
    description: str = ""
    behaviours: tuple[str, ...] = ()
    #: where relative behaviour paths are resolved (the scenario file's folder)
    base_dir: str = ""

    def behaviour_paths(self) -> list[Path]:
        base = Path(self.base_dir) if self.base_dir else Path.cwd()
        return [(base / b) if not Path(b).is_absolute() else Path(b) for b in self.behaviours]
