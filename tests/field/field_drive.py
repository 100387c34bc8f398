"""Drive primitives on a FieldWorld without the decision engine (tests and bench)."""

from __future__ import annotations

from relbeh_dsl.ir import PrimitiveCall
from runtime.blackboard import Blackboard
from runtime.field.fieldworld import FieldWorld
from runtime.world import Status


def run_primitives(
    world: FieldWorld,
    calls: dict[str, PrimitiveCall],
    until: float,
    period: float = 0.1,
    stop_on_end: str | None = None,
):
    """Run one primitive per robot (others stand still) until ``until`` seconds or
    until the primitive of ``stop_on_end`` ends. Returns (statuses, blackboards)."""
    bbs = {rid: Blackboard(rid) for rid in world.robot_ids}
    prims = {}
    status = {rid: Status.INVALID for rid in world.robot_ids}
    ticks = 0
    max_ticks = int(until / period) + 1  # the tick cap
    while ticks < max_ticks:
        now = world.now
        for rid in world.robot_ids:
            world.observe(rid, bbs[rid], now)
        for rid, call in calls.items():
            if rid not in prims:
                prims[rid] = world.make_primitive(rid, call, bbs[rid])
                prims[rid].initialise()
            status[rid] = prims[rid].update(now)
        if stop_on_end and status[stop_on_end] in (Status.SUCCESS, Status.FAILURE):
            break
        world.advance(period)
        ticks += 1
    for rid, p in prims.items():
        p.terminate(status[rid])
    return status, bbs
