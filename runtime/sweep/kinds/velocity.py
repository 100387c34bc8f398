"""Trial kind ``ball_velocity``: what a robot believes a still ball's velocity to be.

A pure-numpy model of the thesis' vision -> Fusion -> velocity chain (§7.3.3, Fig 9.2).
The ball lies still. The robot either stands or drives a straight line past it at
``robot_speed``. About ``rate`` times a second (time stamps jittered, some frames
dropped) the camera measures the ball relative to the robot (range and bearing noise,
range noise growing with distance); the robot turns that into field coordinates with
its *self-localisation* estimate, whose position and heading errors wander as AR(1)
processes (correlation time ``loc_correlation``). Moving makes every error larger
(``motion_noise`` per m/s): motion blur and odometry slip. The velocity of the ball is
then estimated from the last ``window`` samples by the runtime's own estimator
(:class:`runtime.field.estimation.VelocityEstimator`: NA, WA, FL or a constant-velocity Kalman
filter). The true velocity is zero, so every estimate is pure error. Unlike the
``still_ball_velocity`` kind (the whole field), this model is a few milliseconds and
has its own, simpler noise model: a cross-check of the field's figure.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from runtime.field.estimation import VelocityEstimator


def _ar1(rng: np.random.Generator, t: np.ndarray, std: float, tau: float) -> np.ndarray:
    """A stationary AR(1) (Ornstein-Uhlenbeck) path sampled at times ``t``."""
    out = np.empty_like(t)
    if std == 0.0:
        out[:] = 0.0
        return out
    out[0] = rng.normal(0.0, std)
    if tau <= 0.0:
        out[1:] = rng.normal(0.0, std, t.size - 1)
        return out
    steps = rng.normal(0.0, 1.0, t.size - 1)
    for i in range(1, t.size):
        a = np.exp(-(t[i] - t[i - 1]) / tau)
        out[i] = a * out[i - 1] + std * np.sqrt(1.0 - a * a) * steps[i - 1]
    return out


def _estimate(method: str, t: np.ndarray, p: np.ndarray, window: int) -> np.ndarray:
    """Velocity estimates of the runtime's estimator (one per sample once the window is
    full), shape (k, 2): the same code the field's robots run."""
    est = VelocityEstimator(method, window)
    out = []
    for k in range(t.size):
        est.add(float(t[k]), float(p[k, 0]), float(p[k, 1]))
        if k >= window - 1:
            out.append(est.velocity())
    return np.asarray(out, dtype=float)


def trial(params: dict[str, Any], seed: int, context: object = None) -> dict[str, float | int]:
    """Observe a still ball for ``duration`` s; summarise the estimated speed."""
    rng = np.random.default_rng(seed)
    window = int(params["window"])
    if window < 2:
        raise ValueError(f"window must be at least 2 samples, got {window}")
    speed = float(params["robot_speed"])
    duration = float(params["duration"])
    rate = float(params["rate"])
    boost = 1.0 + float(params["motion_noise"]) * abs(speed)

    frames = np.arange(0.0, duration, 1.0 / rate)
    t = frames + rng.normal(0.0, float(params["frame_jitter"]), frames.size)
    t = np.sort(t)
    keep = rng.random(t.size) >= float(params["frame_drop"])
    t = t[keep]
    if t.size < window + 1 or np.any(np.diff(t) <= 0):
        t = np.unique(t)
    if t.size < window + 1:
        raise ValueError("too few frames for the window; raise duration or rate")

    # True robot path: along the x axis, passing the ball (at the origin) at `distance`.
    x0 = -speed * duration / 2.0
    robot = np.stack([x0 + speed * t, np.full(t.size, -float(params["distance"]))], axis=1)
    heading = np.zeros(t.size)
    rel = -robot  # ball minus robot (ball at the origin)
    rng_true = np.hypot(rel[:, 0], rel[:, 1])
    bearing_true = np.arctan2(rel[:, 1], rel[:, 0]) - heading

    range_obs = rng_true + rng.normal(0.0, 1.0, t.size) * float(params["range_noise"]) * boost * (
        rng_true
    )
    bearing_obs = bearing_true + rng.normal(0.0, float(params["bearing_noise"]) * boost, t.size)

    tau = float(params["loc_correlation"])
    pos_std = float(params["position_noise"]) * boost
    err_x = _ar1(rng, t, pos_std, tau)
    err_y = _ar1(rng, t, pos_std, tau)
    err_h = _ar1(rng, t, float(params["heading_noise"]) * boost, tau)
    est_x, est_y, est_h = robot[:, 0] + err_x, robot[:, 1] + err_y, heading + err_h

    ang = est_h + bearing_obs
    ball = np.stack([est_x + range_obs * np.cos(ang), est_y + range_obs * np.sin(ang)], axis=1)

    v = _estimate(str(params["estimator"]), t, ball, window)
    s = np.hypot(v[:, 0], v[:, 1])
    return {
        "mean_speed": float(s.mean()),
        "rms_speed": float(np.sqrt(np.mean(s * s))),
        "p95_speed": float(np.quantile(s, 0.95)),
        "max_speed": float(s.max()),
        "moving_fraction": float(np.mean(s > float(params["moving_threshold"]))),
        "samples": int(s.size),
    }


def check_point(params: dict[str, Any]) -> list[str]:
    """``key: message`` problems of one parameter point, found before any trial runs."""
    out = []
    window, rate, duration = params["window"], params["rate"], params["duration"]
    if not isinstance(window, int) or isinstance(window, bool) or not 2 <= window <= 1000:
        out.append(f"window: must be a whole number of samples from 2 to 1000, got {window!r}")
    if not 0 < float(rate) <= 1000:
        out.append(f"rate: must be within (0, 1000] frames per second, got {rate!r}")
    if not 0 < float(duration) <= 3600:
        out.append(f"duration: must be within (0, 3600] s, got {duration!r}")
    for key in ("frame_drop",):
        if not 0 <= float(params[key]) <= 1:
            out.append(f"{key}: a probability must lie in [0, 1], got {params[key]!r}")
    for key in (
        "frame_jitter",
        "range_noise",
        "bearing_noise",
        "heading_noise",
        "position_noise",
        "loc_correlation",
        "motion_noise",
        "distance",
    ):
        if float(params[key]) < 0:
            out.append(f"{key}: must be >= 0, got {params[key]!r}")
    if params["estimator"] not in ("NA", "WA", "FL", "kalman"):
        out.append(f"estimator: one of NA, WA, FL, kalman, got {params['estimator']!r}")
    return out
