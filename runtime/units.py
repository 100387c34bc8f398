"""Quantities in scenario files: SI numbers, or strings with a unit (``"50cm"``,
``"0.4s"``, ``"30deg"``, ``"1.2m/s"``) checked against the field's dimension.

Shared by every world's scenario files (pydantic annotated types, no state)."""

from __future__ import annotations

import math
import re
from typing import Annotated

from pydantic import BeforeValidator, Field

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


Length = Annotated[float, _unit_parser("length")]
Duration = Annotated[float, _unit_parser("time")]
Speed = Annotated[float, _unit_parser("speed")]
Accel = Annotated[float, _unit_parser("accel")]
Angle = Annotated[float, _unit_parser("angle")]
Rate = Annotated[float, _unit_parser("rate")]
AngularSpeed = Annotated[float, _unit_parser("angular_speed")]
Probability = Annotated[float, Field(ge=0.0, le=1.0)]
