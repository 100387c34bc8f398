"""The warehouse's primitives, and one for any scripted world (``warehouse.scan``).

A primitive follows the lifecycle of :class:`runtime.world.Primitive`: ``initialise``
once when the robot's decision layers select it, ``update(now)`` every decision tick
returning RUNNING, SUCCESS or FAILURE, ``terminate(status)`` once when it is
deselected or has ended. It acts through its world, never through the engine.
"""

from __future__ import annotations

from typing import Any

from runtime.world import Status


class Drive:
    """Drive along the aisle to ``goal`` (a function of the world giving x), then do
    ``arrive(world, robot)`` and succeed; fail if ``arrive`` returns False."""

    def __init__(self, world: Any, robot: str, name: str, goal, arrive=None) -> None:
        self.world, self.robot, self.name = world, robot, name
        self.goal, self.arrive = goal, arrive

    def initialise(self) -> None:
        self.world.target[self.robot] = self.goal(self.world)

    def update(self, now: float) -> Status:
        w = self.world
        if abs(w.x[self.robot] - self.goal(w)) > 1e-6:
            w.target[self.robot] = self.goal(w)
            return Status.RUNNING
        if self.arrive is None:
            return Status.SUCCESS
        return Status.SUCCESS if self.arrive(w, self.robot) else Status.FAILURE

    def terminate(self, status: Status) -> None:
        self.world.target[self.robot] = None  # stop where it is


class Receive:
    """At the dock, succeed once the item lies there (and take it)."""

    name = "receive"

    def __init__(self, world: Any, robot: str) -> None:
        self.world, self.robot = world, robot

    def initialise(self) -> None:
        self.world.target[self.robot] = self.world.dock

    def update(self, now: float) -> Status:
        w = self.world
        if w.item == "dock" and abs(w.x[self.robot] - w.dock) < 1e-6:
            w.item = self.robot
            w.handed = True
            return Status.SUCCESS
        return Status.RUNNING

    def terminate(self, status: Status) -> None:
        self.world.target[self.robot] = None


class Rest:
    name = "rest"

    def initialise(self) -> None:
        pass

    def update(self, now: float) -> Status:
        return Status.RUNNING

    def terminate(self, status: Status) -> None:
        pass


class Scan:
    """``warehouse.scan``, usable in any scripted scenario
    (``plans.X.primitive = "warehouse.scan"``): read a tag for 0.3 s, then succeed if the
    robot senses ``item.tagged``, else fail."""

    def __init__(self, world: Any, robot: str, call: Any, blackboard: Any) -> None:
        self.world, self.robot, self.name = world, robot, call.name
        self.t0: float | None = None

    def initialise(self) -> None:
        self.t0 = None

    def update(self, now: float) -> Status:
        if self.t0 is None:
            self.t0 = now
        if now - self.t0 < 0.3 - 1e-9:
            return Status.RUNNING
        return (
            Status.SUCCESS if self.world.values[self.robot].get("item.tagged") else Status.FAILURE
        )

    def terminate(self, status: Status) -> None:
        pass
