"""Ball-velocity estimation from the last n vision samples (thesis §7.3.3).

Three methods from the thesis: **NA** (normal average of the velocities between
consecutive samples), **WA** (the same, weighted by recency: pair *i* of *n-1* weighs
*i*), **FL** (first and last sample only). A fourth, **kalman**, is a constant-velocity
Kalman filter (independent axes, white-acceleration process noise), added because the
thesis names velocity error as one of its four bottlenecks (§9.2.2).

Pure scalar Python on purpose: a window of 5 samples costs less than numpy's call
overhead, and this runs for every robot every tick.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence

Sample = tuple[float, float, float]  # (t, x, y)

METHODS = ("NA", "WA", "FL", "kalman")


def velocity_na(samples: Sequence[Sample]) -> tuple[float, float]:
    """Mean of the pairwise velocities between consecutive samples (NA)."""
    return _weighted(samples, recency=False)


def velocity_wa(samples: Sequence[Sample]) -> tuple[float, float]:
    """Recency-weighted mean of the pairwise velocities (WA): newer pairs weigh more."""
    return _weighted(samples, recency=True)


def velocity_fl(samples: Sequence[Sample]) -> tuple[float, float]:
    """Velocity from the first and the last sample only (FL)."""
    if len(samples) < 2:
        return (0.0, 0.0)
    t0, x0, y0 = samples[0]
    t1, x1, y1 = samples[-1]
    dt = t1 - t0
    if dt <= 0.0:
        return (0.0, 0.0)
    return ((x1 - x0) / dt, (y1 - y0) / dt)


def _weighted(samples: Sequence[Sample], recency: bool) -> tuple[float, float]:
    sx = sy = sw = 0.0
    for i in range(1, len(samples)):
        t0, x0, y0 = samples[i - 1]
        t1, x1, y1 = samples[i]
        dt = t1 - t0
        if dt <= 0.0:
            continue
        w = float(i) if recency else 1.0
        sx += w * (x1 - x0) / dt
        sy += w * (y1 - y0) / dt
        sw += w
    if sw == 0.0:
        return (0.0, 0.0)
    return (sx / sw, sy / sw)


class _Kalman1D:
    """Constant-velocity Kalman filter on one axis: state (p, v), covariance 2x2."""

    __slots__ = ("p", "pp", "pv", "q", "r", "v", "vv")

    def __init__(self, p: float, accel_sigma: float, meas_sigma: float) -> None:
        self.p, self.v = p, 0.0
        self.pp, self.pv, self.vv = meas_sigma**2, 0.0, 4.0
        self.q = accel_sigma**2
        self.r = meas_sigma**2

    def update(self, dt: float, z: float) -> None:
        q = self.q
        # predict
        self.p += self.v * dt
        pp = self.pp + 2 * dt * self.pv + dt * dt * self.vv + q * dt**4 / 4
        pv = self.pv + dt * self.vv + q * dt**3 / 2
        vv = self.vv + q * dt * dt
        # correct
        s = pp + self.r
        kp, kv = pp / s, pv / s
        innov = z - self.p
        self.p += kp * innov
        self.v += kv * innov
        self.pp, self.pv, self.vv = (1 - kp) * pp, (1 - kp) * pv, vv - kv * pv


class VelocityEstimator:
    """Keeps the last ``window`` samples and estimates the ball velocity by ``method``.

    ``position`` is the last sample for NA/WA/FL (as the thesis' world model) and the
    filtered position for ``kalman``.
    """

    __slots__ = (
        "_accel",
        "_cache",
        "_kx",
        "_ky",
        "_last_t",
        "_meas",
        "_pairs",
        "method",
        "samples",
    )

    def __init__(
        self,
        method: str = "NA",
        window: int = 5,
        accel_sigma: float = 1.0,
        meas_sigma: float = 0.05,
    ) -> None:
        if method not in METHODS:
            raise ValueError(f"unknown velocity estimation method {method!r}")
        self.method = method
        self.samples: deque[Sample] = deque(maxlen=window)
        self._accel, self._meas = accel_sigma, meas_sigma
        self._kx: _Kalman1D | None = None
        self._ky: _Kalman1D | None = None
        self._last_t = 0.0
        self._cache: tuple[float, float] | None = None
        # NA: the velocity of each consecutive pair in the window (None: no time between
        # them), kept as the samples come, so an estimate only sums them
        self._pairs: deque[tuple[float, float] | None] | None = (
            deque(maxlen=window - 1) if method == "NA" else None
        )

    def reset(self) -> None:
        self.samples.clear()
        if self._pairs is not None:
            self._pairs.clear()
        self._kx = self._ky = None
        self._cache = None

    def add(self, t: float, x: float, y: float) -> None:
        """Add one vision sample. The Kalman filter weighs it by its configured prior
        ``meas_sigma``: the robot does not know the true noise of a frame."""
        samples, pairs = self.samples, self._pairs
        if pairs is not None and samples:  # NA: the pair (last, this), as _weighted has it
            t0, x0, y0 = samples[-1]
            dt = t - t0
            pairs.append(((x - x0) / dt, (y - y0) / dt) if dt > 0.0 else None)
        samples.append((t, x, y))
        self._cache = None
        if self.method != "kalman":
            return
        if self._kx is None or self._ky is None:
            self._kx = _Kalman1D(x, self._accel, self._meas)
            self._ky = _Kalman1D(y, self._accel, self._meas)
        else:
            dt = max(t - self._last_t, 1e-3)
            self._kx.update(dt, x)
            self._ky.update(dt, y)
        self._last_t = t

    def velocity(self) -> tuple[float, float]:
        """The estimate from the current samples (cached until the next sample)."""
        if self._cache is None:
            self._cache = self._velocity()
        return self._cache

    def _velocity(self) -> tuple[float, float]:
        m = self.method
        pairs = self._pairs
        if pairs is not None and len(pairs) == len(self.samples) - 1:
            # NA: velocity_na over the kept pairs, summed in the same order (the lengths
            # differ only if the samples were changed from outside: then recompute)
            sx = sy = sw = 0.0
            for p in pairs:
                if p is not None:
                    sx += p[0]
                    sy += p[1]
                    sw += 1.0
            return (0.0, 0.0) if sw == 0.0 else (sx / sw, sy / sw)
        if m == "NA":
            return velocity_na(self.samples)
        if m == "WA":
            return velocity_wa(self.samples)
        if m == "FL":
            return velocity_fl(self.samples)
        if self._kx is None or self._ky is None:
            return (0.0, 0.0)
        return (self._kx.v, self._ky.v)

    def position(self) -> tuple[float, float] | None:
        if not self.samples:
            return None
        if self.method == "kalman" and self._kx is not None and self._ky is not None:
            return (self._kx.p, self._ky.p)
        _, x, y = self.samples[-1]
        return (x, y)
