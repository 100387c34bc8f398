"""The simulated soccer field as a :class:`runtime.world.World`.

:class:`FieldWorld` owns one pymunk space (:mod:`runtime.field.physics`), one sensor per
robot (:mod:`runtime.field.sensing`) and the RNG streams spawned from one seed. Each
decision tick the engine calls :meth:`observe` for every robot (which writes the soccer
vocabulary's blackboard keys), lets the primitives command the wheels and kicker, then
calls :meth:`advance`. What happened to the ball is in :attr:`events`; the intercept
points computed by the robots are in :attr:`intercepts`; :meth:`outcome` sums it up.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial
from typing import TYPE_CHECKING, Any

import numpy as np

from runtime.blackboard import Blackboard, peer_key
from runtime.field import heuristics, pass_planning, scenario_plain, team_play
from runtime.field.navigation import Navigator
from runtime.field.physics import BallEvent, Physics
from runtime.field.primitives import PRIMITIVES, FieldPrimitive
from runtime.field.sensing import NoiseStream, Sensor, Truth

if TYPE_CHECKING:
    from relbeh_dsl.ir import PrimitiveCall
    from runtime.field.config import (
        ControlConfig,
        EstimationConfig,
        FieldGeometry,
        NoiseConfig,
        PhysicsConfig,
    )

Point = tuple[float, float]

_new_truth = tuple.__new__  # a Truth from read_body's tuple, no Python-level __new__

#: The global blackboard variable carrying a robot's believed position to team mates.
TEAM_POSE_KEY = "team.pose"

#: the keys :meth:`FieldWorld.observe` writes in bulk every tick (besides ``team.pose``)
OBSERVED_KEYS = frozenset(
    {
        "ball.controlled",
        "ball.distance",
        "ball.kicked",
        "ball.moving",
        "ball.out",
        "ball.position",
        "ball.speed",
        "ball.velocity",
        "ball.visible",
        "self.at_home",
        "self.heading",
        "self.home",
        "self.on_own_half",
        "self.pose",
        "self.position",
        "team.closest_to_ball",
        "team.positions",
    }
)


@dataclass(frozen=True, slots=True)
class RobotSetup:
    """A robot at the start: identity, team, player role, pose (x, y, heading), home."""

    id: str
    team: str
    player_role: str
    pose: tuple[float, float, float]
    home: Point | None = None


@dataclass(frozen=True, slots=True)
class BallSetup:
    """The ball at the start: position and velocity, or held by a robot's springs."""

    position: Point = (0.0, 0.0)
    velocity: Point = (0.0, 0.0)
    held_by: str | None = None


_NO_BALL = BallSetup()
#: the defaults of the scenario sections (the plain models: no pydantic on the run path)
_DEFAULTS: dict[str, Any] = {
    "geometry": scenario_plain.FieldGeometry(),
    "physics": scenario_plain.PhysicsConfig(),
    "noise": scenario_plain.NoiseConfig(),
    "estimation": scenario_plain.EstimationConfig(),
    "control": scenario_plain.ControlConfig(),
}


@dataclass(frozen=True, slots=True)
class InterceptPoint:
    """An interception point a robot computed (eq. 7.5) and drove to."""

    t: float
    robot: str
    x: float
    y: float
    kind: str  # "intercept", "chase" or "still"


