"""A team of RobotNodes and a WorldServer stepped in one thread, over any transports:
the same code as the processes of `relbeh team`, driven deterministically."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

from relbeh_cli.deploy import load_team
from runtime.deploy.node import WORLD, RobotNode, WorldServer
from runtime.deploy.wire import Codec, Verifier

KEY = b"k" * 32


class Clock:
    """A clock the harness moves (``sleep`` advances it)."""

    def __init__(self, t: float = 1000.0) -> None:
        self.t = t

    def __call__(self) -> float:
        return self.t

    def sleep(self, d: float) -> None:
        self.t += max(0.0, d)


def build(
    scenario: Path,
    transport_of: Callable[[str], object],
    *,
    key: bytes = KEY,
    clock: Callable[[], float] | None = None,
    overrides: tuple[str, ...] = (),
):
    """``(team, world server, {robot: node})`` on the transports ``transport_of(name)``
    gives (``name``: each robot id and ``"world"``)."""
    tm = load_team(scenario, overrides)
    clock = clock or time.time
    epoch = clock() + 0.2
    ids = list(tm.specs)
    nodes = {
        r: RobotNode(
            tm.specs[r],
            transport_of(r),
            Codec(tm.name, key, 1),
            Verifier(tm.name, key, frozenset(ids)),
            tm.period,
            epoch,
            clock=clock,
        )
        for r in ids
    }
    server = WorldServer(
        tm.world_server_parts(tm.scenario.seed),
        transport_of(WORLD),
        Codec(tm.name, key, 1),
        Verifier(tm.name, key, frozenset(ids)),
        tm.period,
        epoch,
        heuristics=tm.heuristics,
        natives=tm.natives,
        clock=clock,
    )
    return tm, server, nodes


def run(tm, server, nodes, ticks: int, clock, sleep, between=None) -> dict[str, list]:
    """Step world then robots, ``ticks`` times; each robot's records."""
    records: dict[str, list] = {r: [] for r in nodes}
    start = clock() + 0.05  # tick 0 of the team: now, whatever set-up took
    server.epoch = start
    for n in nodes.values():
        n.epoch = start
    for k in range(ticks):
        due = start + k * tm.period
        if clock() < due:
            sleep(due - clock())
        server.tick()
        if between is not None:
            between(k)
        for r, n in nodes.items():
            records[r].append(n.step())
    return records


def ends(records: dict[str, list]) -> dict[str, list]:
    return {r: [e for rec in recs for e in rec.robots[0].ended] for r, recs in records.items()}


def warm_up(server, nodes, sleep, limit: int = 100) -> None:
    """Tick the world (robots only listening) until every robot has heard it: Zenoh
    routes take a moment after the peers connect."""
    for _ in range(limit):
        if all(n.world.last_obs > float("-inf") for n in nodes.values()):
            return
        server.tick()
        sleep(0.05)
        for n in nodes.values():
            n.pump()
    raise AssertionError("the robots never heard the world")
