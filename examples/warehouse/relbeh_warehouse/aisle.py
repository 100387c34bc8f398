"""The warehouse world: robots on a one-dimensional aisle, a shelf, a dock, one item.

It implements the :class:`runtime.world.World` protocol (docs/plugins.md, "Writing a
world"): ``observe`` writes what each robot senses into its blackboard, ``make_primitive``
builds its primitives, ``predicate`` answers its native predicate, ``advance`` moves the
robots. :data:`WORLD` makes it a world kind whose scenario files are relbeh's scripted
scenario files (robots, radio, stop rule), with its own settings under ``[options]``.
"""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, ConfigDict, Field

from relbeh_dsl.ir import PrimitiveCall
from relbeh_warehouse.primitives import Drive, Receive, Rest
from runtime.blackboard import Blackboard
from runtime.needs import Provides
from runtime.plugins import Registry
from runtime.scripted_run import scenario_world
from runtime.world import Primitive


class Options(BaseModel):
    """The ``[options]`` table of a warehouse scenario."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    shelf: float = Field(8.0, ge=0, le=1000)  # m along the aisle
    dock: float = Field(0.0, ge=0, le=1000)
    speed: float = Field(1.0, gt=0, le=10)  # m/s
    order_at: float = Field(0.5, ge=0, le=1e6)  # s: when the order opens
    start: dict[str, float] = Field(default_factory=dict)  # robot -> x


class WarehouseWorld:
    """The aisle. Robots move at ``speed`` towards their primitive's target."""

    def __init__(self, robots: dict[str, str], options: Options) -> None:
        self.robot_ids = tuple(robots)
        self._roles = robots
        self.shelf, self.dock, self.speed = options.shelf, options.dock, options.speed
        self.order_at = options.order_at
        self.x = {r: float(options.start.get(r, options.dock)) for r in robots}
        self.target: dict[str, float | None] = dict.fromkeys(robots)
        self.item = "shelf"  # "shelf", "dock", or the robot holding it
        self.handed = False
        self.now = 0.0

    # --- the World protocol
    def player_role(self, robot: str) -> str:
        return self._roles[robot]

    def observe(self, robot: str, blackboard: Blackboard, now: float) -> None:
        blackboard.set_many(
            {
                "self.x": self.x[robot],
                "self.holding": self.item == robot,
                "self.at_dock": abs(self.x[robot] - self.dock) < 1e-6,
                "order.open": now >= self.order_at and self.item == "shelf",
            },
            now,
        )

    def make_primitive(self, robot: str, call: PrimitiveCall, blackboard: Blackboard) -> Primitive:
        name = call.name
        if name == "fetch":
            return Drive(self, robot, name, lambda w: w.shelf, _pick)
        if name == "deliver":
            return Drive(self, robot, name, lambda w: w.dock, _put_down)
        if name == "park":
            return Drive(self, robot, name, lambda w: w.dock)
        if name == "receive":
            return Receive(self, robot)
        if name == "rest":
            return Rest()
        raise ValueError(f"the warehouse has no primitive {name!r}")

    def heuristic(self, robot: str, name: str, blackboard: Blackboard) -> Any:
        raise ValueError(f"the warehouse has no heuristic {name!r}")

    def predicate(self, robot: str, name: str, args: tuple, blackboard: Blackboard) -> bool:
        if name == "item_handed":
            return self.handed
        raise ValueError(f"the warehouse has no native predicate {name!r}")

    def advance(self, dt: float) -> None:
        self.now += dt
        step = self.speed * dt
        for r, goal in self.target.items():
            if goal is not None:
                d = goal - self.x[r]
                self.x[r] = goal if abs(d) <= step else self.x[r] + step * (1 if d > 0 else -1)

    def outcome(self) -> dict[str, Any]:
        return {"item": self.item, "handed": self.handed, "x": dict(self.x)}


def _pick(w: WarehouseWorld, robot: str) -> bool:
    if w.item != "shelf":
        return False
    w.item = robot
    return True


def _put_down(w: WarehouseWorld, robot: str) -> bool:
    """Put the item down at the dock (again true once it is down: a primitive that
    ended and is still selected starts afresh)."""
    if w.item == robot:
        w.item = "dock"
    return w.item == "dock" or w.handed


def build(scenario: Any, rng: Any, registry: Registry) -> WarehouseWorld:
    """The world of a scenario (``rng`` unused: the aisle is deterministic)."""
    options = Options.model_validate(scenario.options)
    return WarehouseWorld({r.id: r.player_role for r in scenario.robots}, options)


def provides(scenario: Any, registry: Registry) -> Provides:
    """What the warehouse offers, so relbeh refuses a behaviour needing more."""
    return Provides(
        world="warehouse",
        primitives=frozenset({"fetch", "deliver", "park", "receive", "rest"}),
        natives=frozenset({"item_handed"}),
        keys=frozenset({"self.x", "self.holding", "self.at_dock", "order.open"}),
    )


WORLD = scenario_world("warehouse", build, provides, "robots on an aisle hand an item over")
