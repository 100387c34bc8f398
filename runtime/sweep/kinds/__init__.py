"""Trial kinds: named functions ``trial(params, seed, context) -> metrics``, and their registry.

A trial kind is the one interface between the experiment machinery and whatever a
trial runs (a pure-numpy estimator model, the commitment protocol over a lossy radio,
a whole scenario on the simulated field). A :class:`TrialKind` record names its
implementation as ``"module:function"``; the module is imported only when a trial of
that kind runs, in whichever process runs it, so listing or validating experiments
never loads physics, and a task ships the (small, picklable) record itself, so a worker
needs no registry. :class:`KindRegistry` is the set of kinds one run may use
(:func:`default_kinds`: the built-in ones); it is passed in, never a global table.

A trial function must be deterministic in ``(params, seed)``, return exactly the
declared metrics (scalars: bool, int, float or str) and may raise: the runner records
an error row carrying the seed instead of losing the sweep. ``context`` (a
:class:`runtime.sweep.context.TrialContext`, optional) is what the trials of one worker
share: a RuleBook and memoised derived values, never run state.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypedDict

from relbeh_dsl import ir

Scalar = bool | int | float | str
TrialFn = Callable[..., dict[str, Scalar]]  # (params, seed, context) -> metrics

MetricType = str  # "bool" | "int" | "float" | "str"


@dataclass(frozen=True)
class TrialKind:
    """A registered trial kind: where it lives, what it takes, what it returns."""

    name: str
    target: str  # "package.module:function"
    metrics: Mapping[str, MetricType]
    params: Mapping[str, Scalar]  # accepted parameters with their defaults
    doc: str = ""
    #: parameters with these prefixes are passed through unchecked (scenario overrides)
    open_prefixes: tuple[str, ...] = field(default=())
    #: compiled behaviours the trial needs: alias -> default .rb path (repo-relative);
    #: the trial finds them as ``params["_modules"][alias]`` (an ``ir.Module``)
    behaviours: Mapping[str, str] = field(default_factory=dict)
    #: parameters naming input files: relative to the experiment file when the spec sets
    #: them, to the shipped data (:func:`data_root`) when defaulted; hashed for resume
    files: tuple[str, ...] = ()
    #: ``"module:function"`` checking one parameter point before any trial runs
    #: (``check(point) -> list[str]`` of ``key: message``)
    check: str = ""

    def accepts(self, name: str) -> bool:
        return name in self.params or name.startswith(self.open_prefixes)

    def resolve(self) -> TrialFn:
        return _load(self.target)

    def checker(self) -> Callable[[dict[str, Any]], list[str]] | None:
        return _load(self.check) if self.check else None


def _load(target: str) -> Any:
    module_name, _, attr = target.partition(":")
    return getattr(importlib.import_module(module_name), attr)


def data_root() -> Path:
    """Where the kinds' default files (``scenarios/``, ``behaviours/``) live: the
    package's shipped copy after ``pip install``, else the source checkout."""
    runtime_dir = Path(__file__).resolve().parents[2]
    shipped = runtime_dir / "_data"
    return shipped if shipped.is_dir() else runtime_dir.parent


_VELOCITY_METRICS = {
    "mean_speed": "float",
    "rms_speed": "float",
    "p95_speed": "float",
    "max_speed": "float",
    "moving_fraction": "float",
    "samples": "int",
}

_VELOCITY_PARAMS: dict[str, Scalar] = {
    "estimator": "NA",  # NA | WA | FL | kalman (§7.3.3)
    "window": 5,  # n samples in the Fusion list
    "robot_speed": 0.0,  # m/s, straight line along the ball (Fig 9.2b)
    "duration": 8.4,  # s of observation (Fig 9.2: 21 s still, 8.4 s moving)
    "distance": 1.5,  # m, closest distance between the robot's path and the ball
    "rate": 20.0,  # vision frames per second (§7.3.3)
    "frame_jitter": 0.01,  # s, std of the frame time stamps
    "frame_drop": 0.05,  # probability that a frame misses the ball
    "range_noise": 0.02,  # m, range std at 1 m (grows linearly with range)
    "bearing_noise": 0.01,  # rad, bearing std per frame
    "heading_noise": 0.02,  # rad, std of the self-localisation heading error
    "position_noise": 0.02,  # m, std of the self-localisation position error
    "loc_correlation": 0.3,  # s, correlation time of the localisation error
    "motion_noise": 2.0,  # multiplier of every noise std per 1 m/s of robot speed
    "moving_threshold": 0.1,  # m/s: estimates above it read as "ball moving"
}

_PROTOCOL_METRICS = {
    "success": "bool",
    "agreement": "bool",
    "committed": "bool",
    "outcome_kicker": "str",
    "outcome_receiver": "str",
    "lost_contact": "bool",
    "alone_s": "float",
    "messages_per_s": "float",
    "reaction_s": "float",
    "duration_s": "float",
    "resends": "int",
    "keepalives_per_timeout": "float",
    "conflicts": "int",
}

