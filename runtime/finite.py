"""Every number finite: a check for IR and other data that reach the engine from a file.

The compiler's models accept any float and JSON readers take ``NaN``/``Infinity``; a
non-finite number that reaches the physics engine aborts the process in C. Data loaded
from outside (an IR ``.json`` behaviour file, the modules an experiment ships to its
workers) is checked here first, naming the key of the first bad number.
"""

from __future__ import annotations

import math
from typing import Any

#: the largest magnitude a number in IR may have (times, distances, parameters)
MAX_MAGNITUDE = 1e9


def number_problems(data: Any, where: str = "") -> list[str]:
    """``key: message`` for every number in ``data`` (nested dicts, lists, tuples, or a
    pydantic model) that is not finite or exceeds :data:`MAX_MAGNITUDE`."""
    if hasattr(data, "model_dump"):
        data = data.model_dump(mode="python")
    out: list[str] = []
    stack: list[tuple[str, Any]] = [(where, data)]
    while stack:
        key, value = stack.pop()
        if isinstance(value, dict):
            stack.extend((f"{key}.{k}" if key else str(k), v) for k, v in value.items())
        elif isinstance(value, list | tuple):
            stack.extend((f"{key}[{i}]", v) for i, v in enumerate(value))
        elif isinstance(value, float):
            if not math.isfinite(value):
                out.append(f"{key or '(value)'}: must be a finite number, got {value!r}")
            elif abs(value) > MAX_MAGNITUDE:
                out.append(f"{key or '(value)'}: must lie within ±{MAX_MAGNITUDE:g}, got {value:g}")
        elif isinstance(value, int) and not isinstance(value, bool) and abs(value) > 2**63:
            out.append(f"{key or '(value)'}: too large an integer")
    return sorted(out)
