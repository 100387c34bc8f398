"""Units of measure in ``.rb`` files: ``0.4s``, ``150ms``, ``0.5m``, ``30cm``, ``90deg``,
``1.2m/s``. Every quantity is converted to SI (s, m, rad, m/s) when lowered to the IR."""

from __future__ import annotations

import math
import re

from relbeh_dsl.ir_common import Dimension

#: unit suffix -> (dimension, factor to SI)
UNITS: dict[str, tuple[Dimension, float]] = {
    "s": (Dimension.TIME, 1.0),
    "ms": (Dimension.TIME, 1e-3),
    "min": (Dimension.TIME, 60.0),
    "m": (Dimension.LENGTH, 1.0),
    "cm": (Dimension.LENGTH, 1e-2),
    "mm": (Dimension.LENGTH, 1e-3),
    "rad": (Dimension.ANGLE, 1.0),
    "deg": (Dimension.ANGLE, math.pi / 180.0),
    "m/s": (Dimension.SPEED, 1.0),
    "cm/s": (Dimension.SPEED, 1e-2),
    "km/h": (Dimension.SPEED, 1 / 3.6),
}

#: type names usable in vocabulary declarations that denote a dimensioned number
DIMENSION_TYPES: dict[str, Dimension] = {
    "number": Dimension.NONE,
    "count": Dimension.NONE,
    "time": Dimension.TIME,
    "length": Dimension.LENGTH,
    "angle": Dimension.ANGLE,
    "speed": Dimension.SPEED,
}

#: the unit shown in messages for each dimension
EXAMPLE_UNIT = {
    Dimension.TIME: "s",
    Dimension.LENGTH: "m",
    Dimension.ANGLE: "deg",
    Dimension.SPEED: "m/s",
    Dimension.NONE: "",
}

_QTY = re.compile(r"(-?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?)(.*)")


def split_quantity(text: str) -> tuple[float, str | None]:
    """``'0.4s'`` -> ``(0.4, 's')``; ``'5'`` -> ``(5.0, None)``."""
    m = _QTY.fullmatch(text)
    if m is None:  # the lexer guarantees the shape; be safe anyway
        return float("nan"), text
    number, unit = m.groups()
    return float(number), (unit or None)


def to_si(value: float, unit: str | None) -> tuple[float, Dimension] | None:
    """Convert to SI; None for an unknown unit."""
    if unit is None:
        return value, Dimension.NONE
    known = UNITS.get(unit)
    if known is None:
        return None
    dim, factor = known
    return value * factor, dim
