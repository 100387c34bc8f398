"""Configuration of the simulated field: geometry, bodies, kicker, capture, sensing.

Every number the thesis blames for a failure (§9.2: self-localisation error, a kicker
with one speed, passive-spring ball control, ball-velocity estimation error) is a field
here, so each bottleneck can be measured and then switched off. Values are SI; in
scenario files a value may also carry a unit (``"50cm"``, ``"0.4s"``, ``"30deg"``,
``"1.2m/s"``), checked against the field's dimension.

Every number is finite (``inf``/``nan`` are refused by the models, never handed to the
physics engine, whose C code aborts the process on them) and within a sane bound per
dimension (:data:`BOUNDS`): a 10 km field or a 1e300 kg ball is a typo, not a scenario.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field

from runtime.units import (  # noqa: F401  (re-exported: the field's scenario keys use them)
    BOUNDS,
    Accel,
    Angle,
    AngularSpeed,
    Duration,
    Length,
    Probability,
    Rate,
    Speed,
)


class _Config(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)


class FieldGeometry(_Config):
    """The 2004 MSL field (9 x 4.5 m) with goals; walls stand ``wall_margin`` outside."""

    length: Annotated[Length, Field(gt=0)] = 9.0
    width: Annotated[Length, Field(gt=0)] = 4.5
    goal_width: Annotated[Length, Field(gt=0)] = 2.0
    goal_depth: Annotated[Length, Field(ge=0)] = 0.5
    wall_margin: Annotated[Length, Field(ge=0)] = 0.5

    def inside(self, x: float, y: float, margin: float = 0.0) -> bool:
        """Whether (x, y) lies on the field (lines included), shrunk by ``margin``."""
        return abs(x) <= self.length / 2 - margin and abs(y) <= self.width / 2 - margin


class RobotPhysics(_Config):
    """A differential-drive base (Nomadic Super Scout II, round)."""

    radius: Annotated[Length, Field(gt=0)] = 0.22
    mass: Annotated[float, Field(gt=0, le=10_000)] = 20.0  # kg
    max_speed: Annotated[Speed, Field(gt=0)] = 0.9
    max_accel: Annotated[Accel, Field(gt=0)] = 1.5
    max_turn_rate: Annotated[AngularSpeed, Field(gt=0)] = 3.0
    max_angular_accel: Annotated[float, Field(gt=0, le=10_000)] = 8.0  # rad/s²


class BallPhysics(_Config):
    radius: Annotated[Length, Field(gt=0)] = 0.11
    mass: Annotated[float, Field(gt=0, le=1000)] = 0.43  # kg
    rolling_decel: Annotated[Accel, Field(ge=0)] = 0.3
    wall_restitution: Annotated[float, Field(ge=0, le=1)] = 0.6


class KickerConfig(_Config):
    """A pneumatic kicker: one speed for every kick (§9.2.1) unless ``controlled``."""

    speed: Annotated[Speed, Field(gt=0)] = 2.2
    controlled: bool = False
    min_speed: Annotated[Speed, Field(gt=0)] = 0.5
    max_speed: Annotated[Speed, Field(gt=0)] = 4.0
    #: a controlled kick aims to arrive at the target with this speed
    arrival_speed: Annotated[Speed, Field(ge=0)] = 0.6
    #: the ball must lie within this distance of the kicker plate to be kicked
    reach: Annotated[Length, Field(ge=0)] = 0.06
    #: spread of the kick direction (the plate is never perfectly square)
    direction_sigma: Angle = 0.0


class CaptureConfig(_Config):
    """Ball control by passive springs (§9.2.2): a ball meeting the front slower than
    ``speed_threshold`` is held, a faster one bumps away with ``bump_restitution``."""

    speed_threshold: Annotated[Speed, Field(ge=0)] = 0.55
    mouth_half_angle: Angle = math.radians(35)
    bump_restitution: Annotated[float, Field(ge=0, le=1)] = 0.7
    #: the springs hold the ball with at most this force; a harder turn loses it
    hold_force: Annotated[float, Field(gt=0, le=1e6)] = 1.0
    #: the ball counts as lost once it sits this far from the mouth
    release_distance: Annotated[Length, Field(gt=0)] = 0.05
    #: chance per radian turned with the ball that it rolls out of the passive springs
    #: (phenomenological: what the springs cannot hold actively, §9.2.2; calibrated so
    #: that the 133 degree aimAndPass loses it about as often as Table 8.3's 2/10)
    slip_per_radian: Annotated[float, Field(ge=0, le=1e6)] = 0.1
    #: the §9.2.2 bottleneck switched off: springs that hold any ball meeting the front,
    #: however fast, and never let it slip (``speed_threshold`` and ``slip_per_radian``
    #: are then ignored)
    ideal: bool = False


class PhysicsConfig(_Config):
    """Fixed-step physics: ``rate`` Hz, ``substeps`` pymunk steps per physics step."""

    rate: Annotated[Rate, Field(gt=0)] = 100.0
    substeps: Annotated[int, Field(ge=1, le=16)] = 1
    robot: RobotPhysics = RobotPhysics()
    ball: BallPhysics = BallPhysics()
    kicker: KickerConfig = KickerConfig()
    capture: CaptureConfig = CaptureConfig()


class NoiseSwitches(_Config):
    """One switch per imperfection of perception; unset (None) follows ``noise.enabled``.

    ``localisation`` is the §9.2.1 bottleneck (self-localisation, and with it the
    team-mate positions the robots broadcast); the others are not named by §9.2:
    ``vision`` (ball position noise), ``latency`` (``vision_latency``), ``dropout``
    (lost frames) and ``field_of_view`` (front camera cone and short omni range; off:
    the ball seen all round within ``vision_range``)."""

    localisation: bool | None = None
    vision: bool | None = None
    latency: bool | None = None
    dropout: bool | None = None
    field_of_view: bool | None = None


class NoiseConfig(_Config):
    """Vision and self-localisation error. ``enabled = false`` is perfect perception:
    no noise, dropout, latency or localisation error, the ball seen all round within
    ``vision_range``. ``enabled`` is the preset of the switches in ``on``: each switch
    left unset takes its value."""

    enabled: bool = True
    on: NoiseSwitches = NoiseSwitches()
    vision_rate: Annotated[Rate, Field(gt=0)] = 20.0
    vision_range: Annotated[Length, Field(gt=0)] = 6.0
    #: a frame reaches the world model this long after it was taken
    vision_latency: Annotated[Duration, Field(ge=0)] = 0.1
    front_fov: Annotated[Angle, Field(ge=0)] = math.radians(30)
    omni_range: Annotated[Length, Field(ge=0)] = 2.5
    omni_sigma_factor: Annotated[float, Field(ge=1, le=1e6)] = 2.0
    #: ball position sigma: base + per metre of distance + per m/s and rad/s of own motion
    ball_sigma: Annotated[Length, Field(ge=0)] = 0.015
    ball_sigma_per_m: Annotated[float, Field(ge=0, le=1e6)] = 0.025
    ball_sigma_per_speed: Annotated[float, Field(ge=0, le=1e6)] = 0.1
    ball_sigma_per_turn: Annotated[float, Field(ge=0, le=1e6)] = 0.08
    dropout: Probability = 0.05
    #: self-localisation: slowly drifting bias (Ornstein-Uhlenbeck, time constant tau)
    pose_sigma: Annotated[Length, Field(ge=0)] = 0.05
    heading_sigma: Annotated[Angle, Field(ge=0)] = math.radians(1.5)
    pose_tau: Annotated[Duration, Field(gt=0)] = 3.0
    #: team-mate positions: broadcast as the global blackboard variable ``team.pose``
    #: every ``teammate_period`` over the engine's radio ("radio"), or through the
    #: field's own channel with ``teammate_latency``/``teammate_loss`` ("world", for
    #: driving primitives without the engine)
    teammate_via: Literal["radio", "world"] = "radio"
    teammate_period: Annotated[Duration, Field(gt=0)] = 0.2
    teammate_latency: Annotated[Duration, Field(ge=0)] = 0.15
    teammate_loss: Probability = 0.0

    def active(self, imperfection: str) -> bool:
        """Whether one imperfection (a field of :class:`NoiseSwitches`) is in play."""
        value = getattr(self.on, imperfection)
        return self.enabled if value is None else value


class EstimationConfig(_Config):
    """Ball-velocity estimation (§7.3.3) from the last ``window`` vision samples."""

    method: Literal["NA", "WA", "FL", "kalman"] = "NA"
    window: Annotated[int, Field(ge=2, le=50)] = 5
    moving_threshold: Annotated[Speed, Field(ge=0)] = 0.2
    kalman_accel_sigma: Annotated[float, Field(gt=0, le=1e6)] = 1.0
    #: the Kalman filter's measurement noise: a configured prior (the robot does not
    #: know the simulator's per-frame sigma)
    kalman_meas_sigma: Annotated[Length, Field(gt=0)] = 0.1
    #: the §9.2.2 bottleneck switched off: ``ball.velocity`` is the ball's true velocity
    #: (at the decision tick); the observed position stays as perceived
    ideal: bool = False
    #: a ball unseen for longer than this is no longer ``visible``
    visible_timeout: Annotated[Duration, Field(gt=0)] = 0.5


class PassSoftware(_Config):
    """Software beyond the thesis, for the thesis' hardware (issue 16): the settings of
    the primitives ``softPass`` and ``receive`` and the heuristic ``pass_target_direct``
    (runtime/field/primitives/reception.py, runtime/field/pass_planning.py). They act
    only where a behaviour names them; each switch turns one idea off (that piece then
    behaves as the thesis' own), for the ablation in experiments/beyond_pass.toml."""

    #: softPass: reverse the base while kicking, so the fixed kick leaves the ground at
    #: kick_speed - reverse speed and arrives at the receiver at ``arrival_speed``
    reverse_kick: bool = True
    #: softPass: align to ``aim_tolerance`` on the spot before kicking (not while turning)
    fine_aim: bool = True
    #: receive: active reception (move onto the ball's path, face it, and keep the
    #: closing speed at ``closing_speed``, backing off if need be); off: intercept
    active_reception: bool = True
    #: receive: report success only once the ball has been held ``settle`` seconds
    settle_ball: bool = True
    #: pass_target_direct: aim at the receiver itself; off: the thesis' pass_target
    direct_target: bool = True
    #: what the software knows of its hardware: the kick's speed (2.2 m/s, §9.2.1),
    #: the ball's rolling deceleration (measured once), how long the base needs to reach
    #: a reversing speed
    kick_speed: Annotated[Speed, Field(gt=0)] = 2.2
    rolling_decel: Annotated[Accel, Field(ge=0)] = 0.3
    reverse_time: Annotated[Duration, Field(gt=0)] = 0.8
    arrival_speed: Annotated[Speed, Field(ge=0)] = 0.35
    aim_tolerance: Annotated[Angle, Field(gt=0)] = math.radians(0.5)
    closing_speed: Annotated[Speed, Field(gt=0)] = 0.3
    #: receive: the ball's track is a least-squares line over this much of its history
    track_window: Annotated[Duration, Field(gt=0)] = 0.6
    settle: Annotated[Duration, Field(ge=0)] = 1.0


class ControlConfig(_Config):
    """Gains and tolerances of the primitives and the navigation controller (§7)."""

    goal_tolerance: Annotated[Length, Field(gt=0)] = 0.15
    home_tolerance: Annotated[Length, Field(gt=0)] = 0.2
    heading_gain: Annotated[float, Field(gt=0, le=1e6)] = 3.0
    arrive_distance: Annotated[Length, Field(gt=0)] = 0.6
    obstacle_range: Annotated[Length, Field(gt=0)] = 0.8
    obstacle_gain: Annotated[float, Field(ge=0, le=1e6)] = 0.25
    wall_range: Annotated[Length, Field(gt=0)] = 0.3
    #: getClose2Ball arrives at the ball with this speed (to be held, not bumped)
    approach_speed: Annotated[Speed, Field(gt=0)] = 0.35
    #: intercept (§7.3.2): assumed robot speed v'_r and chase horizon
    intercept_speed: Annotated[Speed, Field(gt=0)] = 0.5
    chase_horizon: Annotated[Duration, Field(gt=0)] = 0.5
    still_ball_speed: Annotated[Speed, Field(ge=0)] = 0.05
    #: aimAndPass (§7.2): subgoal circle radius R, dribble turn rate, kick tolerance
    aim_radius: Annotated[Length, Field(gt=0)] = 0.5
    dribble_speed: Annotated[Speed, Field(gt=0)] = 0.25
    dribble_turn_rate: Annotated[AngularSpeed, Field(gt=0)] = 0.8
    aim_tolerance: Annotated[Angle, Field(gt=0)] = math.radians(1.5)
    #: a primitive needing the ball fails once it has been unseen/uncontrolled this long
    ball_lost_timeout: Annotated[Duration, Field(gt=0)] = 2.0
    wander_radius: Annotated[Length, Field(gt=0)] = 1.5
    software: PassSoftware = PassSoftware()
