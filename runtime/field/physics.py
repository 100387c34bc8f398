"""The pymunk side of the field: walls, goals, differential-drive robots, ball, kicker.

Robots are driven top-down through a kinematic *control body* (pymunk's tank example):
a pivot joint with ``max_bias = 0`` makes the robot's velocity follow the control body's,
with at most ``mass * max_accel`` of force (the acceleration limit), and a gear joint
does the same for the turn rate. The control body's velocity is set along the robot's
current heading every physics step, so the base never slides sideways (non-holonomic).

The ball rolls with a constant deceleration. Passive springs at the robot's front hold
it (a pivot joint of limited force) when it arrives slower than the capture threshold
and bump it away otherwise (§9.2.2). The kicker gives the ball one speed (§9.2.1).
Everything that happens to the ball is appended to :attr:`Physics.events`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import pymunk

if TYPE_CHECKING:
    from runtime.field.config import FieldGeometry, PhysicsConfig


ROBOT, BALL, WALL = 1, 2, 3

try:  # pymunk's own cffi functions: the properties call these behind two Python layers
    from pymunk._chipmunk import lib as _lib

    _NEEDED = (
        "cpBodyGetAngle",
        "cpBodySetVelocity",
        "cpSpaceStep",
        "cpBodyGetPosition",
        "cpBodyGetVelocity",
        "cpBodyGetAngularVelocity",
    )
    if not all(hasattr(_lib, f) for f in _NEEDED):
        _lib = None
except ImportError:  # pragma: no cover - another pymunk build
    _lib = None


@dataclass(slots=True)
class Robot:
    """One robot's bodies, joints and current wheel command (forward speed, turn rate)."""

    id: str
    body: pymunk.Body
    control: pymunk.Body
    shape: pymunk.Circle
    v_cmd: float = 0.0
    w_cmd: float = 0.0
    kick_cooldown_until: float = -1.0
    moving: bool = False
    body_ptr: Any = None  # pymunk's cffi handles of body and control (fast path)
    control_ptr: Any = None


@dataclass(frozen=True, slots=True)
class BallEvent:
    """Something that happened to the ball: ``kicked``, ``captured``, ``bumped``,
    ``lost`` (slipped out of the springs), ``out`` (left the field) or ``goal``."""

    t: float
    kind: str
    robot: str | None
    x: float
    y: float
    data: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        return {
            "t": round(self.t, 4),
            "kind": self.kind,
            "robot": self.robot,
            "x": round(self.x, 4),
            "y": round(self.y, 4),
            **self.data,
        }