_PROTOCOL_PARAMS: dict[str, Scalar] = {
    "commitment": "pass",
    "loss": 0.0,  # per-copy loss probability
    "duplicate": 0.0,
    "reorder": 0.0,
    "latency_min": 0.1,  # s, §8.1
    "latency_max": 0.2,
    "contact.repeat": -1.0,  # -1: the behaviour file's value (Table 8.1)
    "contact.timeout": -1.0,
    "repeat.max": -1,
    "request.timeout": -1.0,
    "setup.minTimeDiff": -1.0,
    "aim_time_min": 2.0,  # s of aimAndPass before the kick (Table 8.2: 2.0-3.5 s)
    "aim_time_max": 3.5,
    "intercept_time_min": 1.0,
    "intercept_time_max": 3.0,
    "intercept_success": 1.0,  # protocol only: primitives succeed unless told otherwise
    "decision_period": 0.1,
    "max_time": 30.0,
}

_F = "runtime.sweep.kinds.field:"


class _FieldKeys(TypedDict):
    """What every field kind shares (``**_FIELD``): its scenario file and point check."""

    files: tuple[str, ...]
    check: str


_FIELD: _FieldKeys = {"files": ("scenario",), "check": _F + "check_point"}
_SET = ("set.",)  # set.<scenario key> = value: a --set override of the scenario

_AIM_METRICS = {
    "failed": "bool",
    "kicked": "bool",
    "lost_ball": "bool",
    "time_s": "float",
    "error_cm": "float",
    "abs_error_cm": "float",
    "over_turned": "bool",
    "under_turned": "bool",
}
_BALL_METRICS = {
    "success": "bool",
    "bump": "bool",
    "miss": "bool",
    "ok": "bool",
    "clean_success": "bool",
    "success_after_bump": "bool",
    "success_after_miss": "bool",
    "failed": "bool",
    "failed_bump": "bool",
    "failed_miss": "bool",
    "time_s": "float",
    "ball_out": "bool",
}
_COMMIT_METRICS = {
    "committed": "bool",
    "done": "bool",
    "agreement": "bool",
    "kicked": "bool",
    "received": "bool",
    "held": "bool",
    "transient": "bool",
    "success": "bool",
    "time_s": "float",
    "lost_contact": "bool",
    "messages_per_s": "float",
}
_POLICIES = {"policies": "behaviours/soccer_policies.rb"}
#: the communication parameters of §5.4 (Table 8.1); -1 keeps the behaviour file's value
_COMM_PARAMS: dict[str, Scalar] = {
    name: -1 if field == "repeat_max" else -1.0 for name, field in ir.COMM_PARAMS.items()
}

_FIELD_KINDS = (
    TrialKind(
        name="aim_and_pass",
        target=_F + "aim_and_pass",
        metrics=_AIM_METRICS,
        params={"scenario": "scenarios/ch8_aimandpass.toml"},
        open_prefixes=_SET,
        **_FIELD,
        doc="Tables 8.2/8.3 on the field: aimAndPass to a 4.5 m target 133 degrees behind.",
    ),
    TrialKind(
        name="intercept",
        target=_F + "intercept",
        metrics=_BALL_METRICS,
        params={
            "scenario": "scenarios/ch8_intercept.toml",
            "robot": "receiver",
            "primitive": "intercept",
        },
        open_prefixes=_SET,
        **_FIELD,
        doc="Table 8.4 (ch8_intercept) and Table 8.5 (ch8_stationary, primitive "
        "intercept or getClose2Ball): success x bump/miss/ok.",
    ),
    TrialKind(
        name="field_pass",
        target=_F + "field_pass",
        metrics=_COMMIT_METRICS,
        params={
            "scenario": "scenarios/pass.toml",
            "commitment": "pass",
            "receive_window": 0.5,  # s after the end in which a capture counts as received
            **_COMM_PARAMS,
        },
        open_prefixes=_SET,
        **_FIELD,
        behaviours={"pass": "behaviours/pass.rb", **_POLICIES},
        doc="The simple pass on the field: success = commitment done for both and the "
        "receiver holding the ball for at least 1 s (a shorter capture is transient).",
    ),
    TrialKind(
        name="integrated_pass",
        target=_F + "field_pass",
        metrics=_COMMIT_METRICS,
        params={
            "scenario": "scenarios/integrated_pass.toml",
            "commitment": "integrated_pass",
            "receive_window": 0.5,
            **_COMM_PARAMS,
        },
        open_prefixes=_SET,
        **_FIELD,
        behaviours={"pass": "behaviours/integrated_pass.rb", **_POLICIES},
        doc="The integrated pass (four robots, the kicker picks its partner) on the field.",
    ),
    TrialKind(
        name="firsthome",
        target=_F + "firsthome",
        metrics=_COMMIT_METRICS,
        params={"scenario": "scenarios/firsthome.toml", "commitment": "firsthome", **_COMM_PARAMS},
        open_prefixes=_SET,
        **_FIELD,
        behaviours={"firsthome": "behaviours/firsthome.rb", **_POLICIES},
        doc="FirstHome rounds on the field (Tables 6.5/6.6).",
    ),
    TrialKind(
        name="still_ball_velocity",
        target=_F + "still_ball_velocity",
        metrics=_VELOCITY_METRICS,
        params={
            "scenario": "experiments/scenarios/fig92_still_ball.toml",
            "robot": "watcher",
            "estimator": "NA",
            "robot_speed": 0.0,  # 0: standBy; > 0: goTo past the ball at this top speed
            "goal_x": 3.5,
            "path_y": -1.0,
            "warmup": 0.5,  # s before the window is full
        },
        open_prefixes=_SET,
        **_FIELD,
        doc="Fig 9.2 on the field: the field's own sensing and estimator watching a still ball.",
    ),
)

