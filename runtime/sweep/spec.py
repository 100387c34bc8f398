"""Experiment files: a TOML document validated by pydantic into an :class:`ExperimentSpec`.

An experiment names a *trial kind* (a registered function ``trial(params, seed) ->
metrics``, see :mod:`runtime.sweep.kinds`), the fixed parameters, what varies (a grid,
or random draws), how many trials per point, the root seed, and what the report shows
(table rows next to the thesis' figures, and plots). Every key is checked: a typo is an
error that names the key, never a silently ignored setting.

Example::

    name = "aimandpass"
    title = "aimAndPass: 4.5 m target about 133 degrees behind"
    kind = "aim_and_pass"
    trials = 500
    seed = 802

    [params]
    distance = 4.5

    [vary]
    mode = "grid"
    [vary.params]
    "radio.loss" = [0.0, 0.2]

    [[report.rows]]
    label = "Failures"
    metric = "failed"
    stat = "proportion"
    thesis = "2/10 (20 %)"
    thesis_value = 0.2
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import tomllib
from collections.abc import Sequence
from pathlib import Path
from typing import Annotated, Any, Literal, cast

import numpy as np
from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)

Scalar = bool | int | float | str


class SpecError(ValueError):
    """A bad experiment file; ``messages`` name the offending keys."""

    def __init__(self, path: str, messages: list[str]) -> None:
        self.path = path
        self.messages = messages
        super().__init__(f"{path}: " + "; ".join(messages))


#: caps on the size of one experiment: parameter points, and trials in all
MAX_POINTS = 100_000
MAX_TRIALS = 10_000_000
#: the largest magnitude of a number in an experiment file
MAX_NUMBER = 1e12
MAX_STRING = 4096


class _Model(BaseModel):
    # inf and nan are refused everywhere: a trial given one would abort in C or hang
    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)


def _check_scalar(v: Scalar) -> Scalar:
    if isinstance(v, float | int) and not isinstance(v, bool) and abs(v) > MAX_NUMBER:
        raise ValueError(f"must lie within ±{MAX_NUMBER:g}, got {v:g}")
    if isinstance(v, str) and len(v) > MAX_STRING:
        raise ValueError(f"a string of at most {MAX_STRING} characters")
    return v


def _scalar_kind(v: Scalar) -> str:
    if isinstance(v, bool):
        return "true/false"
    return "a number" if isinstance(v, int | float) else "a string"


Value = Annotated[Scalar, AfterValidator(_check_scalar)]


def _bounds(lo: float, hi: float, what: str) -> None:
    if lo > hi:
        raise ValueError(f"{what} bounds are inverted: [{lo:g}, {hi:g}] (write [low, high])")


class Uniform(_Model):
    uniform: tuple[Value, Value]

    @field_validator("uniform")
    @classmethod
    def _ordered(cls, v: tuple[float, float]) -> tuple[float, float]:
        if any(isinstance(x, bool | str) for x in v):
            raise ValueError("uniform bounds must be numbers")
        _bounds(v[0], v[1], "uniform")
        return (float(v[0]), float(v[1]))


class LogUniform(_Model):
    loguniform: tuple[Value, Value]

    @field_validator("loguniform")
    @classmethod
    def _positive(cls, v: tuple[float, float]) -> tuple[float, float]:
        if any(isinstance(x, bool | str) for x in v):
            raise ValueError("loguniform bounds must be numbers")
        if v[0] <= 0 or v[1] <= 0:
            raise ValueError("loguniform bounds must be > 0")
        _bounds(v[0], v[1], "loguniform")
        return (float(v[0]), float(v[1]))


class RandInt(_Model):
    randint: tuple[int, int]  # inclusive bounds

    @field_validator("randint")
    @classmethod
    def _ordered(cls, v: tuple[int, int]) -> tuple[int, int]:
        for x in v:
            _check_scalar(x)
        _bounds(v[0], v[1], "randint")
        return v


class Choice(_Model):
    choice: tuple[Value, ...] = Field(min_length=1, max_length=MAX_POINTS)

    @field_validator("choice")
    @classmethod
    def _one_type(cls, v: tuple[Scalar, ...]) -> tuple[Scalar, ...]:
        _one_kind(v)
        return v


def _one_kind(values: Sequence[Scalar]) -> None:
    """All of one kind (numbers, true/false or strings): a results column has one type."""
    kinds = {_scalar_kind(x) for x in values}
    if len(kinds) > 1:
        raise ValueError(
            f"mixes {' and '.join(sorted(kinds))}: every value of one parameter must be of one kind"
        )


Distribution = Uniform | LogUniform | RandInt | Choice


class Vary(_Model):
    """What varies between points: a cartesian ``grid`` or ``random`` draws."""

    mode: Literal["grid", "random"] = "grid"
    samples: int | None = Field(default=None, ge=1, le=MAX_POINTS)
    params: dict[str, list[Value] | Distribution] = Field(default_factory=dict)

    @model_validator(mode="after")
    def _consistent(self) -> Vary:
        size = 1
        for key, value in self.params.items():
            if self.mode == "random" and isinstance(value, list):
                raise ValueError(
                    f"vary.params.{key}: random mode needs a distribution "
                    "({uniform = [a, b]}, {loguniform = [a, b]}, {randint = [a, b]} or {choice = [...]})"
                )
            if self.mode == "grid" and not isinstance(value, list):
                raise ValueError(f"vary.params.{key}: a grid needs a list of values")
            if self.mode == "grid" and not value:
                raise ValueError(f"vary.params.{key}: the list of values is empty")
            if isinstance(value, list):
                try:
                    _one_kind(value)
                except ValueError as exc:
                    raise ValueError(f"vary.params.{key}: {exc}") from None
                size *= len(value)
        if self.mode == "grid" and size > MAX_POINTS:
            raise ValueError(
                f"vary.params: the grid has {size:,} points, more than the cap of "
                f'{MAX_POINTS:,}; vary fewer values, or use mode = "random"'
            )
        if self.mode == "random" and self.samples is None:
            raise ValueError("vary.samples: random mode needs the number of samples")
        if self.mode == "grid" and self.samples is not None:
            raise ValueError("vary.samples: only random mode takes samples")
        return self


Stat = Literal["proportion", "mean"]


class Row(_Model):
    """One line of the report's comparison table: our figure next to the thesis'.

    ``thesis_k``/``thesis_n`` (a proportion: k of n trials) or ``thesis_samples`` (the
    thesis' individual values, for a mean) give the thesis' own 95 % interval, and the
    table marks whether our estimate lies inside it."""

    label: str
    metric: str
    stat: Stat
    where: str | None = None  # a bool metric: only trials where it is true count
    thesis: str = ""  # the thesis' figure as printed ("2/10 (20 %)")
    thesis_value: float | None = None  # the same as a number, for the plots
    thesis_k: int | None = Field(default=None, ge=0)
    thesis_n: int | None = Field(default=None, ge=1)
    thesis_samples: tuple[float, ...] = ()
    #: per value of the (single) varied parameter: the thesis' k of n for that point
    thesis_by: dict[str, tuple[int, int]] = Field(default_factory=dict)
    scale: float = 1.0  # multiply for display (e.g. 100 for cm)
    unit: str = ""


class Plot(_Model):
    """A PNG figure. ``bar``: one bar per point; ``line``: metric against the varied
    parameter ``x`` with one line per ``group``; ``hist``: distribution of a metric over
    the trials of each point; ``tradeoff``: per point, the mean of metric ``x_metric``
    against ``metric`` (e.g. messages per second against success), one series per
    ``group``. ``fixed`` keeps only points with these parameter values; any other
    varied parameter is pooled (and the plot says so)."""

    kind: Literal["bar", "line", "hist", "tradeoff"]
    metric: str
    stat: Stat = "mean"
    x: str | None = None
    x_metric: str | None = None
    group: str | None = None
    fixed: dict[str, Scalar] = Field(default_factory=dict)
    where: str | None = None
    title: str = ""
    ylabel: str = ""
    scale: float = 1.0
    thesis_value: float | None = None

    @model_validator(mode="after")
    def _needs(self) -> Plot:
        if self.kind == "tradeoff" and self.x_metric is None:
            raise ValueError("a tradeoff plot needs x_metric")
        if self.kind == "line" and self.x is None:
            raise ValueError("a line plot needs x (a varied parameter)")
        return self


class AblationSpec(_Model):
    """An ablation over on/off factors (:mod:`runtime.sweep.ablation`): ``removed``
    maps each factor (a varied parameter) to the value that removes its imperfection;
    the grid must hold every combination once, and the experiment should be
    ``paired``. ``labels`` name the factors in the tables and the plot."""

    metric: str
    removed: dict[str, Scalar] = Field(min_length=1, max_length=6)
    labels: dict[str, str] = Field(default_factory=dict)
    title: str = ""
    #: what a factor's value in ``removed`` does, for the tables ("switched on", ...)
    word: str = "removed"


class ReportSpec(_Model):
    rows: tuple[Row, ...] = ()
    plots: tuple[Plot, ...] = ()
    ablation: AblationSpec | None = None
    notes: str = ""  # Markdown shown under the table (calibration, caveats)


#: the fields that decide a trial's results, and the ones that only present them
RESULT_FIELDS = {"name", "kind", "trials", "seed", "params", "behaviours", "vary", "paired"}
PRESENTATION_FIELDS = ("title", "description", "thesis", "report")


class ExperimentSpec(_Model):
    """A validated experiment file."""

    name: str = Field(pattern=r"^[a-z0-9][a-z0-9_\-]*$")
    title: str
    kind: str
    description: str = ""
    thesis: str = ""  # where in the thesis the reference figures are
    trials: int = Field(default=100, ge=1, le=10_000_000)
    seed: int = Field(default=0, ge=0, lt=2**63)
    #: paired seeds: replicate r has the same seed at every point (common random
    #: numbers), so differences between points are paired differences
    paired: bool = False
    params: dict[str, Value] = Field(default_factory=dict)
    #: behaviour files the trials run, alias -> .rb path relative to the experiment
    #: file (default: the trial kind's own); compiled by the CLI, shipped as IR
    behaviours: dict[str, str] = Field(default_factory=dict)
    vary: Vary = Field(default_factory=Vary)
    report: ReportSpec = Field(default_factory=ReportSpec)

    @model_validator(mode="after")
    def _size(self) -> ExperimentSpec:
        points = self.vary.samples or 1
        if self.vary.mode == "grid":
            for value in self.vary.params.values():
                points *= len(value)  # type: ignore[arg-type]
        total = points * self.trials
        if total > MAX_TRIALS:
            raise ValueError(
                f"trials: {points:,} points x {self.trials:,} trials = {total:,} trials, "
                f"more than the cap of {MAX_TRIALS:,}"
            )
        return self

    def with_trials(self, trials: int | None) -> ExperimentSpec:
        """The same experiment with ``trials`` per point (CLI ``--trials``), validated
        (so the caps hold); raises :class:`SpecError`."""
        if trials is None or trials == self.trials:
            return self
        return parse_spec({**self.model_dump(mode="python"), "trials": trials}, "--trials")

    def canonical(self) -> dict[str, Any]:
        return self.model_dump(mode="json")

    def digest(self) -> str:
        """Stable hash of everything that decides the results (not the presentation:
        title, description and the report section may change without a rerun)."""
        data = self.model_dump(mode="json", include=RESULT_FIELDS)
        if not self.paired:  # unpaired experiments keep the digest they always had
            data.pop("paired")
        blob = json.dumps(data, sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(blob.encode()).hexdigest()

    def with_presentation(self, other: ExperimentSpec) -> ExperimentSpec:
        """This experiment with ``other``'s title, description, thesis and report."""
        return self.model_copy(update={k: getattr(other, k) for k in PRESENTATION_FIELDS})

    def points(self) -> list[dict[str, Scalar]]:
        """Every parameter point (fixed params merged with the varied ones), in order."""
        base = dict(self.params)
        if not self.vary.params:
            return [base]
        names = list(self.vary.params)
        if self.vary.mode == "grid":
            # grid mode: Vary's validator refused every parameter that is not a list
            axes = [cast(list[Scalar], self.vary.params[n]) for n in names]
            combos = itertools.product(*axes)
            return [{**base, **dict(zip(names, combo, strict=True))} for combo in combos]
        # Random points come from their own stream, apart from every trial's seed.
        rng = np.random.default_rng(np.random.SeedSequence(self.seed, spawn_key=(2**32 - 1,)))
        out = []
        for _ in range(self.vary.samples or 0):
            point = dict(base)
            for n in names:
                point[n] = _draw(rng, self.vary.params[n])  # type: ignore[arg-type]
            out.append(point)
        return out


def _draw(rng: np.random.Generator, dist: Distribution) -> Scalar:
    if isinstance(dist, Uniform):
        lo, hi = dist.uniform  # floats: Uniform's validator converted the bounds
        return float(rng.uniform(float(lo), float(hi)))
    if isinstance(dist, LogUniform):
        lo, hi = dist.loguniform
        return float(math.exp(rng.uniform(math.log(float(lo)), math.log(float(hi)))))
    if isinstance(dist, RandInt):
        lo, hi = dist.randint
        return int(rng.integers(lo, hi, endpoint=True))
    return dist.choice[int(rng.integers(len(dist.choice)))]


_UNION_TAGS = {"Uniform", "LogUniform", "RandInt", "Choice", "bool", "int", "float", "str"}


def _loc(loc: tuple[Any, ...]) -> str:
    # pydantic adds union-member tags to the location (Uniform, list[...], str); drop them
    parts = [str(p) for p in loc if not (isinstance(p, str) and p in _UNION_TAGS)]
    parts = [p for p in parts if "[" not in p]
    return ".".join(parts) or "(top level)"


_DISTRIBUTIONS = "{uniform = [a, b]}, {loguniform = [a, b]}, {randint = [a, b]} or {choice = [...]}"


def _union_message(loc: tuple[Any, ...]) -> str | None:
    if len(loc) >= 3 and loc[0] == "params":
        return f"params.{loc[1]}: must be one value: true/false, a number or a string"
    if len(loc) >= 4 and loc[:2] == ("vary", "params"):
        return (
            f"vary.params.{loc[2]}: must be a list of values (grid) or a distribution "
            f"(random): {_DISTRIBUTIONS}"
        )
    return None


_SPECIFIC = {"value_error", "finite_number"}  # our validators' messages, and inf/nan


def _union_group(loc: tuple[Any, ...]) -> tuple[Any, ...] | None:
    if len(loc) >= 3 and loc[0] == "params":
        return loc[:2]
    if len(loc) >= 4 and loc[:2] == ("vary", "params"):
        return loc[:3]
    return None


def parse_spec(data: dict[str, Any], path: str = "<experiment>") -> ExperimentSpec:
    """Validate a decoded TOML document; raise :class:`SpecError` naming the keys."""
    try:
        return ExperimentSpec.model_validate(data)
    except ValidationError as exc:
        errors = exc.errors(include_url=False)
        # a value in a union (a scalar, a list or a distribution) fails once per member:
        # show the member's own complaint when one names it (inverted bounds, inf), else
        # one line saying what the value may be
        specific = {
            _union_group(tuple(e.get("loc", ())))
            for e in errors
            if e.get("type") in _SPECIFIC and _union_group(tuple(e.get("loc", ())))
        }
        messages = []
        for err in errors:
            loc = tuple(err.get("loc", ()))
            group = _union_group(loc)
            if group in specific and err.get("type") not in _SPECIFIC:
                continue
            union = _union_message(loc)
            if union is not None and group not in specific:
                messages.append(union)  # one clear line instead of one per union member
                continue
            key = _loc(loc)
            msg = err.get("msg", "invalid")
            if err.get("type") == "extra_forbidden":
                msg = "unknown key"
            if err.get("type") == "finite_number":
                msg = "must be a finite number (not inf or nan)"
            msg = msg.removeprefix("Value error, ")
            if key == "(top level)" and ":" in msg:
                messages.append(msg)
                continue
            messages.append(msg if msg.startswith(key) else f"{key}: {msg}")
        raise SpecError(path, list(dict.fromkeys(messages))) from None


def load_spec(path: str | Path) -> ExperimentSpec:
    """Read and validate an experiment file. Raises :class:`SpecError` or ``OSError``."""
    p = Path(path)
    text = p.read_text(encoding="utf-8")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(str(p), [f"not valid TOML: {exc}"]) from None
    return parse_spec(data, str(p))
