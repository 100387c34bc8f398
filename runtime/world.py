"""The interface between the decision engine and the world it acts in.

The engine (:mod:`runtime.engine`) never knows whether it drives a pymunk field
(:mod:`runtime.field`) or a scripted test world: both implement :class:`World`.
Primitives follow py_trees' lifecycle: ``initialise`` once when selected, ``update``
every tick returning a :class:`Status`, ``terminate`` once when deselected or ended.
"""

from __future__ import annotations

from enum import Enum
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

from runtime.blackboard import Blackboard

if TYPE_CHECKING:
    from relbeh_dsl.ir import PrimitiveCall


class Status(str, Enum):
    RUNNING = "running"
    SUCCESS = "success"
    FAILURE = "failure"
    INVALID = "invalid"  # not started, or terminated before it ended


# The members as plain module constants: reading ``Status.RUNNING`` goes through the
# enum's class machinery (about 130 ns in CPython 3.11), a module global does not, and
# primitives return one every tick.
RUNNING, SUCCESS, FAILURE, INVALID = Status.RUNNING, Status.SUCCESS, Status.FAILURE, Status.INVALID


@runtime_checkable
class Primitive(Protocol):
    """A primitive behaviour instance bound to one robot."""

    name: str

    def initialise(self) -> None: ...

    def update(self, now: float) -> Status: ...

    def terminate(self, status: Status) -> None: ...


class World(Protocol):
    """What the engine needs from a world (physics field or scripted)."""

    #: Robot identities, in a fixed order (the engine iterates in this order).
    robot_ids: tuple[str, ...]

    def player_role(self, robot: str) -> str:
        """The robot's player role fixed by the scenario (organisational layer)."""
        ...

    def observe(self, robot: str, blackboard: Blackboard, now: float) -> None:
        """Write this tick's (noisy) observations into the robot's blackboard."""
        ...

    def make_primitive(self, robot: str, call: PrimitiveCall, blackboard: Blackboard) -> Primitive:
        """Instantiate the primitive ``call`` for ``robot`` (arguments resolved by the world)."""
        ...

    def heuristic(self, robot: str, name: str, blackboard: Blackboard) -> Any:
        """Evaluate a vocabulary heuristic (§7.4) from the robot's point of view."""
        ...

    def predicate(
        self, robot: str, name: str, args: tuple[Any, ...], blackboard: Blackboard
    ) -> bool:
        """Evaluate a native vocabulary predicate (one with neither key nor definition)."""
        ...

    def advance(self, dt: float) -> None:
        """Advance the world by ``dt`` seconds (physics substeps inside)."""
        ...
