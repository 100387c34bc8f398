"""Confidence intervals against published reference values."""

import math

import numpy as np
import pytest

from runtime.sweep.stats import mean_t, proportion, t_quantile, wilson


@pytest.mark.parametrize(
    ("df", "expected"),
    [
        (1, 12.7062),
        (2, 4.3027),
        (4, 2.7764),
        (9, 2.2622),
        (11, 2.2010),
        (30, 2.0423),
        (1000, 1.9623),
    ],
)
def test_t_quantile_matches_tables(df: int, expected: float) -> None:
    assert t_quantile(0.975, df) == pytest.approx(expected, abs=1e-4)


def test_wilson_reference_values() -> None:
    # 2 failures of 10 (Table 8.3): Wilson 95 % interval 5.7 % .. 51.0 %
    iv = wilson(2, 10)
    assert iv.estimate == pytest.approx(0.2)
    assert (iv.low, iv.high) == pytest.approx((0.0567, 0.5098), abs=1e-4)
    # 0/n and n/n stay inside [0, 1] and are not degenerate
    zero, full = wilson(0, 12), wilson(12, 12)
    assert zero.low == 0.0 and 0.0 < zero.high < 0.3
    assert full.high == 1.0 and 0.7 < full.low < 1.0


def test_mean_t_interval_and_coverage() -> None:
    iv = mean_t([1.0, 2.0, 3.0, 4.0])
    # mean 2.5, s = 1.29, t(3) = 3.182 -> half width 2.054
    assert iv.estimate == pytest.approx(2.5)
    assert iv.high - iv.estimate == pytest.approx(2.0540, abs=1e-3)
    rng = np.random.default_rng(3)
    hits = 0
    for _ in range(400):
        x = rng.normal(5.0, 2.0, 8)
        m = mean_t(x)
        hits += m.low <= 5.0 <= m.high
    assert 0.92 <= hits / 400 <= 0.98


def test_empty_and_missing_values() -> None:
    assert mean_t([]).n == 0 and math.isnan(mean_t([]).estimate)
    assert mean_t([float("nan"), 1.0]).n == 1
    assert proportion([True, None, False, True]).n == 3
