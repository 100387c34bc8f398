"""Potential-field navigation for a non-holonomic (differential-drive) base.

After the controller the thesis builds on ([6], §7.3.1): the goal attracts with a unit
vector, obstacles (team mates, as the robot believes them) and the walls repel within a
range, and the resulting direction becomes a wheel command: turn towards it, drive
forward only as much as the heading error allows (``cos`` of the error, nothing when it
exceeds 90 degrees), slowing down near the goal to arrive with ``final_speed``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from runtime.field.config import ControlConfig, FieldGeometry, RobotPhysics


Pose = tuple[float, float, float]
Point = tuple[float, float]


def wrap(a: float) -> float:
    """Wrap an angle to [-pi, pi)."""
    return (a + math.pi) % (2 * math.pi) - math.pi


def heading_command(error: float, gain: float, max_rate: float) -> float:
    """A saturated proportional turn-rate command for a heading error."""
    return max(-max_rate, min(max_rate, gain * error))


class Navigator:
    """Potential-field controller bound to one robot's limits and the field geometry."""

    __slots__ = ("_hx", "_hy", "_k", "control", "geometry", "robot")

    def __init__(
        self, control: ControlConfig, robot: RobotPhysics, geometry: FieldGeometry
    ) -> None:
        self.control = control
        self.robot = robot
        self.geometry = geometry
        self._hx = geometry.length / 2 + geometry.wall_margin - robot.radius
        self._hy = geometry.width / 2 + geometry.wall_margin - robot.radius
        # the numbers read every tick, out of the models once
        self._k = (
            control.obstacle_range,
            control.obstacle_gain,
            robot.radius * 2,
            control.wall_range,
            control.heading_gain,
            control.arrive_distance,
            robot.max_speed,
            robot.max_turn_rate,
        )

    def direction(
        self, pose: Pose, goal: Point, obstacles: Iterable[Point]
    ) -> tuple[float, float, float]:
        """The potential-field direction (unit vector) and the distance to the goal."""
        x, y, _ = pose
        gx, gy = goal[0] - x, goal[1] - y
        dist = math.hypot(gx, gy)
        if dist < 1e-9:
            return (0.0, 0.0, 0.0)
        fx, fy = gx / dist, gy / dist
        rng, k, reach, wr = self._k[:4]
        for ox, oy in obstacles:
            dx, dy = x - ox, y - oy
            d = math.hypot(dx, dy) - reach
            if d < rng and dist > 0.3:
                d = max(d, 0.05)
                push = k * (1.0 / d - 1.0 / rng)
                n = math.hypot(dx, dy) or 1.0
                fx += push * dx / n
                fy += push * dy / n
        if self._hx - abs(x) < wr:
            fx -= math.copysign((wr - (self._hx - abs(x))) / wr, x)
        if self._hy - abs(y) < wr:
            fy -= math.copysign((wr - (self._hy - abs(y))) / wr, y)
        n = math.hypot(fx, fy) or 1.0
        return (fx / n, fy / n, dist)

    def drive(
        self,
        pose: Pose,
        goal: Point,
        obstacles: Iterable[Point] = (),
        max_speed: float | None = None,
        final_speed: float = 0.0,
        arrive: bool = True,
        standoff: float = 0.0,
    ) -> tuple[float, float]:
        """Wheel command (forward speed, turn rate) towards ``goal`` avoiding obstacles.

        ``standoff`` is subtracted from the distance for the arrival ramp (the robot's
        front meets a ball ``radius + ball radius`` before its centre would)."""
        fx, fy, dist = self.direction(pose, goal, obstacles)
        if dist == 0.0:
            return (0.0, 0.0)
        _, _, _, _, gain, arrive_distance, top_speed, max_turn = self._k
        vmax = top_speed if max_speed is None else max_speed
        error = wrap(math.atan2(fy, fx) - pose[2])
        w = heading_command(error, gain, max_turn)
        align = math.cos(error)
        if align <= 0.0:
            return (0.0, w)
        v = vmax * align
        gap = max(0.0, dist - standoff)
        if arrive and gap < arrive_distance:
            v = min(v, final_speed + (vmax - final_speed) * gap / arrive_distance)
        return (v, w)
