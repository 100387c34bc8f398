"""The field's primitive (basic) behaviours of thesis §7, by vocabulary name.

``PRIMITIVES`` maps each soccer-vocabulary primitive name to its class; the field's
:meth:`runtime.field.FieldWorld.make_primitive` instantiates them.
"""

from __future__ import annotations

from runtime.field.primitives.ball import AimAndPass, Dribble, aim_subgoal
from runtime.field.primitives.base import FieldPrimitive, RobotHandle
from runtime.field.primitives.intercept import Intercept, interception_point, interception_time
from runtime.field.primitives.motion import GetClose2Ball, GoHome, GoTo, StandBy, Wander

PRIMITIVES: dict[str, type[FieldPrimitive]] = {
    cls.name: cls
    for cls in (StandBy, GoTo, GoHome, Wander, GetClose2Ball, Intercept, AimAndPass, Dribble)
}

__all__ = [
    "PRIMITIVES",
    "AimAndPass",
    "Dribble",
    "FieldPrimitive",
    "GetClose2Ball",
    "GoHome",
    "GoTo",
    "Intercept",
    "RobotHandle",
    "StandBy",
    "Wander",
    "aim_subgoal",
    "interception_point",
    "interception_time",
]
