"""The simulated soccer field (pymunk): physics, sensing, and the World the engine drives.

Public surface: :class:`FieldWorld` (a :class:`runtime.world.World`), its set-up records
:class:`RobotSetup` and :class:`BallSetup`, the configuration models of
:mod:`runtime.field.config`, :class:`BallEvent` (what happened to the ball), and
:func:`runtime.field.run.run_scenario`. Names are imported lazily, so that the
primitives can use :mod:`runtime.field.config` without a circular import.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

_WHERE = {
    "BallPhysics": "config",
    "CaptureConfig": "config",
    "ControlConfig": "config",
    "EstimationConfig": "config",
    "FieldGeometry": "config",
    "KickerConfig": "config",
    "NoiseConfig": "config",
    "PhysicsConfig": "config",
    "RobotPhysics": "config",
    "BallEvent": "physics",
    "BallSetup": "world",
    "FieldWorld": "world",
    "InterceptPoint": "world",
    "RobotSetup": "world",
}

__all__ = sorted(_WHERE)


def __getattr__(name: str) -> Any:
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module 'runtime.field' has no attribute {name!r}")
    return getattr(import_module(f"runtime.field.{module}"), name)
