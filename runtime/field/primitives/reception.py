"""receive (beyond the thesis, issue 16): active reception of a pass by passive springs.

The thesis' intercept drives to the interception point and arrives at least at the
approach speed, never backwards (§9.2.2: "no negative speed for the robot is used.
When the ball is moving towards the robot, it is likely to bump"). receive instead

* **tracks** the ball robustly: a least-squares line through the observed positions of
  the last ``track_window`` seconds (the blackboard's ``ball.position`` with its frame
  stamp), its velocity corrected for the rolling deceleration over half the window
  (the fit gives the velocity at the window's middle), rather than the five-frame NA
  estimate that noise makes jump (Fig 9.2);
* **gets onto the ball's path** when the predicted path misses its front (the
  potential-field controller to the foot of the robot on that path);
* **faces the ball and sets the closing speed**: the springs hold a ball that meets
  them slower than 0.55 m/s, so the robot moves at ``closing_speed - v_toward`` along
  its heading (backwards when the ball comes faster than ``closing_speed``);
* **settles**: once the springs hold the ball it stops and succeeds only after
  ``settle`` seconds of holding (a ball that bounces out is received again).

``active_reception = false`` makes it the thesis' intercept; ``settle_ball = false``
succeeds at the first capture, as intercept does.
"""

from __future__ import annotations

import math
from collections import deque

from runtime.field.primitives.base import FieldPrimitive, Point, _wrap
from runtime.field.primitives.intercept import Intercept
from runtime.world import FAILURE, RUNNING, SUCCESS, Status

Track = tuple[float, float, float]  # (stamp, x, y)


def fit_track(
    samples: list[Track] | deque[Track], decel: float
) -> tuple[Point, tuple[float, float]] | None:
    """Least-squares line through (t, x, y) samples: the position at the last sample's
    time and the velocity there (the fit's velocity, slowed by ``decel`` over the time
    from the window's middle to its end). None with fewer than three samples."""
    n = len(samples)
    if n < 3:
        return None
    t_mean = sum(s[0] for s in samples) / n
    x_mean = sum(s[1] for s in samples) / n
    y_mean = sum(s[2] for s in samples) / n
    stt = sum((s[0] - t_mean) ** 2 for s in samples)
    if stt <= 1e-12:
        return None
    vx = sum((s[0] - t_mean) * (s[1] - x_mean) for s in samples) / stt
    vy = sum((s[0] - t_mean) * (s[2] - y_mean) for s in samples) / stt
    t_end = samples[-1][0]
    dt = t_end - t_mean
    pos = (x_mean + vx * dt, y_mean + vy * dt)
    speed = math.hypot(vx, vy)
    if speed > 1e-9:
        slower = max(0.0, speed - decel * dt) / speed
        vx, vy = vx * slower, vy * slower
    return pos, (vx, vy)


class Receive(FieldPrimitive):
    """Receive the ball in the springs; success once held ``settle`` s, failure when
    the ball is lost (out of play, unseen for ``ball_lost_timeout``, seen off the field)."""

    name = "receive"

    def initialise(self) -> None:
        super().initialise()
        self.track: deque[Track] = deque()
        self.held_since: float | None = None
        self.moving_to_path = False
        self.fallback: Intercept | None = None

    def tick(self, now: float) -> Status:
        sw = self.handle.control.software
        if not sw.active_reception:
            return self._intercept(now, sw.settle_ball)
        if self.controlled():
            return self._settle(now, sw.settle_ball)
        self.held_since = None
        if self.ball_lost(now):
            return FAILURE
        ball = self.ball()
        if ball is None:
            self.handle.command(0.0, 0.0)
            return RUNNING
        est = self._estimate(now, sw.track_window, sw.rolling_decel)
        if est is None:
            self.face(ball)
            return RUNNING
        pos, vel = est
        self.handle.command(*self._command(pos, vel, sw))
        return RUNNING

    # -- the pieces

    def _settle(self, now: float, settle: bool) -> Status:
        self.handle.command(0.0, 0.0)
        if not settle:
            return SUCCESS
        if self.held_since is None:
            self.held_since = now
        if now - self.held_since >= self.handle.control.software.settle - 1e-9:
            return SUCCESS
        return RUNNING

    def _intercept(self, now: float, settle: bool) -> Status:
        """The thesis' intercept (with the settle rule when it is on)."""
        if self.controlled():
            return self._settle(now, settle)
        self.held_since = None
        if self.fallback is None:
            self.fallback = Intercept(self.handle, self.bb, self.args)
            self.fallback.initialise()
        status = self.fallback.update(now)
        if status is SUCCESS:  # controlled this tick: settle from the next
            self.fallback = None
            return self._settle(now, settle)
        return status

    def _estimate(self, now: float, window: float, decel: float):
        entry = self.bb.entry("ball.position")
        if entry is None:
            return None
        stamp = entry.stamp
        if not self.track or stamp > self.track[-1][0] + 1e-9:
            self.track.append((stamp, entry.value[0], entry.value[1]))
        while self.track and self.track[0][0] < stamp - window:
            self.track.popleft()
        return fit_track(self.track, decel)

    def _command(self, ball: Point, vel: tuple[float, float], sw) -> tuple[float, float]:
        c = self.handle.control
        x, y, h = pose = self.pose()
        speed = math.hypot(vel[0], vel[1])
        standoff = self.handle.standoff
        rx, ry = x - ball[0], y - ball[1]
        dist = math.hypot(rx, ry)
        if speed < 0.15:  # slow or still: go and take it, slowly
            return self.handle.navigator.drive(
                pose, ball, self.handle.obstacles(), final_speed=c.approach_speed, standoff=standoff
            )
        ux, uy = vel[0] / speed, vel[1] / speed
        along = rx * ux + ry * uy  # how far ahead of the ball the robot stands on its path
        if along <= 0.0:  # the ball has passed: take it from behind
            return self.handle.navigator.drive(
                pose, ball, self.handle.obstacles(), final_speed=c.approach_speed, standoff=standoff
            )
        # the foot of the robot on the ball's path; how far the path misses the robot
        # (along the path the closing speed below does the work, also for a ball that
        # stops short)
        wait = (ball[0] + ux * along, ball[1] + uy * along)
        lateral = math.hypot(x - wait[0], y - wait[1])
        if lateral > (0.05 if self.moving_to_path else 0.12) and dist > standoff + 0.5:
            self.moving_to_path = True
            v, w = self.handle.navigator.drive(pose, wait, self.handle.obstacles(), final_speed=0.0)
            return (v, w)
        self.moving_to_path = False
        # face the ball and set the closing speed along the heading
        err = _wrap(math.atan2(ball[1] - y, ball[0] - x) - h)
        w = max(-3.0, min(3.0, c.heading_gain * err))
        toward = (vel[0] * rx + vel[1] * ry) / (dist or 1.0)  # ball speed towards us
        v = sw.closing_speed - toward
        if dist > standoff + 1.5:  # far yet: only back off what it will not lose
            v = min(0.0, v)
        v = max(-0.9, min(c.approach_speed, v)) * max(0.0, math.cos(err))
        return (v, w)
