"""A scripted :class:`~runtime.world.World` and scripted primitives: the test doubles.

The scripted world has no physics: each robot has a dict of sensed values that
:meth:`ScriptedWorld.observe` copies into its blackboard every tick (as sensing would),
tests and scripts change those values between ticks, and primitives follow a
:class:`Plan` (run for a while, then succeed or fail, with effects on the sensed values).
Cheap enough for tens of thousands of short runs.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from runtime.blackboard import Blackboard
from runtime.world import Primitive, Status

if TYPE_CHECKING:
    from relbeh_dsl.ir import PrimitiveCall

Effect = Mapping[str, Any]


@dataclass(frozen=True)
class Plan:
    """How a scripted primitive behaves: ``duration`` seconds of RUNNING after its first
    update, then ``result`` (``inf``: runs for ever). ``on_start``/``on_end`` set the
    robot's sensed values when it starts / when it ends with ``result``. ``hook`` is
    called as ``hook(world, robot, t)`` when it ends (cross-robot effects)."""

    duration: float = math.inf
    result: Status = Status.SUCCESS
    on_start: Effect = field(default_factory=dict)
    on_end: Effect = field(default_factory=dict)
    hook: Callable[[ScriptedWorld, str, float], None] | None = None


@dataclass(frozen=True)
class Trigger:
    """When ``event`` happens to ``robot``, set ``values`` in what ``target`` (default:
    ``robot``) senses ``after`` seconds later (from the first tick at or after it);
    ``once``: only the first time."""

    robot: str
    event: str
    values: Effect
    after: float = 0.0
    target: str | None = None
    once: bool = True


class ScriptedPrimitive:
    """A primitive that follows a :class:`Plan`; records its lifecycle if asked."""

    __slots__ = ("_t0", "call", "name", "plan", "robot", "world")

    def __init__(self, world: ScriptedWorld, robot: str, call: PrimitiveCall, plan: Plan) -> None:
        self.world = world
        self.robot = robot
        self.call = call
        self.name = call.name
        self.plan = plan
        self._t0: float | None = None

    def initialise(self) -> None:
        self.world._log(self.robot, "initialise", self.name)
        for k, v in self.plan.on_start.items():
            self.world.set(self.robot, k, v)
        self.world.notify(self.robot, f"start:{self.name}")

    def update(self, now: float) -> Status:
        if self._t0 is None:
            self._t0 = now
        if now - self._t0 >= self.plan.duration - 1e-9:
            plan = self.plan
            for k, v in plan.on_end.items():
                self.world.set(self.robot, k, v)
            if plan.hook is not None:
                plan.hook(self.world, self.robot, now)
            if plan.result is not Status.RUNNING:
                self.world.notify(self.robot, f"{plan.result.value}:{self.name}")
            return plan.result
        return Status.RUNNING

    def terminate(self, status: Status) -> None:
        self.world._log(self.robot, f"terminate:{status.value}", self.name)


class ScriptedWorld:
    """A world of sensed values, scheduled changes and scripted primitives.

    * ``robots``: robot id -> player role (the order is ``robot_ids``).
    * ``values``: robot id -> {blackboard key: value}, copied into the blackboard every
      tick with the tick's stamp (a value of None: the key is not sensed).
    * ``plans``: primitive name -> :class:`Plan` (default: run for ever).
    * ``heuristics``: name -> ``f(world, robot, blackboard)``; ``predicates``: native
      predicate name -> ``f(world, robot, args, blackboard)``.
    * ``script``: ``f(world, t)`` called after every ``advance``.
    * ``planner``: ``f(robot, call) -> Plan`` replaces ``plans`` (a scenario's plans,
      durations and outcomes drawn per start); ``primitives``: name ->
      ``f(world, robot, call, blackboard) -> Primitive`` for primitives that are code
      (plug-ins), tried first.
    * ``triggers``: :class:`Trigger` s, changes of sensed values on events:
      ``start:<primitive>``, ``success:<primitive>``, ``failure:<primitive>`` (the
      robot's primitive lifecycle) and ``state:<state>`` (the robot's commitment state,
      read from its synchronisation variable ``current.commitment.state``).
    * ``sensed_natives=True``: a native predicate or heuristic with no function reads
      the robot's sensed value of its own name (what a scenario file can say).
    * ``log=True`` keeps a lifecycle log in :attr:`events` (leave off for long runs).
    """

    def __init__(
        self,
        robots: Mapping[str, str],
        values: Mapping[str, Mapping[str, Any]] | None = None,
        plans: Mapping[str, Plan] | None = None,
        heuristics: Mapping[str, Callable[..., Any]] | None = None,
        predicates: Mapping[str, Callable[..., bool]] | None = None,
        script: Callable[[ScriptedWorld, float], None] | None = None,
        log: bool = False,
        *,
        planner: Callable[[str, PrimitiveCall], Plan] | None = None,
        primitives: Mapping[str, Callable[..., Primitive]] | None = None,
        triggers: Sequence[Trigger] = (),
        sensed_natives: bool = False,
    ) -> None:
        self.robot_ids = tuple(robots)
        self._roles = dict(robots)
        self.values: dict[str, dict[str, Any]] = {r: {} for r in self.robot_ids}
        for r, vals in (values or {}).items():
            self.values[r].update((k, v) for k, v in vals.items() if v is not None)
        self.plans = dict(plans or {})
        self.heuristics = dict(heuristics or {})
        self.predicates = dict(predicates or {})
        self.script = script
        self.now = 0.0
        self._k = 0
        self._dt = 0.0
        self._schedule: list[tuple[float, int, str, str, Any]] = []
        self._n = 0
        self.logging = log
        self.events: list[tuple[float, str, str, str]] = []
        self.planner = planner
        self.primitives = dict(primitives or {})
        self._triggers: dict[tuple[str, str], list[Trigger]] = {}
        for tr in triggers:
            self._triggers.setdefault((tr.robot, tr.event), []).append(tr)
        self._fired: set[int] = set()
        self._state: dict[str, Any] = {}
        self.sensed_natives = sensed_natives

    # ------------------------------------------------------------------ test controls

    def set(self, robot: str, key: str, value: Any) -> None:
        """Change what ``robot`` senses from the next tick on (None: no longer sensed)."""
        if value is None:
            self.values[robot].pop(key, None)
        else:
            self.values[robot][key] = value

    def at(self, t: float, robot: str, key: str, value: Any) -> None:
        """Schedule ``set(robot, key, value)`` for the first tick at or after ``t``."""
        self._n += 1
        heapq.heappush(self._schedule, (t, self._n, robot, key, value))

    def notify(self, robot: str, event: str) -> None:
        """``event`` happened to ``robot``: schedule the changes of matching triggers."""
        for tr in self._triggers.get((robot, event), ()):
            if tr.once and id(tr) in self._fired:
                continue
            self._fired.add(id(tr))
            target = tr.target or robot
            for k, v in tr.values.items():
                self.at(self.now + tr.after, target, k, v)

    def _log(self, robot: str, what: str, name: str) -> None:
        if self.logging:
            self.events.append((self.now, robot, what, name))

    # ------------------------------------------------------------------ World protocol

    def player_role(self, robot: str) -> str:
        return self._roles[robot]

    def observe(self, robot: str, blackboard: Blackboard, now: float) -> None:
        if self._triggers:
            state = blackboard.get("current.commitment.state")
            if state is not None and state != self._state.get(robot):
                self.notify(robot, f"state:{state}")
            self._state[robot] = state
        sched = self._schedule
        while sched and sched[0][0] <= now + 1e-9:
            _, _, r, k, v = heapq.heappop(sched)
            self.set(r, k, v)
        blackboard.set_many(self.values[robot], now)

    def make_primitive(self, robot: str, call: PrimitiveCall, blackboard: Blackboard) -> Primitive:
        code = self.primitives.get(call.name)
        if code is not None:
            return code(self, robot, call, blackboard)
        if self.planner is not None:
            return ScriptedPrimitive(self, robot, call, self.planner(robot, call))
        return ScriptedPrimitive(self, robot, call, self.plans.get(call.name, Plan()))

    def heuristic(self, robot: str, name: str, blackboard: Blackboard) -> Any:
        f = self.heuristics.get(name)
        if f is None:
            return self.values[robot].get(name) if self.sensed_natives else None
        return f(self, robot, blackboard)

    def predicate(
        self, robot: str, name: str, args: tuple[Any, ...], blackboard: Blackboard
    ) -> bool:
        f = self.predicates.get(name)
        if f is None:
            return self.sensed_natives and bool(self.values[robot].get(name))
        return bool(f(self, robot, args, blackboard))

    def advance(self, dt: float) -> None:
        self._k += 1
        self._dt = dt
        self.now = round(self._k * dt, 9)
        if self.script is not None:
            self.script(self, self.now)
