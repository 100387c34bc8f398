"""Quantities in scenario files: SI numbers, or strings with a unit (``"50cm"``,
``"0.4s"``, ``"30deg"``, ``"1.2m/s"``) checked against the value's dimension.

Every value is finite and within a sane bound per dimension (:data:`BOUNDS`): a 10 km
field or a day-long plan step is a typo, not a scenario. Shared by every world's
scenario files (pydantic annotated types, no state).
"""

from __future__ import annotations

import math
import re
from typing import Annotated

from pydantic import AfterValidator, BeforeValidator, Field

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


def _bounded(dimension: str):
    bound = BOUNDS[dimension]
    unit = next(iter(_UNITS[dimension]))

    def check(value: float) -> float:
        if not math.isfinite(value):
            raise ValueError(f"must be a finite {dimension}, got {value!r}")
        if abs(value) > bound:
            raise ValueError(f"must lie within ±{bound:g} {unit} (a {dimension}), got {value:g}")
        return value

    return AfterValidator(check)


def _unit_parser(dimension: str):
    units = _UNITS[dimension]

    def parse(value: object) -> object:
        if isinstance(value, bool):
            raise ValueError(f"expected a {dimension}, got a boolean")
        if not isinstance(value, str):
            return value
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

    return BeforeValidator(parse)


Length = Annotated[float, _unit_parser("length"), _bounded("length")]
Duration = Annotated[float, _unit_parser("time"), _bounded("time")]
Speed = Annotated[float, _unit_parser("speed"), _bounded("speed")]
Accel = Annotated[float, _unit_parser("accel"), _bounded("accel")]
Angle = Annotated[float, _unit_parser("angle"), _bounded("angle")]
Rate = Annotated[float, _unit_parser("rate"), _bounded("rate")]
AngularSpeed = Annotated[float, _unit_parser("angular_speed"), _bounded("angular_speed")]
Probability = Annotated[float, Field(ge=0.0, le=1.0)]
