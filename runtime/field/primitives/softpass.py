"""softPass (beyond the thesis, issue 16): a pass that arrives slowly from a fixed kick.

The thesis' kicker has one speed, 2.2 m/s (§9.2.1), and a ball meeting the receiver's
springs faster than 0.55 m/s bumps off (§9.2.2). The kick is fixed relative to the
robot, but the ball leaves with the robot's own velocity added (physics: ball velocity
= base velocity + kick). So softPass turns with the ball like aimAndPass (the dribble
turn of eq. 7.1), aligns on the spot, then *reverses the base* at the speed u for which
the ball, leaving at ``kick_speed - u`` and slowing at ``rolling_decel``, reaches the
target with ``arrival_speed``:

    kick_speed - u = sqrt(arrival_speed² + 2 · rolling_decel · distance)

and kicks once the base has had ``reverse_time`` to reach u. Only software: the kicker,
the springs and the sensing stay as the thesis had them. ``reverse_kick = false`` kicks
standing (then only the fine aim differs from aimAndPass); ``fine_aim = false`` kicks
while still turning, as aimAndPass does.
"""

from __future__ import annotations

import math

from runtime.field.primitives.ball import AimAndPass, aim_subgoal
from runtime.world import FAILURE, RUNNING, SUCCESS, Status


def reverse_speed(
    distance: float, kick: float, decel: float, arrival: float, limit: float
) -> float:
    """The reversing speed u (0 <= u <= limit) for which a kick of ``kick`` from a base
    moving back at u arrives ``distance`` away at ``arrival``."""
    leave = math.sqrt(arrival * arrival + 2.0 * decel * max(distance, 0.0))
    return max(0.0, min(limit, kick - leave))


class SoftPass(AimAndPass):
    """Turn with the ball towards the target, align, reverse, kick; success when kicked,
    failure when the ball is lost before."""

    name = "softPass"

    def initialise(self) -> None:
        super().initialise()
        self.phase = "turn"
        self.reverse_since: float | None = None

    def tick(self, now: float) -> Status:
        sw = self.handle.control.software
        if not sw.fine_aim and not sw.reverse_kick:
            return super().tick(now)  # the thesis' aimAndPass
        target = self.target()
        if target is None or self.lost(now):
            return FAILURE
        c = self.handle.control
        pose = self.pose()
        subgoal, alpha = aim_subgoal(pose, target, c.aim_radius)
        if self.turn_sign == 0.0:
            self.turn_sign = 1.0 if alpha >= 0 else -1.0
            self.turn_angle = abs(alpha)
        tolerance = sw.aim_tolerance if sw.fine_aim else c.aim_tolerance
        if self.phase == "turn":
            if abs(alpha) > max(c.aim_tolerance, 3 * tolerance):
                self.steer(subgoal)
                return RUNNING
            self.phase = "aim"
        # slow turn on the spot (the springs keep a ball at this rate)
        w = max(-0.4, min(0.4, c.heading_gain * alpha))
        # the ball's way: from our mouth to the receiver's front (a standoff at each end)
        dist = math.hypot(target[0] - pose[0], target[1] - pose[1]) - 2 * self.handle.standoff
        u = 0.0
        if sw.reverse_kick:
            u = reverse_speed(dist, sw.kick_speed, sw.rolling_decel, sw.arrival_speed, 0.85)
        if self.phase == "aim":
            self.handle.command(0.0, w)
            if abs(alpha) <= tolerance:
                self.phase = "reverse"
                self.reverse_since = now
            return RUNNING
        since = now if self.reverse_since is None else self.reverse_since
        ready = u == 0.0 or now - since >= sw.reverse_time
        if ready and abs(alpha) <= tolerance:
            data = {
                "target": [round(target[0], 4), round(target[1], 4)],
                "turn": self.turn_sign,
                "turn_angle_deg": round(math.degrees(self.turn_angle), 2),
                "aim_time": round(now - (self.started_at or now), 4),
                "reverse_speed": round(u, 4),
            }
            if self.handle.kick(target, None, data):
                self.handle.command(0.0, 0.0)
                return SUCCESS
        self.handle.command(-u, w)
        return RUNNING
