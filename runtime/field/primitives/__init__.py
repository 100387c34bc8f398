"""The field's primitive (basic) behaviours of thesis §7, by vocabulary name.

``PRIMITIVES`` maps each soccer-vocabulary primitive name to its class; the field's
:meth:`runtime.field.FieldWorld.make_primitive` instantiates them.
"""

from __future__ import annotations

from runtime.field.primitives.ball import AimAndPass, Dribble, aim_subgoal
from runtime.field.primitives.base import FieldPrimitive, RobotHandle
from runtime.field.primitives.intercept import Intercept, interception_point, interception_time
from runtime.field.primitives.motion import GetClose2Ball, GoHome, GoTo, StandBy, Wander
from runtime.field.primitives.reception import Receive, fit_track
from runtime.field.primitives.softpass import SoftPass, reverse_speed

PRIMITIVES: dict[str, type[FieldPrimitive]] = {
    cls.name: cls
    for cls in (StandBy, GoTo, GoHome, Wander, GetClose2Ball, Intercept, AimAndPass, Dribble)
} | {cls.name: cls for cls in (SoftPass, Receive)}  # beyond the thesis (issue 16)

__all__ = [
    "PRIMITIVES",
    "AimAndPass",
    "Dribble",
    "FieldPrimitive",
    "GetClose2Ball",
    "GoHome",
    "GoTo",
    "Intercept",
    "Receive",
    "RobotHandle",
    "SoftPass",
    "StandBy",
    "Wander",
    "aim_subgoal",
    "fit_track",
    "interception_point",
    "interception_time",
    "reverse_speed",
]