BUILTIN_KINDS: tuple[TrialKind, ...] = (
    TrialKind(
        name="ball_velocity",
        target="runtime.sweep.kinds.velocity:trial",
        metrics=_VELOCITY_METRICS,
        params=_VELOCITY_PARAMS,
        check="runtime.sweep.kinds.velocity:check_point",
        doc="Observed velocity of a still ball from noisy vision samples (Fig 9.2, §7.3.3): "
        "NA, WA, FL or a constant-velocity Kalman filter; robot still or moving.",
    ),
    TrialKind(
        name="pass_protocol",
        target="runtime.sweep.kinds.protocol:trial",
        metrics=_PROTOCOL_METRICS,
        params=_PROTOCOL_PARAMS,
        check="runtime.sweep.kinds.protocol:check_point",
        behaviours={"pass": "behaviours/pass.rb"},
        doc="The simple pass's joint commitment on the engine over a lossy radio, scripted "
        "primitives (§8.1: success, agreement, time alone, messages/s, reaction time).",
    ),
    *_FIELD_KINDS,
    TrialKind(
        name="scripted",
        target="runtime.sweep.kinds.scripted:trial",
        metrics={
            "committed": "bool",
            "done": "bool",
            "agreement": "bool",
            "success": "bool",
            "time_s": "float",
            "lost_contact": "bool",
            "messages_per_s": "float",
        },
        params={
            "scenario": "scenarios/firsthome_scripted.toml",
            "commitment": "",  # "": the first commitment of the behaviour
            **_COMM_PARAMS,
        },
        open_prefixes=_SET,
        behaviours={"behaviour": "behaviours/firsthome.rb"},
        files=("scenario",),
        check="runtime.sweep.kinds.scripted:check_point",
        doc="A scenario of a world with no field (scripted or a plug-in's), any vocabulary: "
        "the commitment committed, done and agreed by both, its time, messages/s.",
    ),
)


class KindRegistry:
    """The trial kinds one run can use, by name.

    An object, not a module-level table: the CLI builds one with :func:`default_kinds`
    and passes it to :func:`runtime.sweep.runner.run_experiment`; a test or a plug-in
    builds its own (``default_kinds().with_kind(k)``) without changing anyone else's.
    Workers never see the registry: a task carries its :class:`TrialKind` record itself.
    """

    def __init__(self, kinds: Iterable[TrialKind] = ()) -> None:
        self._kinds: dict[str, TrialKind] = {}
        for kind in kinds:
            self.add(kind)

    def add(self, kind: TrialKind) -> None:
        """Add ``kind``; a second kind of the same name is an error, not a silent swap."""
        if kind.name in self._kinds and self._kinds[kind.name] != kind:
            raise ValueError(f"a trial kind named {kind.name!r} is already registered")
        self._kinds[kind.name] = kind

    def with_kind(self, kind: TrialKind) -> KindRegistry:
        """A new registry with every kind of this one and ``kind``."""
        out = KindRegistry(self)
        out.add(kind)
        return out

    def get(self, name: str) -> TrialKind:
        """The kind called ``name``; ``KeyError`` naming the known kinds otherwise."""
        try:
            return self._kinds[name]
        except KeyError:
            known = ", ".join(sorted(self._kinds))
            raise KeyError(f"unknown trial kind {name!r} (known: {known})") from None

    def names(self) -> list[str]:
        return sorted(self._kinds)

    def __contains__(self, name: object) -> bool:
        return name in self._kinds

    def __iter__(self) -> Iterator[TrialKind]:
        return iter(list(self._kinds.values()))

    def __len__(self) -> int:
        return len(self._kinds)


def default_kinds() -> KindRegistry:
    """A fresh registry holding the built-in kinds."""
    return KindRegistry(BUILTIN_KINDS)


def get_kind(name: str) -> TrialKind:
    """A built-in kind by name (a shortcut for ``default_kinds().get(name)``)."""
    return default_kinds().get(name)
