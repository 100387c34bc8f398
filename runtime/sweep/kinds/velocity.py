"""Trial kind ``ball_velocity``: what a robot believes a still ball's velocity to be.

A pure-numpy model of the thesis' vision -> Fusion -> velocity chain (§7.3.3, Fig 9.2).
The ball lies still. The robot either stands or drives a straight line past it at
``robot_speed``. About ``rate`` times a second (time stamps jittered, some frames
dropped) the camera measures the ball relative to the robot (range and bearing noise,
range noise growing with distance); the robot turns that into field coordinates with
its *self-localisation* estimate, whose position and heading errors wander as AR(1)
processes (correlation time ``loc_correlation``). Moving makes every error larger
(``motion_noise`` per m/s): motion blur and odometry slip. The velocity of the ball is
then estimated from the last ``window`` samples with NA (mean over all sample pairs), WA
(consecutive pairs weighted by recency), FL (first and last) or a constant-velocity
Kalman filter. The true velocity is zero, so every estimate is pure error.
"""

from __future__ import annotations

from typing import Any

import numpy as np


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
    """Velocity estimates (one per sample from the ``window``-th on), shape (k, 2)."""
    n = t.size
    if method == "kalman":
        return _kalman(t, p)[window - 1 :]
    out = np.empty((n - window + 1, 2))
    if method == "FL":
        out[:] = (p[window - 1 :] - p[: n - window + 1]) / (t[window - 1 :] - t[: n - window + 1])[
            :, None
        ]
        return out
    i, j = np.triu_indices(window, k=1)
    w = np.arange(1, window, dtype=float)  # WA weights: newer consecutive pairs count more
    for k in range(n - window + 1):
        ts, ps = t[k : k + window], p[k : k + window]
        if method == "NA":
            out[k] = np.mean((ps[j] - ps[i]) / (ts[j] - ts[i])[:, None], axis=0)
        elif method == "WA":
            v = np.diff(ps, axis=0) / np.diff(ts)[:, None]
            out[k] = (w[:, None] * v).sum(axis=0) / w.sum()
        else:
            raise ValueError(f"unknown estimator {method!r} (NA, WA, FL, kalman)")
    return out


def _kalman(t: np.ndarray, p: np.ndarray, q: float = 0.5, r: float = 0.05) -> np.ndarray:
    """A constant-velocity Kalman filter per axis; ``q`` acceleration noise, ``r`` measurement."""
    x = np.array([p[0, 0], p[0, 1], 0.0, 0.0])
    cov = np.diag([r * r, r * r, 1.0, 1.0])
    h = np.array([[1.0, 0, 0, 0], [0, 1.0, 0, 0]])
    meas = np.eye(2) * r * r
    out = np.zeros((t.size, 2))
    for k in range(1, t.size):
        dt = t[k] - t[k - 1]
        f = np.eye(4)
        f[0, 2] = f[1, 3] = dt
        g = np.array([[dt * dt / 2, 0], [0, dt * dt / 2], [dt, 0], [0, dt]])
        x = f @ x
        cov = f @ cov @ f.T + g @ g.T * q * q
        s = h @ cov @ h.T + meas
        gain = cov @ h.T @ np.linalg.inv(s)
        x = x + gain @ (p[k] - h @ x)
        cov = (np.eye(4) - gain @ h) @ cov
        out[k] = x[2:]
    return out


def trial(params: dict[str, Any], seed: int) -> dict[str, float | int]:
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
