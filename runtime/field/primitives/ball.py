"""Primitives with the ball: dribble and aimAndPass (thesis §7.2).

The dribble controller drives forward while turning at a limited rate, so the passive
springs keep the ball (turning on the spot would lose it). aimAndPass gives it the
subgoal of eq. 7.1 — the point at distance R from the robot in the target direction —
and kicks as soon as the believed heading is within ``aim_tolerance`` of the target.
"""

from __future__ import annotations

import math

from runtime.field.primitives.base import FieldPrimitive, Point, _wrap, as_point
from runtime.world import FAILURE, RUNNING, SUCCESS, Status


def aim_subgoal(
    pose: tuple[float, float, float], target: Point, radius: float
) -> tuple[Point, float]:
    """Eq. 7.1: the subgoal on the circle of ``radius`` around the robot in the target
    direction, and alpha, the angle from the robot's heading to the target."""
    x, y, h = pose
    bearing = math.atan2(target[1] - y, target[0] - x)
    alpha = _wrap(bearing - h)
    return (x + radius * math.cos(bearing), y + radius * math.sin(bearing)), alpha


class Dribble(FieldPrimitive):
    """Move with the ball to a target point; succeeds there, fails if the ball is lost."""

    name = "dribble"

    def initialise(self) -> None:
        super().initialise()
        self.uncontrolled_since: float | None = None

    def target(self) -> Point | None:
        return as_point(self.arg(0))

    def lost(self, now: float) -> bool:
        """The springs have not held the ball for a short while (0.3 s)."""
        if self.controlled():
            self.uncontrolled_since = None
            return False
        if self.uncontrolled_since is None:
            self.uncontrolled_since = now
        return now - self.uncontrolled_since >= 0.3

    def steer(self, goal: Point) -> None:
        c = self.handle.control
        x, y, h = self.pose()
        err = _wrap(math.atan2(goal[1] - y, goal[0] - x) - h)
        w = max(-c.dribble_turn_rate, min(c.dribble_turn_rate, c.heading_gain * err))
        v = c.dribble_speed * max(0.4, math.cos(err))
        self.handle.command(v, w)

    def tick(self, now: float) -> Status:
        target = self.target()
        if target is None or self.lost(now):
            return FAILURE
        x, y, _ = self.pose()
        if math.hypot(target[0] - x, target[1] - y) <= self.handle.control.goal_tolerance:
            self.handle.command(0.0, 0.0)
            return SUCCESS
        self.steer(target)
        return RUNNING


class AimAndPass(Dribble):
    """Turn with the ball towards the target (eq. 7.1 subgoal), kick when aligned.

    Succeeds once the ball is kicked; fails if the ball is lost before."""

    name = "aimAndPass"

    def initialise(self) -> None:
        super().initialise()
        self.turn_sign = 0.0

    def tick(self, now: float) -> Status:
        target = self.target()
        if target is None or self.lost(now):
            return FAILURE
        c = self.handle.control
        pose = self.pose()
        subgoal, alpha = aim_subgoal(pose, target, c.aim_radius)
        if self.turn_sign == 0.0:
            self.turn_sign = 1.0 if alpha >= 0 else -1.0
            self.turn_angle = abs(alpha)
        if abs(alpha) <= c.aim_tolerance:
            dist = math.hypot(target[0] - pose[0], target[1] - pose[1])
            speed = self.handle.kick_speed_for(dist)
            data = {
                "target": [round(target[0], 4), round(target[1], 4)],
                "turn": self.turn_sign,
                "turn_angle_deg": round(math.degrees(self.turn_angle), 2),
                "aim_time": round(now - (self.started_at or now), 4),
            }
            if self.handle.kick(target, speed, data):
                self.handle.command(0.0, 0.0)
                return SUCCESS
        self.steer(subgoal)
        return RUNNING
