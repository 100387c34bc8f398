"""intercept (thesis §7.3.2): drive to the predicted interception point, every tick.

With the ball at ``b`` moving at ``v_b`` and the robot at ``r`` assumed to move in a
straight line at ``v'_r``, the meeting time solves |b - r + v_b t| = v'_r t (eq. 7.2-7.4),
whose roots are eq. 7.5::

    t = (v_bx d_x + v_by d_y ± sqrt(v'_r²(d_x²+d_y²) - (v_bx d_y - v_by d_x)²)) / (v'_r² - |v_b|²)

The smallest positive root is taken. Degenerate cases (§7.3.2): a still ball is its own
interception point; ``|v_b| = v'_r`` leaves a linear equation; with no positive root
(the ball is too fast) the robot keeps chasing the ball's position ``chase_horizon``
seconds ahead, because one bad velocity estimate must not make it give up.
"""

from __future__ import annotations

import math

from runtime.field.primitives.base import FieldPrimitive, Point
from runtime.world import RUNNING, Status


def interception_time(
    ball: Point, velocity: tuple[float, float], robot: Point, speed: float, still: float = 1e-6
) -> float | None:
    """Eq. 7.5: the smallest positive meeting time, or None when there is none.

    ``still`` is the ball speed below which the ball counts as not moving."""
    dx, dy = ball[0] - robot[0], ball[1] - robot[1]
    vbx, vby = velocity
    vb2 = vbx * vbx + vby * vby
    d2 = dx * dx + dy * dy
    if vb2 <= still * still:
        return math.sqrt(d2) / speed
    a = speed * speed - vb2
    dot = vbx * dx + vby * dy
    if abs(a) < 1e-9:  # |v_b| = v'_r: 2 (d . v_b) t + |d|² = 0
        if dot >= 0.0:
            return None
        return -d2 / (2.0 * dot)
    disc = speed * speed * d2 - (vbx * dy - vby * dx) ** 2
    if disc < 0.0:
        return None
    root = math.sqrt(disc)
    roots = sorted(((dot + root) / a, (dot - root) / a))
    return next((t for t in roots if t > 0.0), None)


def interception_point(
    ball: Point,
    velocity: tuple[float, float],
    robot: Point,
    speed: float,
    horizon: float,
    still: float = 1e-6,
) -> tuple[Point, str]:
    """The point to drive to and its kind: ``still``, ``intercept`` or ``chase``."""
    vbx, vby = velocity
    if vbx * vbx + vby * vby <= still * still:
        return ball, "still"
    t = interception_time(ball, velocity, robot, speed, still)
    if t is None:
        return (ball[0] + vbx * horizon, ball[1] + vby * horizon), "chase"
    return (ball[0] + vbx * t, ball[1] + vby * t), "intercept"


class Intercept(FieldPrimitive):
    """Guide the robot to the iteratively estimated interception point.

    Succeeds when the ball is controlled; fails when it is lost (out of sight for
    ``ball_lost_timeout``, or seen off the field)."""

    name = "intercept"

    def tick(self, now: float) -> Status:
        verdict = self.chase_status(now)
        if verdict is not None:
            return verdict
        ball = self.ball()
        if ball is None:
            return RUNNING
        c = self.handle.control
        x, y, h = pose = self.pose()
        vel = self.ball_velocity()
        point, kind = interception_point(
            ball, vel, (x, y), c.intercept_speed, c.chase_horizon, c.still_ball_speed
        )
        self.handle.record_intercept(now, point, kind)
        # arrive matching the ball's speed along our heading (never backwards, §9.2.2)
        along = vel[0] * math.cos(h) + vel[1] * math.sin(h)
        final = max(c.approach_speed, along)
        v, w = self.handle.navigator.drive(
            pose, point, self.handle.obstacles(), final_speed=final, standoff=self.handle.standoff
        )
        self.handle.command(v, w)
        return RUNNING