class _Handle:
    """The :class:`runtime.field.primitives.RobotHandle` of one robot on this field."""

    def __init__(self, world: FieldWorld, setup: RobotSetup, rng: np.random.Generator) -> None:
        self.world = world
        self.id = setup.id
        self.team = setup.team
        self.rng = rng
        self.control = world.control
        self.navigator = Navigator(world.control, world.physics_config.robot, world.geometry)
        self.standoff = world.physics_config.robot.radius + world.physics_config.ball.radius
        self.blackboard: Blackboard | None = None
        self._physics = world.physics
        g = world.geometry
        self._in_field = (g.length / 2 - -0.15, g.width / 2 - -0.15)
        #: ``command(v, w)``: the wheel command, straight to the physics (a primitive
        #: sends one every tick, so no method in between)
        self.command: Callable[[float, float], None] = partial(world.physics.command, setup.id)

    def kick(
        self, target: Point | None, speed: float | None = None, data: dict[str, Any] | None = None
    ) -> bool:
        return self.world._kick(self.id, target, speed, data or {})

    def kick_speed_for(self, distance: float) -> float | None:
        kc = self.world.physics_config.kicker
        if not kc.controlled:
            return None
        decel = self.world.physics_config.ball.rolling_decel
        return math.sqrt(kc.arrival_speed**2 + 2.0 * decel * distance)

    def obstacles(self) -> list[Point]:
        bb = self.blackboard
        if bb is None:
            return []
        team = bb.get("team.positions") or {}
        return [p for rid, p in team.items() if rid != self.id]

    def resolve(self, value: Any, blackboard: Blackboard) -> Any:
        return self.world.resolve(self.id, value, blackboard)

    def record_intercept(self, t: float, point: Point, kind: str) -> None:
        self.world.intercepts.append(InterceptPoint(t, self.id, point[0], point[1], kind))

    def in_field(self, point: Point) -> bool:
        # geometry.inside(x, y, margin=-0.15) with the bounds computed once
        hx, hy = self._in_field
        return abs(point[0]) <= hx and abs(point[1]) <= hy

    def random_point(self) -> Point:
        g = self.world.geometry
        r = self.control.wander_radius
        x, y = self.blackboard.get("self.position", (0.0, 0.0)) if self.blackboard else (0.0, 0.0)
        px = _clip(x + self.rng.uniform(-r, r), -g.length / 2 + 0.4, g.length / 2 - 0.4)
        py = _clip(y + self.rng.uniform(-r, r), -g.width / 2 + 0.4, g.width / 2 - 0.4)
        return (px, py)


def _clip(v: float, lo: float, hi: float) -> float:
    """``float(np.clip(v, lo, hi))`` for ``lo <= hi``, without numpy's call overhead."""
    return float(min(max(v, lo), hi))


