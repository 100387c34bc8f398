"""What one robot perceives: noisy vision of the ball and its own (wrong) pose.

* **Self-localisation** (§9.2.1, Fig 9.1): the robot believes it stands at its true pose
  plus a slowly drifting bias (an Ornstein-Uhlenbeck process with stationary sigma
  ``pose_sigma``/``heading_sigma`` and time constant ``pose_tau``), so its "phantom"
  position is consistently off for seconds, not jittering around the truth.
* **Vision** (§7.3.3): about ``vision_rate`` ball samples a second, measured relative to
  the robot with a sigma that grows with the distance and with the robot's own speed and
  turn rate, dropped with probability ``dropout``. The front camera sees within
  ``front_fov`` of the heading up to ``vision_range``; the omni-directional camera sees
  all round, but only up to ``omni_range`` and ``omni_sigma_factor`` times noisier.
  The relative measurement is put on the field with the *believed* pose, so the
  localisation error moves the observed ball too: a still ball appears to move while the
  robot moves (Fig 9.2).

Random numbers come from the robot's own ``numpy.random.Generator`` in fixed-size
batches (cheap, and deterministic for a given seed and call order).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from runtime.field.config import EstimationConfig, NoiseConfig
from runtime.field.estimation import VelocityEstimator


class NoiseStream:
    """Standard normals and uniforms drawn from one Generator in batches of 256."""

    __slots__ = ("_n", "_ni", "_rng", "_u", "_ui")

    def __init__(self, rng: np.random.Generator) -> None:
        self._rng = rng
        self._n = rng.standard_normal(256).tolist()
        self._u = rng.random(256).tolist()
        self._ni = self._ui = 0

    def normal(self) -> float:
        if self._ni == 256:
            self._n, self._ni = self._rng.standard_normal(256).tolist(), 0
        self._ni += 1
        return self._n[self._ni - 1]

    def normals3(self) -> tuple[float, float, float]:
        """Three ``normal()`` draws in one call (the same numbers, in the same order)."""
        i = self._ni
        if i <= 253:
            self._ni = i + 3
            n = self._n
            return (n[i], n[i + 1], n[i + 2])
        return (self.normal(), self.normal(), self.normal())

    def uniform(self) -> float:
        if self._ui == 256:
            self._u, self._ui = self._rng.random(256).tolist(), 0
        self._ui += 1
        return self._u[self._ui - 1]


class Truth(NamedTuple):
    """Ground truth of one robot at one instant (read from the physics)."""

    x: float
    y: float
    heading: float
    vx: float
    vy: float
    w: float


class Sensor:
    """The sensing state of one robot: localisation bias, vision clock, estimator.

    The configuration's numbers are copied into slots once: this runs for every robot
    every tick, and a local or slot read costs a fraction of a model attribute's."""

    __slots__ = (
        "_ab",
        "_enabled",
        "_front_fov",
        "_heading_sigma",
        "_latency",
        "_omni_range",
        "_pose_sigma",
        "_sigma",
        "_tau",
        "_vision_range",
        "bias",
        "estimator",
        "last_bias_t",
        "last_seen",
        "next_sample",
        "noise",
        "observed",
        "period",
        "stream",
    )

    def __init__(
        self,
        noise: NoiseConfig,
        estimation: EstimationConfig,
        rng: np.random.Generator,
        start: float = 0.0,
    ) -> None:
        self.noise = noise
        self.stream = NoiseStream(rng)
        self.bias = [0.0, 0.0, 0.0]
        self.estimator = VelocityEstimator(
            estimation.method, estimation.window, estimation.kalman_accel_sigma, noise.ball_sigma
        )
        self.period = 1.0 / noise.vision_rate
        self.next_sample = start
        self.last_bias_t = start
        self.last_seen = -math.inf
        self.observed: list[tuple[float, float, float]] | None = None  # when recording
        self._enabled = noise.enabled
        self._pose_sigma, self._heading_sigma = noise.pose_sigma, noise.heading_sigma
        self._tau = noise.pose_tau
        self._ab = (math.nan, 0.0, 0.0)  # (dt, a, b) of the last bias step
        # a frame is seen this long after it is shot (perfect perception: at once)
        self._latency = noise.vision_latency if noise.enabled else 0.0
        self._vision_range, self._omni_range = noise.vision_range, noise.omni_range
        self._front_fov = noise.front_fov
        self._sigma = (
            noise.ball_sigma,
            noise.ball_sigma_per_m,
            noise.ball_sigma_per_speed,
            noise.ball_sigma_per_turn,
            noise.omni_sigma_factor,
            noise.dropout,
        )
        if noise.enabled:  # start from a stationary bias, not from zero
            s = self.stream
            self.bias = [
                noise.pose_sigma * s.normal(),
                noise.pose_sigma * s.normal(),
                noise.heading_sigma * s.normal(),
            ]

    def believed_pose(self, truth: Truth, now: float) -> tuple[float, float, float]:
        """Advance the localisation bias to ``now`` and return the believed pose."""
        if not self._enabled:
            return (truth[0], truth[1], truth[2])
        bias = self.bias
        dt = now - self.last_bias_t
        if dt > 0.0:
            self.last_bias_t = now
            last_dt, a, b = self._ab
            if dt != last_dt:  # the decay over dt, recomputed only when dt changes
                a = math.exp(-dt / self._tau)
                b = math.sqrt(max(0.0, 1.0 - a * a))
                self._ab = (dt, a, b)
            n0, n1, n2 = self.stream.normals3()
            ps = self._pose_sigma
            bias[0] = a * bias[0] + b * ps * n0
            bias[1] = a * bias[1] + b * ps * n1
            bias[2] = a * bias[2] + b * self._heading_sigma * n2
        return (truth[0] + bias[0], truth[1] + bias[1], truth[2] + bias[2])

    def sample_ball(
        self,
        truth: Truth,
        believed: tuple[float, float, float],
        ball: tuple[float, float, float, float],
        now: float,
    ) -> int:
        """Take the vision samples due up to ``now``; returns how many were seen.

        The ball and the robot are moved back linearly from ``now`` to each sample
        time (samples fall between decision ticks)."""
        horizon = now - self._latency + 1e-9
        ts = self.next_sample
        if ts > horizon:
            return 0
        seen = 0
        enabled = self._enabled
        bx, by, bvx, bvy = ball
        px, py, ph = believed
        tx, ty, th0, tvx, tvy, tw = truth
        vision_range, omni_range, front_fov = self._vision_range, self._omni_range, self._front_fov
        cos, sin, hypot, atan2 = math.cos, math.sin, math.hypot, math.atan2
        period = self.period
        while ts <= horizon:
            self.next_sample = ts + period
            back = now - ts
            # true ball relative to the true robot, at the sample time
            rx = (bx - bvx * back) - (tx - tvx * back)
            ry = (by - bvy * back) - (ty - tvy * back)
            th = th0 - tw * back
            dist = hypot(rx, ry)
            if dist > vision_range:
                ts = self.next_sample
                continue
            c, s = cos(th), sin(th)
            lx, ly = c * rx + s * ry, -s * rx + c * ry  # in the robot frame
            # the front camera sees within its field of view; the omni camera all round
            # but only near and less precisely (§7.3.3: two cameras, fused)
            front = lx > 0.0 and abs(atan2(ly, lx)) <= front_fov
            if not front and dist > omni_range and enabled:
                ts = self.next_sample
                continue
            sigma = 0.0
            if enabled:
                stream = self.stream
                base, per_m, per_speed, per_turn, omni_factor, dropout = self._sigma
                if stream.uniform() < dropout:
                    ts = self.next_sample
                    continue
                speed = hypot(tvx, tvy)
                sigma = (base + per_m * dist + per_speed * speed + per_turn * abs(tw)) * (
                    1.0 if front else omni_factor
                )
                lx += sigma * stream.normal()
                ly += sigma * stream.normal()
            # back onto the field with the believed pose (at the sample time)
            bh = ph - tw * back
            c, s = cos(bh), sin(bh)
            ox = px - tvx * back + c * lx - s * ly
            oy = py - tvy * back + s * lx + c * ly
            self.estimator.add(ts, ox, oy, sigma or None)
            self.last_seen = ts
            seen += 1
            if self.observed is not None:
                self.observed.append((round(ts, 4), round(ox, 4), round(oy, 4)))
            ts = self.next_sample
        return seen
