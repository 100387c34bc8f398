"""Scenario files: a run described in TOML, validated by pydantic.

A scenario names the field, the robots (team, player role, start pose, home), the
behaviour files, the ball, the radio, the sensing noise, the decision rate, the
duration, the seed and the stop rule. ``--set KEY=VALUE`` overrides are applied to the
raw TOML data first and validated with the file, so an override can never produce a
scenario the file could not. Every problem is reported as ``key: message`` (a
:class:`ScenarioError`), never as a traceback.

Behaviour files are compiled by the caller (the CLI injects the compiler, because
``runtime`` does not import it); ``.json`` files holding an IR module load directly.
Running is :func:`run_scenario` (see :mod:`runtime.field.run`).
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    TypeAdapter,
    ValidationError,
    field_validator,
    model_validator,
)

from relbeh_dsl import ir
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
    Probability,
    Rate,
    Speed,
)
from runtime.finite import number_problems


class ScenarioError(ValueError):
    """A scenario that cannot be used; ``problems`` are ``(key, message)`` pairs."""

    def __init__(self, problems: Sequence[tuple[str, str]], file: str = "") -> None:
        self.problems = list(problems)
        self.file = file
        super().__init__("; ".join(f"{k}: {m}" if k else m for k, m in self.problems))

    def lines(self) -> list[str]:
        where = f"{self.file}: " if self.file else ""
        return [f"{where}{k}: {m}" if k else f"{where}{m}" for k, m in self.problems]


class _Model(BaseModel):
    # inf and nan are refused everywhere (the physics engine's C code aborts on them)
    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)


Point = tuple[Length, Length]
#: robots in one scenario at most (an MSL team is 4-6; the integrated pass uses 4)
MAX_ROBOTS = 64


class PrimitiveSpec(_Model):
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


class RobotConfig(_Model):
    id: Annotated[str, Field(min_length=1)]
    team: str = "blue"
    player_role: str
    #: start pose [x, y, heading]; heading in radians or with a unit ("90deg")
    pose: tuple[Length, Length, Angle]
    home: Point | None = None
    #: restrict the robot to these commitments (default: all in the behaviour files)
    commitments: tuple[str, ...] | None = None
    primitive: PrimitiveSpec | None = None


class BallConfig(_Model):
    position: Point = (0.0, 0.0)
    velocity: tuple[Speed, Speed] = (0.0, 0.0)
    #: start with the ball in this robot's springs (position is then ignored)
    held_by: str | None = None


class _KeyedProblems(ValueError):
    """Problems found by a model validator, each with the key it concerns (relative
    to the model validated), so that :func:`_problems` can name the exact key."""

    def __init__(self, problems: Sequence[tuple[str, str]]) -> None:
        self.problems = list(problems)
        super().__init__("; ".join(f"{k}: {m}" if k else m for k, m in self.problems))


class BurstSection(_Model):
    """Gilbert-Elliott burst loss (:class:`runtime.radio.BurstLoss`), one channel for
    the whole team: good for ``mean_good`` seconds on average, then bad for
    ``mean_bad`` seconds, losing each copy with probability ``loss`` while bad."""

    mean_good: Annotated[Duration, Field(gt=0)] = 10.0
    mean_bad: Annotated[Duration, Field(gt=0)] = 1.0
    loss: Probability = 1.0


class PartitionSection(_Model):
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
            raise _KeyedProblems(problems)
        return self


CrashKind = Literal["crashed", "silent", "deaf"]


class CrashSection(_Model):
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
            raise _KeyedProblems(
                [("until", f"must be after at ({self.at:g} s), got {self.until:g} s")]
            )
        return self


class RadioSection(_Model):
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


StopEvent = Literal[
    "commitment_end", "kicked", "captured", "bumped", "lost", "out", "goal", "primitive_end"
]


class StopRule(_Model):
    """Stop when any of ``on`` happens (then run ``after`` seconds more), or at the
    scenario's duration. ``robot`` restricts robot events (``captured``, ``kicked``,
    ``primitive_end``) to one robot."""

    on: tuple[StopEvent, ...] = ("commitment_end",)
    after: Annotated[Duration, Field(ge=0)] = 0.0
    robot: str | None = None


class Scenario(_Model):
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
    attack: dict[str, Literal[1, -1]] = {}
    #: the receive positions of §7.4 (default (3, ±1.2) scaled with the field)
    receive_positions: tuple[Point, ...] | None = None
    #: where relative behaviour paths are resolved (the scenario file's folder)
    base_dir: str = ""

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
            raise _KeyedProblems(keyed)
        return self

    def behaviour_paths(self) -> list[Path]:
        base = Path(self.base_dir) if self.base_dir else Path.cwd()
        return [(base / b) if not Path(b).is_absolute() else Path(b) for b in self.behaviours]


# --------------------------------------------------------------------------- loading


def _format_loc(loc: Iterable[Any]) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif str(part).startswith(("function-", "tagged-union")):
            continue
        else:
            out += ("." if out else "") + str(part)
    return out


def _problems(exc: ValidationError) -> list[tuple[str, str]]:
    out = []
    for err in exc.errors():
        key = _format_loc(err["loc"])
        cause = err.get("ctx", {}).get("error")
        if isinstance(cause, _KeyedProblems):  # a model validator naming its keys
            for sub, msg in cause.problems:
                out.append((f"{key}.{sub}" if key and sub else key or sub, msg))
            continue
        msg = err["msg"]
        if err["type"] == "extra_forbidden":
            msg = "unknown key"
        elif msg.startswith("Value error, "):
            msg = msg[len("Value error, ") :]
        out.append((key, msg))
    return out


def parse_override(text: str) -> tuple[list[str], Any]:
    """``a.b.c=VALUE`` -> (["a", "b", "c"], value); VALUE is read as TOML when it can
    be (``0.3``, ``true``, ``[1, 2]``, ``"x"``), else taken as a bare string."""
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ScenarioError([("--set", f"expected KEY=VALUE, got {text!r}")])
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
    return key.split("."), value


def apply_override(data: dict[str, Any], path: list[str], value: Any) -> None:
    """Set ``value`` at ``path`` in the raw scenario data; ``robots.<id or index>.key``
    addresses one robot."""
    node: Any = data
    for i, part in enumerate(path):
        last = i == len(path) - 1
        where = ".".join(path[: i + 1])
        if isinstance(node, list):
            idx = next(
                (k for k, r in enumerate(node) if isinstance(r, dict) and r.get("id") == part), None
            )
            if idx is None and part.isdigit() and int(part) < len(node):
                idx = int(part)
            if idx is None:
                if path[:i] == ["robots"]:
                    raise ScenarioError([(where, "no such robot (use its id or index)")])
                span = f"an index from 0 to {len(node) - 1}" if node else "the list is empty"
                raise ScenarioError([(where, f"no such entry ({span})")])
            if last:
                node[idx] = value
            else:
                node = node[idx]
            continue
        if not isinstance(node, dict):
            raise ScenarioError([(where, "cannot set a key inside a value")])
        if last:
            node[part] = value
        else:  # an absent table (None in a validated scenario's dump) is created
            if node.get(part) is None:
                node[part] = {}
            node = node[part]


def load_scenario(
    path: str | Path,
    overrides: Sequence[str] = (),
    check_files: bool = True,
    content: bytes | None = None,
) -> Scenario:
    """Read, override and validate a scenario file; raises :class:`ScenarioError`.

    ``content``: the file's bytes, when the caller has read them already (the CLI reads
    every input through one size-capped reader). CRLF and CR-only line ends are read
    as line breaks."""
    path = Path(path)
    try:
        raw = path.read_bytes() if content is None else content
    except OSError as exc:
        raise ScenarioError(
            [("", f"cannot read scenario: {exc.strerror or exc}")], str(path)
        ) from None
    try:
        text = raw.decode("utf-8").replace("\r\n", "\n").replace("\r", "\n")
    except UnicodeDecodeError as exc:
        raise ScenarioError(
            [("", f"not UTF-8 text (byte 0x{raw[exc.start]:02x} at offset {exc.start})")],
            str(path),
        ) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError([("", f"not valid TOML: {exc}")], str(path)) from None
    return scenario_from_data(
        data, overrides, base_dir=path.parent, file=str(path), check_files=check_files
    )


def scenario_from_data(
    data: dict[str, Any],
    overrides: Sequence[str] = (),
    *,
    base_dir: str | Path = "",
    file: str = "",
    check_files: bool = True,
) -> Scenario:
    """Validate raw scenario data (a parsed TOML table) with ``overrides`` applied."""
    data = _deepcopy(data)
    try:
        for text in overrides:
            apply_override(data, *parse_override(text))
    except ScenarioError as exc:
        raise ScenarioError(exc.problems, file) from None
    if "base_dir" in data:
        raise ScenarioError([("base_dir", "unknown key")], file)
    data["base_dir"] = str(base_dir)
    try:
        sc = Scenario.model_validate(data)
    except ValidationError as exc:
        raise ScenarioError(_problems(exc), file) from None
    if check_files:
        missing = [
            (f"behaviours[{i}]", f"behaviour file not found: {p}")
            for i, p in enumerate(sc.behaviour_paths())
            if not p.is_file()
        ]
        if missing:
            raise ScenarioError(missing, file)
    return sc


_RUN_TIME = TypeAdapter(Annotated[Duration, Field(gt=0)])


def check_until(value: float, key: str = "--until") -> float:
    """A run length given outside the file (``--until``): a positive, finite time within
    the bound of every scenario duration; raises :class:`ScenarioError` naming ``key``."""
    try:
        return float(_RUN_TIME.validate_python(value))
    except ValidationError as exc:
        msg = exc.errors()[0]["msg"].removeprefix("Value error, ")
        raise ScenarioError([(key, msg)]) from None


def with_overrides(scenario: Scenario, overrides: Sequence[str]) -> Scenario:
    """A copy of a validated scenario with ``--set`` overrides, validated the same way."""
    if not overrides:
        return scenario
    data = scenario.model_dump(mode="python", by_alias=True, exclude={"base_dir"})
    return scenario_from_data(data, overrides, base_dir=scenario.base_dir, check_files=False)


def _deepcopy(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: _deepcopy(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_deepcopy(v) for v in x]
    return x


# --------------------------------------------------------------------------- behaviours

Compiler = Callable[[Path], tuple[ir.Module | None, list[Any]]]


def load_modules(
    scenario: Scenario, compile_rb: Compiler | None = None
) -> tuple[list[ir.Module], list[Any]]:
    """The IR modules of the scenario's behaviour files, and the compile diagnostics.

    ``.json`` files are IR modules; ``.rb`` files need ``compile_rb`` (the compiler)."""
    modules: list[ir.Module] = []
    diags: list[Any] = []
    for i, p in enumerate(scenario.behaviour_paths()):
        if p.suffix == ".json":
            try:
                module = ir.Module.model_validate_json(p.read_bytes())
            except OSError as exc:
                raise ScenarioError(
                    [(f"behaviours[{i}]", f"cannot read {p}: {exc.strerror or exc}")]
                ) from None
            except ValidationError as exc:
                first = exc.errors()[0]
                where = ".".join(str(x) for x in first["loc"])
                raise ScenarioError(
                    [(f"behaviours[{i}]", f"not an IR module: {p}: {where}: {first['msg']}")]
                ) from None
            problem = ir.name_problem(module)
            if problem is not None:
                raise ScenarioError([(f"behaviours[{i}]", f"not an IR module: {p}: {problem}")])
            bad = number_problems(module)
            if bad:
                raise ScenarioError([(f"behaviours[{i}]", f"{p}: {m}") for m in bad[:5]])
            modules.append(module)
            continue
        if compile_rb is None:
            raise ScenarioError(
                [(f"behaviours[{i}]", f"{p}: .rb files need the compiler (use relbeh run)")]
            )
        module, d = compile_rb(p)
        diags.extend(d)
        if module is not None:
            modules.append(module)
    return modules, diags


_HEURISTIC_NAMES = ("pass_target", "pass_partner", "receive_position")


def primitive_call(
    spec: PrimitiveSpec, vocabulary: ir.Vocabulary | None = None
) -> ir.PrimitiveCall:
    """The IR call of a scenario's ``primitive`` entry."""
    heuristics = {h.name for h in vocabulary.heuristics} if vocabulary else set(_HEURISTIC_NAMES)
    heuristics |= set(_HEURISTIC_NAMES)
    args: list[Any] = []
    for a in spec.args:
        if isinstance(a, (list, tuple)) and len(a) == 2:
            args.append(ir.PointLiteral(x=float(a[0]), y=float(a[1])))
        elif isinstance(a, (int, float)) and not isinstance(a, bool):
            args.append(ir.Number(value=float(a)))
        elif isinstance(a, str):
            args.append(ir.HeuristicRef(name=a) if a in heuristics else ir.SymbolRef(name=a))
        else:
            raise ScenarioError([("primitive.args", f"cannot use {a!r} as a primitive argument")])
    return ir.PrimitiveCall(name=spec.name, args=tuple(args))
