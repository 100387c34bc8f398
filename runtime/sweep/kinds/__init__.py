"""The registry of trial kinds: named functions ``trial(params, seed) -> metrics``.

A trial kind is the one interface between the experiment machinery and whatever a
trial runs (a pure-numpy estimator model, the commitment protocol over a lossy radio,
a whole scenario on the simulated field). The registry is a static table of
:class:`TrialKind` records naming their implementation as ``"module:function"``; the
module is imported only when a trial of that kind runs, in whichever process runs it,
so listing or validating experiments never loads physics, and worker processes need
nothing pickled but the kind's name.

A trial function must be deterministic in ``(params, seed)``, return exactly the
declared metrics (scalars: bool, int, float or str) and may raise: the runner records
an error row carrying the seed instead of losing the sweep.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

Scalar = bool | int | float | str
TrialFn = Callable[[dict[str, Any], int], dict[str, Scalar]]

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

    def accepts(self, name: str) -> bool:
        return name in self.params or name.startswith(self.open_prefixes)

    def resolve(self) -> TrialFn:
        module_name, _, attr = self.target.partition(":")
        return getattr(importlib.import_module(module_name), attr)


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
    "contact.repeat": -1.0,
    "contact.timeout": -1.0,
    "repeat.max": -1,
    "request.timeout": -1.0,
    "setup.minTimeDiff": -1.0,
}

_FIELD_KINDS = (
    TrialKind(
        name="aim_and_pass",
        target=_F + "aim_and_pass",
        metrics=_AIM_METRICS,
        params={"scenario": "scenarios/ch8_aimandpass.toml"},
        open_prefixes=_SET,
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
        behaviours={"pass": "behaviours/integrated_pass.rb", **_POLICIES},
        doc="The integrated pass (four robots, the kicker picks its partner) on the field.",
    ),
    TrialKind(
        name="firsthome",
        target=_F + "firsthome",
        metrics=_COMMIT_METRICS,
        params={"scenario": "scenarios/firsthome.toml", "commitment": "firsthome", **_COMM_PARAMS},
        open_prefixes=_SET,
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
        doc="Fig 9.2 on the field: the field's own sensing and estimator watching a still ball.",
    ),
)

KINDS: dict[str, TrialKind] = {
    k.name: k
    for k in (
        TrialKind(
            name="ball_velocity",
            target="runtime.sweep.kinds.velocity:trial",
            metrics=_VELOCITY_METRICS,
            params=_VELOCITY_PARAMS,
            doc="Observed velocity of a still ball from noisy vision samples (Fig 9.2, §7.3.3): "
            "NA, WA, FL or a constant-velocity Kalman filter; robot still or moving.",
        ),
        TrialKind(
            name="pass_protocol",
            target="runtime.sweep.kinds.protocol:trial",
            metrics=_PROTOCOL_METRICS,
            params=_PROTOCOL_PARAMS,
            behaviours={"pass": "behaviours/pass.rb"},
            doc="The simple pass's joint commitment on the engine over a lossy radio, scripted "
            "primitives (§8.1: success, agreement, time alone, messages/s, reaction time).",
        ),
        *_FIELD_KINDS,
    )
}


def register(kind: TrialKind) -> None:
    """Add a kind (tests, plug-ins). Worker processes started by fork inherit it; others
    must import the module that registers it."""
    KINDS[kind.name] = kind


def get_kind(name: str) -> TrialKind:
    try:
        return KINDS[name]
    except KeyError:
        known = ", ".join(sorted(KINDS))
        raise KeyError(f"unknown trial kind {name!r} (known: {known})") from None
