"""Ball-velocity estimation (§7.3.3): NA, WA, FL and the Kalman filter."""

from __future__ import annotations

import math

import numpy as np
import pytest

from runtime.field.estimation import VelocityEstimator, velocity_fl, velocity_na, velocity_wa


def _track(v=(1.2, -0.4), n=6, dt=0.05, x0=(0.5, 1.0)):
    return [(k * dt, x0[0] + v[0] * k * dt, x0[1] + v[1] * k * dt) for k in range(n)]


@pytest.mark.parametrize("fn", [velocity_na, velocity_wa, velocity_fl])
def test_exact_samples_give_the_exact_velocity(fn):
    vx, vy = fn(_track())
    assert vx == pytest.approx(1.2)
    assert vy == pytest.approx(-0.4)


@pytest.mark.parametrize("fn", [velocity_na, velocity_wa, velocity_fl])
def test_too_few_samples_give_zero(fn):
    assert fn([]) == (0.0, 0.0)
    assert fn([(0.0, 1.0, 1.0)]) == (0.0, 0.0)


def test_wa_weighs_recent_pairs_more():
    # the ball stops halfway: WA's estimate is nearer the recent (zero) velocity than NA's
    samples = [(0.0, 0.0, 0.0), (0.1, 0.1, 0.0), (0.2, 0.2, 0.0), (0.3, 0.2, 0.0), (0.4, 0.2, 0.0)]
    assert velocity_wa(samples)[0] < velocity_na(samples)[0]


def test_fl_ignores_the_middle_samples():
    samples = [(0.0, 0.0, 0.0), (0.1, 5.0, 0.0), (0.2, 0.2, 0.0)]
    assert velocity_fl(samples)[0] == pytest.approx(1.0)


@pytest.mark.parametrize("method", ["NA", "WA", "FL", "kalman"])
def test_estimator_tracks_a_rolling_ball_under_noise(method):
    rng = np.random.default_rng(3)
    est = VelocityEstimator(method, window=8, meas_sigma=0.02)
    for k in range(60):
        t = 0.05 * k
        est.add(t, 1.0 * t + 0.02 * rng.standard_normal(), 0.5 * t + 0.02 * rng.standard_normal())
    vx, vy = est.velocity()
    assert math.hypot(vx - 1.0, vy - 0.5) < 0.35


def test_a_still_ball_seen_with_noise_appears_to_move_and_kalman_smooths_it():
    """Fig 9.2: noise makes a still ball's estimated velocity non-zero; a Kalman filter
    gives a smaller mean error than NA on the same samples."""
    rng = np.random.default_rng(11)
    na, kf = VelocityEstimator("NA", 5), VelocityEstimator("kalman", 5, meas_sigma=0.03)
    errs = {"NA": [], "kalman": []}
    for k in range(400):
        x, y = 0.03 * rng.standard_normal(), 0.03 * rng.standard_normal()
        for name, est in (("NA", na), ("kalman", kf)):
            est.add(0.05 * k, x, y)
            if k > 20:
                errs[name].append(math.hypot(*est.velocity()))
    assert np.mean(errs["NA"]) > 0.1
    assert np.mean(errs["kalman"]) < np.mean(errs["NA"])


def test_unknown_method_is_refused():
    with pytest.raises(ValueError):
        VelocityEstimator("median")