class FieldWorld:
    """A pymunk soccer field implementing :class:`runtime.world.World`."""

    def __init__(
        self,
        robots: Sequence[RobotSetup],
        ball: BallSetup = _NO_BALL,
        *,
        seed: int | np.random.SeedSequence = 0,
        geometry: FieldGeometry = _DEFAULTS["geometry"],
        physics: PhysicsConfig = _DEFAULTS["physics"],
        noise: NoiseConfig = _DEFAULTS["noise"],
        estimation: EstimationConfig = _DEFAULTS["estimation"],
        control: ControlConfig = _DEFAULTS["control"],
        attack: dict[str, float] | None = None,
        receive_positions: Sequence[Point] | None = None,
        record: bool = False,
        commitment_roles: dict[str, tuple[str, ...]] | None = None,
        symbols: dict[str, Point] | None = None,
    ) -> None:
        if len({r.id for r in robots}) != len(robots):
            raise ValueError("robot ids must be unique")
        self.geometry, self.physics_config, self.noise = geometry, physics, noise
        self.estimation, self.control = estimation, control
        self.setups = {r.id: r for r in robots}
        self._visible_timeout = estimation.visible_timeout
        self._moving_threshold = estimation.moving_threshold
        self._ideal_velocity = estimation.ideal
        #: the roles of each commitment the robots may take part in (for the heuristics)
        self.commitment_roles = dict(commitment_roles or {})
        #: point symbols of the vocabulary beyond the field's own goals and centre
        self.symbols = dict(symbols or {})
        self.robot_ids: tuple[str, ...] = tuple(r.id for r in robots)
        self.attack = {r.team: 1.0 for r in robots} | (attack or {})
        self._static = {
            r.id: (self.attack[r.team], r.home, control.home_tolerance**2) for r in robots
        }
        scale = (geometry.length / 9.0, geometry.width / 4.5)
        self.receive_positions = tuple(
            receive_positions
            or ((3.0 * scale[0], 1.2 * scale[1]), (3.0 * scale[0], -1.2 * scale[1]))
        )
        seq = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
        n = len(robots)
        children = seq.spawn(2 * n + 2)
        slip = NoiseStream(np.random.default_rng(children[2 * n + 1]))
        self.physics = Physics(
            geometry,
            physics,
            [(r.id, r.pose) for r in robots],
            ball.position,
            ball.velocity,
            uniform=slip.uniform,
        )
        if ball.held_by is not None:
            if ball.held_by not in self.setups:
                raise ValueError(f"ball.held_by names an unknown robot {ball.held_by!r}")
            self.physics.hold(ball.held_by)
        self.sensors = {
            r.id: Sensor(noise, estimation, np.random.default_rng(children[i]))
            for i, r in enumerate(robots)
        }
        self.handles = {
            r.id: _Handle(self, r, np.random.default_rng(children[n + i]))
            for i, r in enumerate(robots)
        }
        self._world_noise = NoiseStream(np.random.default_rng(children[2 * n]))
        self.intercepts: list[InterceptPoint] = []
        self.record = record
        self.paths: dict[str, list[tuple[float, float, float, float]]] = {r.id: [] for r in robots}
        if record:
            for s in self.sensors.values():
                s.observed = []
        self._truth_t = -1.0
        self._steps_per: dict[float, int] = {}  # advance(dt): physics steps per dt
        self._truth: dict[str, Truth] = {}
        self._ball_truth = (0.0, 0.0, 0.0, 0.0)
        # team-mate positions over the radio: per receiver, (deliver_at, sender, pos, stamp)
        self._inbox: dict[str, list[tuple[float, str, Point, float]]] = {
            r: [] for r in self.robot_ids
        }
        self._mates: dict[str, dict[str, tuple[Point, float]]] = {r: {} for r in self.robot_ids}
        self._next_pub = dict.fromkeys(self.robot_ids, 0.0)
        self._mates_of = {
            r.id: tuple(o.id for o in robots if o.id != r.id and o.team == r.team) for r in robots
        }
        self._mate_keys = {
            r: tuple((m, peer_key(m, TEAM_POSE_KEY)) for m in mates)
            for r, mates in self._mates_of.items()
        }
        self._pub_period = noise.teammate_period
        via_radio = noise.teammate_via == "radio"
        #: what observe needs of each robot, in one lookup
        self._per_robot = {
            r.id: (
                self.sensors[r.id],
                self.handles[r.id],
                *self._static[r.id],
                self._mate_keys[r.id] if via_radio else None,
            )
            for r in robots
        }
        if record:
            self._record_paths()

    # ------------------------------------------------------------------ World protocol

    @property
    def now(self) -> float:
        return self.physics.t

    @property
    def events(self) -> list[BallEvent]:
        return self.physics.events

    def player_role(self, robot: str) -> str:
        return self.setups[robot].player_role

    def observe(self, robot: str, blackboard: Blackboard, now: float) -> None:
        """Write this tick's beliefs of ``robot`` into its blackboard (soccer vocabulary)."""
        truth = (self._truth if self.physics.t == self._truth_t else self._truth_at(now))[robot]
        sensor, handle, sign, home, home_tol, mate_keys = self._per_robot[robot]
        handle.blackboard = bb = blackboard
        pose = sensor.believed_pose(truth, now)
        x, y, h = pose
        me = (x, y)
        own = {
            "self.pose": (pose, now),
            "self.position": (me, now),
            "self.heading": (h, now),
            "self.on_own_half": (x * sign < 0.0, now),
        }
        if home is not None:
            if "self.home" not in bb:  # a constant: written once
                own["self.home"] = (home, now)
            dx, dy = home[0] - x, home[1] - y
            own["self.at_home"] = (dx * dx + dy * dy <= home_tol, now)
        else:
            own["self.at_home"] = (False, now)
        # Blackboard.update, minus its global-key check when none of these is global
        write = bb._data.update if bb._global_keys.isdisjoint(OBSERVED_KEYS) else bb.update
        write(own)
        if mate_keys is not None:  # team mates' positions over the engine's radio
            next_pub = self._next_pub
            if now >= next_pub[robot] - 1e-9:
                next_pub[robot] = now + self._pub_period
                bb.set(TEAM_POSE_KEY, me, now)  # a global variable: the radio carries it
            positions = {robot: me}
            data = bb._data
            for mate, key in mate_keys:
                e = data.get(key)  # only ever a position (written by the mate)
                if e is not None and e[0] is not None:
                    positions[mate] = e[0]
        else:
            positions = self._team_radio(robot, me, now, bb)
        # the ball
        ball = self._ball_truth
        sensor.sample_ball(truth, pose, ball, now)
        phys = self.physics
        lk = phys._last_kick
        kicked = lk is not None and lk[0] == robot and now - lk[1] <= 1.0
        seen = sensor.last_seen
        est = sensor.estimator
        # last_seen is finite only once a sample was added (and the field never resets
        # the estimator), so a recent sighting always has a position
        pos = est.position() if now - seen <= self._visible_timeout else None
        if pos is not None:
            vx, vy = ball[2:] if self._ideal_velocity else est.velocity()
            speed = math.hypot(vx, vy)
            write(
                {
                    "team.positions": (positions, now),
                    "ball.visible": (True, now),
                    "ball.position": (pos, seen),
                    "ball.velocity": ((vx, vy), now),
                    "ball.speed": (speed, now),
                    "ball.distance": (math.hypot(pos[0] - x, pos[1] - y), now),
                    "ball.moving": (speed > self._moving_threshold, now),
                    "team.closest_to_ball": (
                        heuristics.closest_to_ball(robot, positions, pos),
                        now,
                    ),
                    "ball.out": (phys._out, now),  # the referee's call, known to all
                    "ball.controlled": (phys.holder == robot, now),
                    "ball.kicked": (kicked, now),
                }
            )
        else:
            write(
                {
                    "team.positions": (positions, now),
                    "ball.visible": (False, now),
                    "ball.moving": (False, now),
                    "team.closest_to_ball": (False, now),
                    "ball.out": (phys._out, now),
                    "ball.controlled": (phys.holder == robot, now),
                    "ball.kicked": (kicked, now),
                }
            )

    def make_primitive(
        self, robot: str, call: PrimitiveCall, blackboard: Blackboard
    ) -> FieldPrimitive:
        cls = PRIMITIVES.get(call.name)
        if cls is None:
            raise ValueError(f"the field has no primitive {call.name!r}")
        handle = self.handles[robot]
        handle.blackboard = blackboard
        return cls(handle, blackboard, call.args)

    def heuristic(self, robot: str, name: str, blackboard: Blackboard) -> Any:
        bb = blackboard
        me = bb.get("self.position", self.setups[robot].pose[:2])
        positions = bb.get("team.positions") or {robot: me}
        goal = self.symbol(robot, "opponent_goal")
        if name == "pass_partner":
            return heuristics.pass_partner(robot, positions, goal)
        if name == "pass_target":
            partner = self._partner(robot, bb, positions, goal)
            if partner is None or partner not in positions:
                return None
            return heuristics.pass_target(me, positions[partner], goal)
        if name == "receive_position":
            partner = self._partner(robot, bb, positions, goal, kicker=True)
            kicker = positions.get(partner) if partner else None
            return heuristics.receive_position(me, kicker, goal, self.receive_positions)
        planner = pass_planning.PARTNER_HEURISTICS.get(name)
        if planner is not None:
            partner = self._partner(robot, bb, positions, goal)
            if partner is None or partner not in positions:
                return None
            return planner(me, positions[partner], goal, self.control.software)
        if name in team_play.NAMES:  # role sets (issue 13)
            return team_play.heuristic(self, robot, name, bb)
        raise ValueError(f"the field has no heuristic {name!r}")

    def predicate(
        self, robot: str, name: str, args: tuple[Any, ...], blackboard: Blackboard
    ) -> bool:
        if name == "near":
            target = self.resolve(robot, args[0], blackboard)
            within = self.resolve(robot, args[1], blackboard) if len(args) > 1 else 0.3
            me = blackboard.get("self.position")
            if target is None or me is None:
                return False
            return math.hypot(target[0] - me[0], target[1] - me[1]) <= float(within)
        raise ValueError(f"the field has no native predicate {name!r}")

    def advance(self, dt: float) -> None:
        """Step the physics ``dt`` seconds (a whole number of fixed steps)."""
        steps = self._steps_per.get(dt)
        if steps is None:
            steps = self._steps_per[dt] = max(1, round(dt * self.physics_config.rate))
        self.physics.advance(steps)
        if self.record:
            self._record_paths()

    # ------------------------------------------------------------------ helpers

    def symbol(self, robot: str, name: str) -> Point:
        """A point symbol of the soccer vocabulary from ``robot``'s team's view."""
        half = self.geometry.length / 2 * self.attack[self.setups[robot].team]
        if name == "opponent_goal":
            return (half, 0.0)
        if name == "own_goal":
            return (-half, 0.0)
        if name == "field_centre":
            return (0.0, 0.0)
        point = self.symbols.get(name)
        if point is None:
            raise ValueError(f"unknown point symbol {name!r}")
        return point

    def resolve(self, robot: str, value: Any, blackboard: Blackboard) -> Any:
        """The runtime value of a primitive/predicate argument (IR value or plain)."""
        # by the IR's ``kind`` tag, so the plain IR and the pydantic IR resolve alike
        kind = getattr(value, "kind", None)
        if kind == "heuristic":  # the two a primitive resolves every tick, first
            return self.heuristic(robot, value.name, blackboard)
        if kind == "symbol":
            return self.symbol(robot, value.name)
        if kind == "point":
            return (value.x, value.y)
        if kind == "number":
            return value.value
        if kind == "quantity":
            return blackboard.get(value.key)
        if kind == "age":
            return blackboard.age(value.quantity.key, self.now)
        if kind == "time_in_state":
            raise ValueError("time_in_state is not a primitive argument")
        return value

    def _partner(
        self,
        robot: str,
        bb: Blackboard,
        positions: dict[str, Point],
        goal: Point,
        kicker: bool = False,
    ) -> str | None:
        for rid in self._commitment_partners(robot, bb):
            return rid
        if kicker:  # the team mate nearest the ball is taken for the kicker
            ball = bb.get("ball.position")
            if ball is not None:
                mates = [
                    (math.hypot(p[0] - ball[0], p[1] - ball[1]), rid)
                    for rid, p in positions.items()
                    if rid != robot
                ]
                return min(mates)[1] if mates else None
        return heuristics.pass_partner(robot, positions, goal)

    def _commitment_partners(self, robot: str, bb: Blackboard) -> list[str]:
        """Partners in the current commitment, from the §5.3 synchronisation variables
        the engine publishes (``<commitment>.<role>`` -> robot id)."""
        name = bb.get("current.commitment")
        if not name:
            return []
        out = []
        for role in self.commitment_roles.get(name, ()):
            rid = bb.get(f"{name}.{role}")
            if isinstance(rid, str) and rid != robot and rid in self.setups:
                out.append(rid)
        return out

    def truth(self) -> tuple[dict[str, Truth], tuple[float, float, float, float]]:
        """Every robot's true state and the ball's ``(x, y, vx, vy)`` now, read from the
        physics once per instant: a reader between ticks (a log) reads what the next
        tick's sensing then takes from the cache, so it costs the run nothing. The
        mapping is the world's own: read it, never change it."""
        truth = self._truth_at(self.physics.t)
        return truth, self._ball_truth

    def _truth_at(self, now: float) -> dict[str, Truth]:
        """Every robot's true state and the ball's, read once per physics instant (the
        same for every robot of a tick)."""
        t = self.physics.t
        if t != self._truth_t:
            self._truth_t = t
            truth = self._truth
            *robots, (bx, by, _, bvx, bvy, _) = self.physics.read_all()
            for rid, state in zip(self.physics.robots, robots, strict=True):
                truth[rid] = _new_truth(Truth, state)
            self._ball_truth = (bx, by, bvx, bvy)
        return self._truth

    def _team_radio(self, robot: str, me: Point, now: float, bb: Blackboard) -> dict[str, Point]:
        """Publish my believed position when due; take in team mates' that arrived."""
        nz = self.noise
        due = now >= self._next_pub[robot] - 1e-9
        if due:
            self._next_pub[robot] = now + nz.teammate_period
        if nz.teammate_via == "radio":
            if due:  # a global variable: the engine's radio carries it (§5.1)
                bb.set(TEAM_POSE_KEY, me, now)
            out = {robot: me}
            get = bb.get
            for mate, key in self._mate_keys[robot]:
                pos = get(key)  # only ever a position (written above by the mate)
                if pos is not None:
                    out[mate] = pos
            return out
        if due:
            for other in self._mates_of[robot]:
                if nz.teammate_loss > 0.0 and self._world_noise.uniform() < nz.teammate_loss:
                    continue
                self._inbox[other].append((now + nz.teammate_latency, robot, me, now))
        inbox = self._inbox[robot]
        mates = self._mates[robot]
        if inbox:
            keep = []
            for item in inbox:
                if item[0] <= now + 1e-9:
                    mates[item[1]] = (item[2], item[3])
                else:
                    keep.append(item)
            self._inbox[robot] = keep
        out = {robot: me}
        for rid in sorted(mates):
            out[rid] = mates[rid][0]
        return out

    def _kick(
        self, rid: str, target: Point | None, speed: float | None, data: dict[str, Any]
    ) -> bool:
        sigma = self.physics_config.kicker.direction_sigma
        jitter = sigma * self._world_noise.normal() if sigma > 0 else 0.0
        body = self.physics.robots[rid].body
        if target is not None and self.physics.can_kick(rid):
            x, y = body.position
            dist = math.hypot(target[0] - x, target[1] - y)
            bearing = math.atan2(target[1] - y, target[0] - x)
            err = (body.angle + jitter - bearing + math.pi) % (2 * math.pi) - math.pi
            turn = float(data.get("turn", 1.0)) or 1.0
            data = {
                **data,
                "target_distance": round(dist, 4),
                "error": round(dist * math.sin(err) * turn, 4),
                "angle_error_deg": round(math.degrees(err) * turn, 3),
            }
        return self.physics.kick(rid, speed, jitter, data)

    def _record_paths(self) -> None:
        t = self.physics.t
        for rid, r in self.physics.robots.items():
            x, y = r.body.position
            self.paths[rid].append((round(t, 4), round(x, 4), round(y, 4), round(r.body.angle, 4)))

    # ------------------------------------------------------------------ results

    def outcome(self) -> dict[str, Any]:
        """A per-run summary of the ball: counts of each event kind, the first capture,
        the kicks with their error at the target, whether the ball left the field."""
        counts: dict[str, int] = {}
        for e in self.events:
            counts[e.kind] = counts.get(e.kind, 0) + 1
        first_capture = next((e for e in self.events if e.kind == "captured"), None)
        kicks = [e.to_json() for e in self.events if e.kind == "kicked"]
        bumps_before_capture = sum(
            1
            for e in self.events
            if e.kind == "bumped"
            and e.data.get("front")
            and (first_capture is None or e.t < first_capture.t)
        )
        return {
            "t": round(self.now, 4),
            "events": counts,
            "holder": self.physics.holder,
            "first_capture": first_capture.to_json() if first_capture else None,
            "bumps_before_capture": bumps_before_capture,
            "kicks": kicks,
            "ball_out": self.physics.ball_out,
            "intercept_points": len(self.intercepts),
        }
