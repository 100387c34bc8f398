"""Moving primitives: standBy, goTo, goHome, wander, getClose2Ball (thesis §7.1, §7.3)."""

from __future__ import annotations

import math

from runtime.field.primitives.base import FieldPrimitive, Point, as_point
from runtime.world import FAILURE, RUNNING, SUCCESS, Status


class StandBy(FieldPrimitive):
    """Stay in place, turning to keep the front towards the ball. Never ends."""

    name = "standBy"

    def tick(self, now: float) -> Status:
        ball = self.ball()
        if ball is None:
            self.handle.command(0.0, 0.0)
        else:
            self.face(ball)
        return RUNNING


class GoTo(FieldPrimitive):
    """Navigate to a point, or a pose (x, y, heading): succeeds within
    ``goal_tolerance`` of the point and, for a pose, once turned to within 5 degrees of
    its heading."""

    name = "goTo"
    tolerance_key = "goal_tolerance"

    def initialise(self) -> None:
        super().initialise()
        self._tolerance = getattr(self.handle.control, self.tolerance_key)

    def target(self, goal: object) -> Point | None:
        """The point to go to, given the resolved argument ``goal``."""
        return as_point(goal)

    @staticmethod
    def heading(goal: object) -> float | None:
        """The heading to end with, given the resolved argument ``goal`` (a pose)."""
        if isinstance(goal, (tuple, list)) and len(goal) >= 3:
            return float(goal[2])
        return None

    def tick(self, now: float) -> Status:
        goal = self.arg(0)  # resolved once a tick (it may be a heuristic)
        target = self.target(goal)
        if target is None:
            return FAILURE
        x, y, h = pose = self.pose()
        if math.hypot(target[0] - x, target[1] - y) <= self._tolerance:
            want = self.heading(goal)
            err = 0.0 if want is None else (want - h + math.pi) % (2 * math.pi) - math.pi
            if abs(err) <= math.radians(5):
                self.handle.command(0.0, 0.0)
                return SUCCESS
            self.handle.command(0.0, max(-2.0, min(2.0, self.handle.control.heading_gain * err)))
            return RUNNING
        v, w = self.handle.navigator.drive(pose, target, self.handle.obstacles())
        self.handle.command(v, w)
        return RUNNING


class GoHome(GoTo):
    """goTo the robot's home position (``self.home``); succeeds within ``home_tolerance``."""

    name = "goHome"
    tolerance_key = "home_tolerance"

    def target(self, goal: object) -> Point | None:
        return as_point(self.bb.get("self.home"))


class Wander(FieldPrimitive):
    """Drive between random points on the field (the robot's own RNG). Never ends."""

    name = "wander"

    def initialise(self) -> None:
        super().initialise()
        self.goal: Point | None = None

    def tick(self, now: float) -> Status:
        x, y, _ = pose = self.pose()
        if self.goal is None or math.hypot(self.goal[0] - x, self.goal[1] - y) < 0.3:
            self.goal = self.handle.random_point()
        v, w = self.handle.navigator.drive(
            pose, self.goal, self.handle.obstacles(), max_speed=0.6, arrive=False
        )
        self.handle.command(v, w)
        return RUNNING


class GetClose2Ball(FieldPrimitive):
    """Drive straight to the observed ball, arriving slowly so the springs hold it.

    Succeeds when the ball is controlled; fails when it is lost (unseen for
    ``ball_lost_timeout`` or seen off the field)."""

    name = "getClose2Ball"

    def tick(self, now: float) -> Status:
        verdict = self.chase_status(now)
        if verdict is not None:
            return verdict
        ball = self.ball()
        if ball is None:  # momentarily unseen: hold course
            return RUNNING
        c = self.handle.control
        v, w = self.handle.navigator.drive(
            self.pose(),
            ball,
            self.handle.obstacles(),
            final_speed=c.approach_speed,
            standoff=self.handle.standoff,
        )
        self.handle.command(v, w)
        return RUNNING
