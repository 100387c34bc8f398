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
from collections.abc import Callable, Iterator
from itertools import chain
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from runtime.field.estimation import VelocityEstimator

if TYPE_CHECKING:
    from runtime.field.config import EstimationConfig, NoiseConfig


class NoiseStream:
    """Standard normals and uniforms drawn from one Generator in batches of 256.

    ``normal()`` and ``uniform()`` are the ``__next__`` of an iterator over the batches
    (C calls, no Python frame per draw); a batch is drawn when the one before it is used
    up, the first of each at construction, so the Generator is consumed in the same
    order as by drawing on demand."""

    __slots__ = ("_rng", "normal", "uniform")

    def __init__(self, rng: np.random.Generator) -> None:
        self._rng = rng
        first_n = rng.standard_normal(256).tolist()
        first_u = rng.random(256).tolist()
        self.normal: Callable[[], float] = chain.from_iterable(
            chain((first_n,), _batches(rng.standard_normal))
        ).__next__
        self.uniform: Callable[[], float] = chain.from_iterable(
            chain((first_u,), _batches(rng.random))
        ).__next__


def _batches(draw: Callable[[int], np.ndarray]) -> Iterator[list[float]]:
    """Batches of 256 draws, each drawn when asked for."""
    while True:
        yield draw(256).tolist()


class Truth(NamedTuple):
    """Ground truth of one robot at one instant (read from the physics)."""

    x: float
    y: float
    heading: float
    vx: float
    vy: float
    w: float


class Sensor:
    """The sensing state of one robot: localisation bias, vision clock, estimator."""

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
            estimation.method,
            estimation.window,
            estimation.kalman_accel_sigma,
            estimation.kalman_meas_sigma,
        )
        self.period = 1.0 / noise.vision_rate
        self.next_sample = start
        self.last_bias_t = start
        self.last_seen = -math.inf
        self.observed: list[tuple[float, float, float]] | None = None  # when recording
        # the imperfections in play (NoiseConfig.on; noise.enabled is their preset)
        self.localisation = noise.active("localisation")
        self.latency = noise.vision_latency if noise.active("latency") else 0.0
        self.fov = noise.active("field_of_view")
        self.vision = noise.active("vision")
        self.dropout = noise.active("dropout")
        self._drifts = self.localisation or self.vision  # the bias moves (see below)
        self._ou_dt, self._ou = -1.0, (0.0, 0.0, 0.0)
        # what sample_ball reads of the configuration, read out of the model once
        self._k = (
            noise.vision_range,
            noise.front_fov,
            noise.omni_range,
            self.fov,
            noise.dropout if self.dropout else None,
            self.vision,
            noise.ball_sigma,
            noise.ball_sigma_per_m,
            noise.ball_sigma_per_speed,
            noise.ball_sigma_per_turn,
            noise.omni_sigma_factor,
        )
        # the bias is drawn even when localisation is off (and then unused), so that
        # switching it leaves the vision noise of a seed as it was (paired ablations)
        if self.localisation or self.vision:  # a stationary bias, not zero
            s = self.stream
            self.bias = [
                noise.pose_sigma * s.normal(),
                noise.pose_sigma * s.normal(),
                noise.heading_sigma * s.normal(),
            ]

    def believed_pose(self, truth: Truth, now: float) -> tuple[float, float, float]:
        """Advance the localisation bias to ``now`` and return the believed pose."""
        if not self._drifts:
            return (truth[0], truth[1], truth[2])
        dt = now - self.last_bias_t
        if dt > 0.0:
            self.last_bias_t = now
            if dt != self._ou_dt:  # the decay over dt (a decision period: the same every tick)
                nz = self.noise
                a = math.exp(-dt / nz.pose_tau)
                b = math.sqrt(max(0.0, 1.0 - a * a))
                self._ou_dt, self._ou = dt, (a, b * nz.pose_sigma, b * nz.heading_sigma)
            a, bs, bh = self._ou
            normal = self.stream.normal
            bias = self.bias
            bias[0] = a * bias[0] + bs * normal()
            bias[1] = a * bias[1] + bs * normal()
            bias[2] = a * bias[2] + bh * normal()
        if not self.localisation:
            return (truth[0], truth[1], truth[2])
        bx, by, bh = self.bias
        return (truth[0] + bx, truth[1] + by, truth[2] + bh)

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
        # a frame is seen this long after it is shot (perfect perception: at once)
        horizon = now - self.latency + 1e-9
        ts = self.next_sample
        if ts > horizon:
            return 0
        seen = 0
        bx, by, bvx, bvy = ball
        px, py, ph = believed
        tx, ty, th0, tvx, tvy, tw = truth
        vrange, fov, omni, limit_fov, p_drop, vision, s0, s_m, s_v, s_w, omni_f = self._k
        period = self.period
        stream = self.stream
        add = self.estimator.add
        observed = self.observed
        cos, sin, hypot, atan2 = math.cos, math.sin, math.hypot, math.atan2
        own = -1.0  # the own-motion part of the vision sigma (the same for every sample)
        last = self.last_seen
        while ts <= horizon:
            t_s = ts
            ts = t_s + period
            back = now - t_s
            # true ball relative to the true robot, at the sample time
            rx = (bx - bvx * back) - (tx - tvx * back)
            ry = (by - bvy * back) - (ty - tvy * back)
            th = th0 - tw * back
            dist = hypot(rx, ry)
            if dist > vrange:
                continue
            c, s = cos(th), sin(th)
            lx, ly = c * rx + s * ry, -s * rx + c * ry  # in the robot frame
            # the front camera sees within its field of view; the omni camera all round
            # but only near and less precisely (§7.3.3: two cameras, fused)
            front = lx > 0.0 and abs(atan2(ly, lx)) <= fov
            if not front and dist > omni and limit_fov:
                continue
            if p_drop is not None and stream.uniform() < p_drop:
                continue
            if vision:
                if own < 0.0:
                    own = s_v * hypot(tvx, tvy)
                sigma = s0 + s_m * dist + own + s_w * abs(tw)
                if not front:
                    sigma *= omni_f
                lx += sigma * stream.normal()
                ly += sigma * stream.normal()
            # back onto the field with the believed pose (at the sample time)
            bh = ph - tw * back
            c, s = cos(bh), sin(bh)
            ox = px - tvx * back + c * lx - s * ly
            oy = py - tvy * back + s * lx + c * ly
            add(t_s, ox, oy)
            last = t_s
            seen += 1
            if observed is not None:
                observed.append((round(t_s, 4), round(ox, 4), round(oy, 4)))
        self.next_sample = ts
        self.last_seen = last
        return seen
