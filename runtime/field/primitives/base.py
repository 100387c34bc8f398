"""The common shape of the field primitives and the robot handle they act through.

A primitive reads only the robot's blackboard (its beliefs: noisy ball, phantom pose)
and acts only through its :class:`RobotHandle` (wheel command, kicker). Lifecycle as
:class:`runtime.world.Primitive`: ``initialise`` when selected, ``update`` every tick
returning a :class:`~runtime.world.Status`, ``terminate`` when deselected or ended.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from runtime.blackboard import Blackboard
from runtime.field.navigation import Navigator
from runtime.world import FAILURE, INVALID, RUNNING, SUCCESS, Status

if TYPE_CHECKING:
    from runtime.field.config import ControlConfig

Point = tuple[float, float]


class RobotHandle(Protocol):
    """What a primitive may do to and ask of its own robot (implemented by the field)."""

    id: str
    navigator: Navigator
    control: ControlConfig
    rng: np.random.Generator
    #: centre distance at which the robot's front meets the ball
    standoff: float

    def command(self, v: float, w: float) -> None: ...

    def kick(
        self, target: Point | None, speed: float | None = None, data: dict[str, Any] | None = None
    ) -> bool: ...

    def kick_speed_for(self, distance: float) -> float | None: ...

    def obstacles(self) -> list[Point]: ...

    def resolve(self, value: Any, blackboard: Blackboard) -> Any: ...

    def record_intercept(self, t: float, point: Point, kind: str) -> None: ...

    def in_field(self, point: Point) -> bool: ...

    def random_point(self) -> Point: ...


class FieldPrimitive:
    """Base class: holds the handle, the blackboard and the call's argument values."""

    name = "primitive"

    def __init__(
        self, handle: RobotHandle, blackboard: Blackboard, args: tuple[Any, ...] = ()
    ) -> None:
        self.handle = handle
        self.bb = blackboard
        #: the blackboard's entries, read directly by the belief helpers (every tick)
        self._data = blackboard._data
        self.args = args
        self.status = INVALID
        self.started_at: float | None = None

    def initialise(self) -> None:
        self.status = RUNNING
        self.started_at = None

    def update(self, now: float) -> Status:
        if self.started_at is None:
            self.started_at = now
        st = self.status
        if st is SUCCESS or st is FAILURE:
            self.handle.command(0.0, 0.0)
            return st
        self.status = st = self.tick(now)
        return st

    def tick(self, now: float) -> Status:
        raise NotImplementedError

    def terminate(self, status: Status) -> None:
        self.handle.command(0.0, 0.0)
        if self.status is RUNNING:
            self.status = status if status is not RUNNING else INVALID

    # -- belief helpers (``Blackboard.get`` spelt out on its entries)

    def arg(self, i: int) -> Any:
        return self.handle.resolve(self.args[i], self.bb) if i < len(self.args) else None

    def pose(self) -> tuple[float, float, float]:
        e = self._data.get("self.pose")
        return (0.0, 0.0, 0.0) if e is None else e[0]

    def ball(self) -> Point | None:
        data = self._data
        e = data.get("ball.visible")
        if e is None or not e[0]:
            return None
        e = data.get("ball.position")
        return None if e is None else e[0]

    def ball_velocity(self) -> tuple[float, float]:
        e = self._data.get("ball.velocity")
        return (0.0, 0.0) if e is None else e[0]

    def controlled(self) -> bool:
        e = self._data.get("ball.controlled")
        return e is not None and bool(e[0])

    def chase_status(self, now: float) -> Status | None:
        """The verdict every ball-chasing primitive shares: success (and stop) once the
        ball is controlled, failure once it is lost; None while the chase goes on."""
        if self.controlled():
            self.handle.command(0.0, 0.0)
            return SUCCESS
        if self.ball_lost(now):
            return FAILURE
        return None

    def ball_lost(self, now: float) -> bool:
        """The ball is out of play (the referee's ``ball.out``), has been out of sight
        for too long, or is seen off the field (§7.3.2: chase until it leaves)."""
        data = self._data
        e = data.get("ball.out")
        if e is not None and e[0]:
            return True
        entry = data.get("ball.position")  # (position, stamp)
        seen = self.started_at if entry is None else max(entry[1], self.started_at or 0.0)
        if now - (seen if seen is not None else now) > self.handle.control.ball_lost_timeout:
            return True
        pos = None if entry is None else entry[0]
        return pos is not None and not self.handle.in_field(pos)

    def face(self, point: Point) -> None:
        """Turn on the spot towards ``point``."""
        x, y, h = self.pose()
        err = _wrap(math.atan2(point[1] - y, point[0] - x) - h)
        c = self.handle.control
        self.handle.command(0.0, max(-3.0, min(3.0, c.heading_gain * err)))


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def as_point(value: Any) -> Point | None:
    """A resolved argument as an (x, y) point, or None."""
    if value is None:
        return None
    if isinstance(value, (tuple, list)) and len(value) >= 2:
        return (float(value[0]), float(value[1]))
    return None
