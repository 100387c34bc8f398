"""Quantities in scenario files without pydantic: parsing a value with a unit and
bounding it, for each dimension.

A value is an SI number or a string with a unit (``"50cm"``, ``"0.4s"``, ``"30deg"``,
``"1.2m/s"``) checked against the value's dimension, and finite within a sane bound
per dimension (:data:`BOUNDS`). :mod:`runtime.units` wraps these two functions as the
pydantic types of the scenario models; the plain scenario loader
(:mod:`runtime.plain_models`) calls them directly, so both read a value alike.
"""

from __future__ import annotations

import math
import re

_UNITS: dict[str, dict[str, float]] = {
    "length": {"m": 1.0, "cm": 0.01, "mm": 0.001},
    "time": {"s": 1.0, "ms": 0.001},
    "speed": {"m/s": 1.0, "cm/s": 0.01},
    "accel": {"m/s2": 1.0, "m/s^2": 1.0, "m/s²": 1.0},
    "angle": {"rad": 1.0, "deg": math.pi / 180.0},
    "rate": {"hz": 1.0, "/s": 1.0},
    "angular_speed": {"rad/s": 1.0, "deg/s": math.pi / 180.0},
}
_QUANTITY = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([^\s\d].*?)?\s*$")


#: the largest magnitude a value of each dimension may have (SI units)
BOUNDS: dict[str, float] = {
    "length": 1000.0,  # m
    "time": 86_400.0,  # s: a day of simulated time
    "speed": 100.0,  # m/s
    "accel": 1000.0,  # m/s²
    "angle": 1000.0,  # rad
    "rate": 10_000.0,  # Hz
    "angular_speed": 1000.0,  # rad/s
}


def parse_quantity(dimension: str, value: object) -> object:
    """A string with a unit of ``dimension`` as its SI number; anything else but a
    boolean unchanged. Raises ValueError naming the problem."""
    if isinstance(value, bool):
        raise ValueError(f"expected a {dimension}, got a boolean")
    if not isinstance(value, str):
        return value
    units = _UNITS[dimension]
    m = _QUANTITY.match(value)
    if not m:
        raise ValueError(f"expected a {dimension} such as 1{next(iter(units))}, got {value!r}")
    number, unit = float(m.group(1)), (m.group(2) or "").strip().lower()
    if not unit:
        return number
    if unit not in units:
        allowed = ", ".join(units)
        raise ValueError(f"unit {unit!r} is not a {dimension} unit (use {allowed})")
    return number * units[unit]


def check_quantity(dimension: str, value: float) -> float:
    """``value`` when finite and within the bound of ``dimension``; else ValueError."""
    bound = BOUNDS[dimension]
    if not math.isfinite(value):
        raise ValueError(f"must be a finite {dimension}, got {value!r}")
    if abs(value) > bound:
        unit = next(iter(_UNITS[dimension]))
        raise ValueError(f"must lie within ±{bound:g} {unit} (a {dimension}), got {value:g}")
    return value
