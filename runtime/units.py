"""Quantities in scenario files as pydantic types: SI numbers, or strings with a unit
(``"50cm"``, ``"0.4s"``, ``"30deg"``, ``"1.2m/s"``) checked against the value's
dimension.

Every value is finite and within a sane bound per dimension (:data:`BOUNDS`): a 10 km
field or a day-long plan step is a typo, not a scenario. Shared by every world's
scenario files (pydantic annotated types, no state); the parsing and the bounds are
:mod:`runtime.quantities`, which the plain scenario loader uses too.
"""

from __future__ import annotations

from functools import partial
from typing import Annotated

from pydantic import AfterValidator, BeforeValidator, Field

from runtime.quantities import BOUNDS, check_quantity, parse_quantity

__all__ = [
    "BOUNDS",
    "Accel",
    "Angle",
    "AngularSpeed",
    "Duration",
    "Length",
    "Probability",
    "Rate",
    "Speed",
]


def _quantity(dimension: str) -> tuple[BeforeValidator, AfterValidator]:
    """The validators of a value of ``dimension``: its unit parsed, then bounded."""
    return (
        BeforeValidator(partial(parse_quantity, dimension)),
        AfterValidator(partial(check_quantity, dimension)),
    )


_LENGTH, _TIME, _SPEED, _ACCEL, _ANGLE, _RATE, _ANGULAR = (
    _quantity(d) for d in ("length", "time", "speed", "accel", "angle", "rate", "angular_speed")
)
Length = Annotated[float, _LENGTH[0], _LENGTH[1]]
Duration = Annotated[float, _TIME[0], _TIME[1]]
Speed = Annotated[float, _SPEED[0], _SPEED[1]]
Accel = Annotated[float, _ACCEL[0], _ACCEL[1]]
Angle = Annotated[float, _ANGLE[0], _ANGLE[1]]
Rate = Annotated[float, _RATE[0], _RATE[1]]
AngularSpeed = Annotated[float, _ANGULAR[0], _ANGULAR[1]]
Probability = Annotated[float, Field(ge=0.0, le=1.0)]
