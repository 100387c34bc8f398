"""The simulated soccer field (pymunk): physics, sensing, and the World the engine drives.

Public surface: :class:`FieldWorld` (a :class:`runtime.world.World`), its set-up records
:class:`RobotSetup` and :class:`BallSetup`, the configuration models of
:mod:`runtime.field.config`, and :class:`BallEvent` (what happened to the ball).
"""

from runtime.field.config import (
    BallPhysics,
    CaptureConfig,
    ControlConfig,
    EstimationConfig,
    FieldGeometry,
    KickerConfig,
    NoiseConfig,
    PhysicsConfig,
    RobotPhysics,
)
from runtime.field.physics import BallEvent
from runtime.field.world import BallSetup, FieldWorld, InterceptPoint, RobotSetup

__all__ = [
    "BallEvent",
    "BallPhysics",
    "BallSetup",
    "CaptureConfig",
    "ControlConfig",
    "EstimationConfig",
    "FieldGeometry",
    "FieldWorld",
    "InterceptPoint",
    "KickerConfig",
    "NoiseConfig",
    "PhysicsConfig",
    "RobotPhysics",
    "RobotSetup",
]
