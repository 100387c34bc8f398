"""A team of RobotNodes and a WorldServer stepped in one thread, over any transports:
the same code as the processes of `relbeh team`, driven by
:class:`runtime.deploy.lockstep.Lockstep` (the `--transport sim` driver)."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

from relbeh_cli.deploy import load_team
from runtime.deploy.lockstep import Lockstep, SimClock

KEY = b"k" * 32

Clock = SimClock  # a clock the harness moves (``sleep`` advances it)


def build(
    scenario: Path,
    transport_of: Callable[[str], object],
    *,
    key: bytes = KEY,
    clock: SimClock | None = None,
    overrides: tuple[str, ...] = (),
) -> Lockstep:
    """The team of ``scenario`` on the transports ``transport_of(name)`` gives (``name``:
    each robot id and ``"world"``); on the wall clock unless ``clock`` is given."""
    tm = load_team(scenario, overrides)
    return Lockstep(
        tm,
        tm.world_server_parts(tm.scenario.seed),
        transport_of,
        key,
        clock=clock or time.time,
        sleep=clock.sleep if clock is not None else time.sleep,
    )


def run(team: Lockstep, ticks: int, between=None) -> dict[str, list]:
    """Tick 0 now, then ``ticks`` ticks (world, ``between(k)``, robots); each robot's
    records."""
    team.restart()
    records: dict[str, list] = {r: [] for r in team.nodes}
    for _ in range(ticks):
        for r, rec in team.tick(between).items():
            if rec is not None:
                records[r].append(rec)
    return records


def ends(records: dict[str, list]) -> dict[str, list]:
    return {r: [e for rec in recs for e in rec.robots[0].ended] for r, recs in records.items()}


def warm_up(team: Lockstep, sleep, limit: int = 100) -> None:
    """Tick the world (robots only listening) until every robot has heard it: Zenoh
    routes take a moment after the peers connect."""
    for _ in range(limit):
        if all(n.world.last_obs > float("-inf") for n in team.nodes.values()):
            return
        team.server.tick()
        sleep(0.05)
        for n in team.nodes.values():
            n.pump()
    raise AssertionError("the robots never heard the world")