class Physics:
    """The pymunk space of one simulation (never shared)."""

    def __init__(
        self,
        geometry: FieldGeometry,
        config: PhysicsConfig,
        robots: list[tuple[str, tuple[float, float, float]]],
        ball_position: tuple[float, float],
        ball_velocity: tuple[float, float] = (0.0, 0.0),
        uniform: Callable[[], float] | None = None,
    ) -> None:
        self.geometry = geometry
        #: uniform [0, 1) draws for the springs' random slip (None: no slip)
        self._uniform = uniform
        self.config = config
        self.dt = 1.0 / config.rate
        self.t = 0.0
        self.events: list[BallEvent] = []
        space = pymunk.Space()
        space.gravity = (0.0, 0.0)
        space.damping = 1.0
        self.space = space
        self._build_walls()
        rp = config.robot
        self.robots: dict[str, Robot] = {}
        for rid, (x, y, heading) in robots:
            self.robots[rid] = self._add_robot(rid, x, y, heading, rp)
        self._robot_list = list(self.robots.values())
        bp = config.ball
        self.ball = pymunk.Body(bp.mass, pymunk.moment_for_circle(bp.mass, 0, bp.radius))
        self.ball.position = ball_position
        self.ball.velocity = ball_velocity
        shape = pymunk.Circle(self.ball, bp.radius)
        shape.collision_type = BALL
        shape.elasticity = bp.wall_restitution
        shape.friction = 0.1
        # rolling resistance: a velocity-matching pivot to the ground with a force cap
        # gives a constant deceleration without any per-step Python
        rolling = pymunk.PivotJoint(space.static_body, self.ball, (0, 0), (0, 0))
        rolling.max_bias = 0.0
        rolling.max_force = bp.mass * bp.rolling_decel
        space.add(self.ball, shape, rolling)
        self._ball_ptr = self.ball._body if _lib is not None else None
        self._body_ptrs = (
            (*(r.body_ptr for r in self._robot_list), self._ball_ptr) if _lib is not None else ()
        )
        self._limits = (rp.max_speed, rp.max_turn_rate)
        self._sub = config.substeps
        self._half_dt = self.dt / 2
        self._steps = 0
        self._h = self.dt / config.substeps
        self._out_x = geometry.length / 2 + bp.radius
        self._out_y = geometry.width / 2 + bp.radius
        self._mouth = rp.radius + bp.radius + 0.003
        self.holder: str | None = None
        self._hold: pymunk.PivotJoint | None = None
        self._pending_capture: str | None = None
        self._anchor = (self._mouth, 0.0)
        self._out = not geometry.inside(*ball_position, margin=-bp.radius)
        self._last_kick: tuple[str, float] | None = None
        space.on_collision(ROBOT, BALL, begin=self._robot_ball_begin)

    # ------------------------------------------------------------------ building

    def _build_walls(self) -> None:
        g = self.geometry
        hx, hy = g.length / 2 + g.wall_margin, g.width / 2 + g.wall_margin
        corners = [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)]
        segments = [(corners[i], corners[(i + 1) % 4]) for i in range(4)]
        gx, gy = g.length / 2, g.goal_width / 2
        depth = min(g.goal_depth, g.wall_margin)
        for s in (-1.0, 1.0):  # goal sides and back, open towards the field
            back = s * (gx + depth)
            segments += [
                ((s * gx, gy), (back, gy)),
                ((s * gx, -gy), (back, -gy)),
                ((back, -gy), (back, gy)),
            ]
        body = self.space.static_body
        for a, b in segments:
            seg = pymunk.Segment(body, a, b, 0.02)
            seg.elasticity = 1.0
            seg.friction = 0.3
            seg.collision_type = WALL
            self.space.add(seg)

    def _add_robot(self, rid: str, x: float, y: float, heading: float, rp) -> Robot:
        moment = pymunk.moment_for_circle(rp.mass, 0, rp.radius)
        body = pymunk.Body(rp.mass, moment)
        body.position = (x, y)
        body.angle = heading
        shape = pymunk.Circle(body, rp.radius)
        shape.collision_type = ROBOT
        shape.elasticity = 0.3
        shape.friction = 0.4
        control = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        control.position = (x, y)
        pivot = pymunk.PivotJoint(control, body, (0, 0), (0, 0))
        pivot.max_bias = 0.0
        pivot.max_force = rp.mass * rp.max_accel
        gear = pymunk.GearJoint(control, body, 0.0, 1.0)
        gear.error_bias = 0.0
        gear.max_bias = 0.0
        gear.max_force = moment * rp.max_angular_accel
        self.space.add(body, shape, control, pivot, gear)
        robot = Robot(rid, body, control, shape)
        if _lib is not None:
            robot.body_ptr, robot.control_ptr = body._body, control._body
        return robot

    def ball_position(self) -> tuple[float, float]:
        """Where the ball is (what ``ball.position`` gives, without the Vec2d)."""
        if self._ball_ptr is not None:
            p = _lib.cpBodyGetPosition(self._ball_ptr)
            return (p.x, p.y)
        x, y = self.ball.position
        return (x, y)

    @staticmethod
    def read_body(body: pymunk.Body) -> tuple[float, float, float, float, float, float]:
        """(x, y, angle, vx, vy, angular velocity) of a body, read in one go."""
        if _lib is not None:
            ptr = body._body
            p = _lib.cpBodyGetPosition(ptr)
            v = _lib.cpBodyGetVelocity(ptr)
            return (
                p.x,
                p.y,
                _lib.cpBodyGetAngle(ptr),
                v.x,
                v.y,
                _lib.cpBodyGetAngularVelocity(ptr),
            )
        (x, y), (vx, vy) = body.position, body.velocity
        return (x, y, body.angle, vx, vy, body.angular_velocity)

    def read_all(self) -> list[tuple[float, float, float, float, float, float]]:
        """:meth:`read_body` of every robot (in :attr:`robots` order), then the ball's."""
        if _lib is None:
            return [self.read_body(b) for b in (*(r.body for r in self._robot_list), self.ball)]
        pos, vel = _lib.cpBodyGetPosition, _lib.cpBodyGetVelocity
        angle, spin = _lib.cpBodyGetAngle, _lib.cpBodyGetAngularVelocity
        out = []
        for ptr in self._body_ptrs:
            p = pos(ptr)
            v = vel(ptr)
            out.append((p.x, p.y, angle(ptr), v.x, v.y, spin(ptr)))
        return out

    # ------------------------------------------------------------------ commands

    def command(self, rid: str, v: float, w: float) -> None:
        """Set the wheel command of ``rid``: forward speed (m/s) and turn rate (rad/s),
        clipped to the robot's limits."""
        vmax, wmax = self._limits
        r = self.robots[rid]
        # max(-vmax, min(vmax, v)) spelt out (the builtins cost more than the rest here)
        v = v if v < vmax else vmax
        r.v_cmd = v if v > -vmax else -vmax
        w = w if w < wmax else wmax
        w = w if w > -wmax else -wmax
        last = r.w_cmd
        r.w_cmd = w
        # the control body keeps its turn rate until told otherwise (it is kinematic:
        # nothing else sets it), so an unchanged command need not reach pymunk; a zero
        # is resent unless its sign is the same too
        if w == last and (w != 0.0 or math.copysign(1.0, w) == math.copysign(1.0, last)):
            return
        if r.control_ptr is not None:  # what the property setter calls
            _lib.cpBodySetAngularVelocity(r.control_ptr, w)
        else:
            r.control.angular_velocity = w

    def can_kick(self, rid: str) -> bool:
        """Whether the ball lies against ``rid``'s kicker plate (held or touching)."""
        if self.holder == rid:
            return True
        body = self.robots[rid].body
        dx, dy = self.ball.position - body.position
        dist = math.hypot(dx, dy)
        if dist > self._mouth + self.config.kicker.reach:
            return False
        rel = _wrap(math.atan2(dy, dx) - body.angle)
        return abs(rel) <= self.config.capture.mouth_half_angle

    def kick(
        self,
        rid: str,
        speed: float | None = None,
        jitter: float = 0.0,
        data: dict[str, Any] | None = None,
    ) -> bool:
        """Fire ``rid``'s kicker. The speed is the kicker's fixed speed unless the
        kicker is ``controlled`` and ``speed`` is given. Returns whether the ball went."""
        if not self.can_kick(rid):
            return False
        kc = self.config.kicker
        v = (
            kc.speed
            if speed is None or not kc.controlled
            else max(kc.min_speed, min(kc.max_speed, speed))
        )
        if self.holder is not None:
            self._release(event=None)
        r = self.robots[rid]
        heading = r.body.angle + jitter
        rv = r.body.velocity
        self.ball.velocity = (rv.x + v * math.cos(heading), rv.y + v * math.sin(heading))
        r.kick_cooldown_until = self.t + 0.3
        self._last_kick = (rid, self.t)
        bx, by = self.ball.position
        self.events.append(
            BallEvent(
                self.t,
                "kicked",
                rid,
                bx,
                by,
                {"speed": round(v, 4), "direction": round(_wrap(heading), 6), **(data or {})},
            )
        )
        return True

    # ------------------------------------------------------------------ stepping

    def step(self) -> None:
        """One fixed physics step of ``1/rate`` seconds (with the configured substeps)."""
        self.advance(1)

    def advance(self, steps: int) -> None:
        """``steps`` fixed physics steps (the hot loop: locals hoisted on purpose).

        The commands cannot change during the call (primitives act between calls), so
        the robots to drive are listed once: the moving ones every step, one that was
        told to stop once more (its control body then rests at the zero velocity)."""
        if steps <= 0:
            return
        robots = self._robot_list
        half, h, sub, dt = self._half_dt, self._h, self._sub, self.dt
        cos, sin = math.cos, math.sin
        lib = _lib
        driven = [r for r in robots if r.v_cmd != 0.0 or r.moving]
        for r in driven:
            r.moving = r.v_cmd != 0.0
        if lib is None:
            self._advance_public(steps, driven)
            return
        # the calls the public properties make, minus two layers
        get_angle, set_velocity = lib.cpBodyGetAngle, lib.cpBodySetVelocity
        space_step, space = lib.cpSpaceStep, self.space._space
        if sub != 1:
            one_step = space_step

            def space_step(space: Any, h: float) -> None:
                for _ in range(sub):
                    one_step(space, h)

        drive = [(r.body_ptr, r.control_ptr, r.v_cmd, r.w_cmd * half) for r in driven]
        later = [d for d in drive if d[2] != 0.0]
        n = self._steps
        for _ in range(steps):
            for body, control, v, turn in drive:
                a = get_angle(body) + turn  # mid-step heading
                set_velocity(control, (v * cos(a), v * sin(a)))
            drive = later
            space_step(space, h)
            self.t += dt
            if self._pending_capture is not None:
                self._capture(self._pending_capture)
            n += 1
            if not n & 3:  # springs and field lines at 25 Hz: precise enough
                self._steps = n
                self._checks()
        self._steps = n

    def _advance_public(self, steps: int, driven: list[Robot]) -> None:
        """:meth:`advance` through pymunk's public properties (another pymunk build)."""
        half, h, sub, dt = self._half_dt, self._h, self._sub, self.dt
        cos, sin = math.cos, math.sin
        for i in range(steps):
            for r in driven if i == 0 else [r for r in driven if r.v_cmd != 0.0]:
                v = r.v_cmd
                a = r.body.angle + r.w_cmd * half
                r.control.velocity = (v * cos(a), v * sin(a))
            for _ in range(sub):
                self.space.step(h)
            self.t += dt
            if self._pending_capture is not None:
                self._capture(self._pending_capture)
            self._steps += 1
            if self._steps % 4 == 0:
                self._checks()

    def _checks(self) -> None:
        if self.holder is not None:
            self._check_hold(self.holder)
        if self._ball_ptr is not None:
            p = _lib.cpBodyGetPosition(self._ball_ptr)
            bx, by = p.x, p.y
        else:
            bx, by = self.ball.position
        out = bx > self._out_x or bx < -self._out_x or by > self._out_y or by < -self._out_y
        if out != self._out:
            self._ball_out(out, bx, by)

    # ------------------------------------------------------------------ ball control

    def _robot_ball_begin(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        rshape, _ = arbiter.shapes
        rid = next((r.id for r in self._robot_list if r.shape is rshape), None)
        if rid is None or self.holder == rid:
            return
        r = self.robots[rid]
        body, ball = r.body, self.ball
        dx, dy = ball.position - body.position
        dist = math.hypot(dx, dy) or 1e-9
        nx, ny = dx / dist, dy / dist
        rel_angle = _wrap(math.atan2(dy, dx) - body.angle)
        # velocity of the robot's surface point at the contact, then the closing speed
        w = body.angular_velocity
        sx = body.velocity.x - w * dy
        sy = body.velocity.y + w * dx
        closing = -((ball.velocity.x - sx) * nx + (ball.velocity.y - sy) * ny)
        cap = self.config.capture
        front = abs(rel_angle) <= cap.mouth_half_angle
        bx, by = ball.position
        if (
            front
            and self.holder is None
            and self.t >= r.kick_cooldown_until
            and (closing < cap.speed_threshold or cap.ideal)
        ):
            self._pending_capture = rid
            return
        if front:
            arbiter.restitution = cap.bump_restitution
        if (front and closing >= cap.speed_threshold) or closing > 0.2:
            self.events.append(
                BallEvent(
                    self.t, "bumped", rid, bx, by, {"speed": round(closing, 4), "front": front}
                )
            )

    def hold(self, rid: str) -> None:
        """Put the ball in ``rid``'s springs (a scenario starting with the ball held)."""
        body = self.robots[rid].body
        a = body.angle
        self.ball.position = (
            body.position.x + self._mouth * math.cos(a),
            body.position.y + self._mouth * math.sin(a),
        )
        self.ball.velocity = body.velocity
        self._capture(rid, event=False)

    def _capture(self, rid: str, event: bool = True) -> None:
        """Hold the ball where it met the springs (a pivot of limited force)."""
        self._pending_capture = None
        if self.holder is not None:
            return
        body = self.robots[rid].body
        lx, ly = body.world_to_local(self.ball.position)
        n = math.hypot(lx, ly) or 1.0
        self._anchor = (lx * self._mouth / n, ly * self._mouth / n)
        joint = pymunk.PivotJoint(body, self.ball, self._anchor, (0.0, 0.0))
        joint.max_force = self.config.capture.hold_force
        joint.collide_bodies = False
        self.space.add(joint)
        self._hold, self.holder = joint, rid
        if event:
            bx, by = self.ball.position
            self.events.append(BallEvent(self.t, "captured", rid, bx, by))

    def _check_hold(self, holder: str) -> None:
        r = self.robots[holder]
        body = r.body
        if r.body_ptr is not None:  # what local_to_world and the properties call
            m = _lib.cpBodyLocalToWorld(r.body_ptr, self._anchor)
            mx, my = m.x, m.y
            w = _lib.cpBodyGetAngularVelocity(r.body_ptr)
        else:
            mx, my = body.local_to_world(self._anchor)
            w = body.angular_velocity
        bx, by = self.ball_position()
        cap = self.config.capture
        if math.hypot(bx - mx, by - my) > cap.release_distance:
            self._release(event="lost")
            return
        # the springs cannot hold the ball actively: turning with it, it may roll out
        if cap.slip_per_radian > 0.0 and self._uniform is not None and not cap.ideal:
            turned = abs(w) * 4 * self.dt  # checked every 4 steps
            if turned > 0.0 and self._uniform() < -math.expm1(-cap.slip_per_radian * turned):
                rid = holder
                self._release(event="lost")
                # it leaves sideways, away from the turn, with the mouth's speed
                w = body.angular_velocity
                a = body.angle - math.copysign(math.pi / 2, w)
                vx, vy = self.ball.velocity
                s = 0.3 + abs(w) * self._mouth
                self.ball.velocity = (vx + s * math.cos(a), vy + s * math.sin(a))
                self.robots[rid].kick_cooldown_until = self.t + 0.3

    def _release(self, event: str | None) -> None:
        if self._hold is not None:
            self.space.remove(self._hold)
        rid, self._hold, self.holder = self.holder, None, None
        if event:
            bx, by = self.ball.position
            self.events.append(BallEvent(self.t, event, rid, bx, by))

    def _ball_out(self, out: bool, bx: float, by: float) -> None:
        if out:
            kind = (
                "goal"
                if abs(by) < self.geometry.goal_width / 2 and abs(bx) > self._out_x
                else "out"
            )
            self.events.append(BallEvent(self.t, kind, None, bx, by))
        self._out = out

    @property
    def ball_out(self) -> bool:
        return self._out


def _wrap(a: float) -> float:
    """Wrap an angle to (-pi, pi]."""
    return (a + math.pi) % (2 * math.pi) - math.pi
