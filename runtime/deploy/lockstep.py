"""A deployed team in one process on simulated time: the simulated radio as a transport.

The same :class:`~runtime.deploy.node.RobotNode` and
:class:`~runtime.deploy.node.WorldServer` as ``relbeh team --transport zenoh`` (frames,
keys, the world's pipeline), with two things replaced:

* the medium: :class:`RadioTransport` puts robot-to-robot frames on the simulated radio
  (:class:`runtime.radio.Radio`, the one ``relbeh run`` uses: latency, loss,
  duplication, reordering, burst loss, partitions, silent and deaf radios); frames
  between a robot and its world go directly (they are the robot's body, not its radio);
* the clock: :class:`Lockstep` moves a simulated clock one period per tick and steps the
  world, then every robot, then puts the tick's frames on the air. Nothing sleeps, and
  the same seed gives the same run, byte for byte.

So the deployment code can be run, tested and compared with ``relbeh run`` without
processes or a network (``relbeh team SCENARIO --transport sim``).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any, NamedTuple

import numpy as np

from runtime.deploy.node import WORLD, RobotNode, WorldServer
from runtime.deploy.transport import LocalHub, LocalTransport
from runtime.deploy.wire import Codec, Verifier
from runtime.radio import Radio, RadioConfig
from runtime.trace import TickRecord


class _Frame(NamedTuple):
    """A frame on the simulated radio (the radio counts by ``sender``)."""

    sender: str
    frame: bytes


class RadioHub:
    """The medium of a team in one process: the simulated radio between robots, a
    direct :class:`LocalHub` between each robot and its world."""

    def __init__(self, config: RadioConfig, robots: Iterable[str], rng: np.random.Generator):
        ids = tuple(robots)
        self.radio = Radio(config, dict.fromkeys(ids, "team"), rng)
        self.direct = LocalHub()


class RadioTransport:
    """A robot's (or the world's) :class:`~runtime.deploy.transport.Transport` on a
    :class:`RadioHub`; ``receive(now)`` takes team time (the lockstep clock's)."""

    def __init__(self, hub: RadioHub, name: str) -> None:
        self.hub, self.name = hub, name
        self._direct = LocalTransport(hub.direct, name, clock=lambda: 0.0)

    def send(self, frame: bytes, to: str | None = None) -> None:
        if self.name == WORLD or to == WORLD:
            self._direct.send(frame, to)
        else:
            self.hub.radio.send(self.name, to, _Frame(self.name, bytes(frame)), len(frame))

    def receive(self, now: float) -> list[tuple[str, bytes]]:
        out = self._direct.receive(now)
        if self.name != WORLD:
            out += [(p.sender, p.frame) for p in self.hub.radio.deliver(self.name, now)]
        return out

    def close(self) -> None:
        self._direct.close()


class SimClock:
    """The lockstep clock: team time, moved by :meth:`sleep` and :meth:`Lockstep.tick`."""

    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t

    def sleep(self, d: float) -> None:
        self.t += max(0.0, d)


class Lockstep:
    """A team of nodes and a world server stepped together on a :class:`SimClock`.

    ``transport_of(name)`` gives each robot's and the world's transport; with a
    :class:`RadioHub` given, the hub's radio is stepped with the ticks (its crash
    schedule stops a robot's decisions while it is down, as in ``relbeh run``)."""

    def __init__(
        self,
        team: Any,
        world: Any,
        transport_of: Callable[[str], Any],
        key: bytes,
        *,
        hub: RadioHub | None = None,
        clock: Callable[[], float] | None = None,
        sleep: Callable[[float], None] | None = None,
    ) -> None:
        self.team, self.hub = team, hub
        own = SimClock()
        self.clock = clock or own
        self.sleep = sleep or own.sleep
        ids = list(team.specs)
        epoch = self.clock()
        self.nodes = {
            r: RobotNode(
                team.specs[r],
                transport_of(r),
                Codec(team.name, key, 1),
                Verifier(team.name, key, frozenset(ids)),
                team.period,
                epoch,
                clock=self.clock,
            )
            for r in ids
        }
        self.server = WorldServer(
            world,
            transport_of(WORLD),
            Codec(team.name, key, 1),
            Verifier(team.name, key, frozenset(ids)),
            team.period,
            epoch,
            heuristics=team.heuristics,
            natives=team.natives,
            clock=self.clock,
        )
        self.k = 0
        #: robots whose node no longer ticks (killed, or stopped by their stop rule)
        self.stopped: set[str] = set()

    def restart(self) -> None:
        """Make now tick 0 of the team (whatever set-up took on the clock)."""
        start = self.clock()
        self.server.epoch = start
        for n in self.nodes.values():
            n.epoch = start
        self.k = 0

    def tick(self, between: Callable[[int], Any] | None = None) -> dict[str, TickRecord | None]:
        """One team tick: the world steps, ``between(k)``, then every robot that still
        ticks (and is not down on the radio); each robot's record (None: no tick)."""
        period = self.team.period
        start = self.server.epoch
        due = start + self.k * period
        if self.clock() < due:
            self.sleep(due - self.clock())
        now = round(self.k * period, 9)
        radio = self.hub.radio if self.hub is not None else None
        if radio is not None:
            radio.begin_tick(now, period)
        self.server.tick()
        if between is not None:
            between(self.k)
        out: dict[str, TickRecord | None] = {}
        for r, n in self.nodes.items():
            if r in self.stopped or (radio is not None and radio.is_down(r)):
                if radio is not None:
                    radio.deliver(r, now)  # a crashed robot loses what arrives
                out[r] = None
                continue
            out[r] = n.step()
        if radio is not None:
            radio.flush(now)
        self.k += 1
        return out
