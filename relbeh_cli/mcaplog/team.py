"""The MCAP log of a deployed team (``relbeh team --mcap``): :class:`TeamLog`.

A deployed team has no one process that sees everything, so the log is written from two
places, into the same channels as ``relbeh run --mcap``:

* as the run goes, from the world process: every robot's blackboard as the world holds
  it after sensing a tick (what the world wrote, and the robot's own entries as the
  robot last sent them, one tick old: runtime/deploy/node.py, ``WorldServer``) and, on
  the field, the scene and the transforms;
* at the end, from the robots' merged trace: the ticks, each robot's state and the radio.

MCAP orders messages by their log time, so a reader sees one log in time order; it
converts back (``relbeh trace convert``) to the very merged trace ``--trace`` writes.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from relbeh_cli.mcaplog.writer import McapLog
from runtime.trace import RobotTick, TickRecord


class TeamLog:
    """An MCAP log of the team ``team`` (a :class:`relbeh_cli.deploy.Team`) served by the
    world server ``server``; ``meta`` is the merged trace's header meta."""

    def __init__(self, path: str | Path, meta: dict[str, Any], team: Any, server: Any) -> None:
        self.server = server
        self.world = server.world
        self.log_path = Path(path)
        field = None
        if team.kind.name == "field":
            from relbeh_cli.render.html import field_meta

            field = field_meta(self.world)
        self.log = McapLog.open(path, meta, list(team.specs), field)
        if field is not None:
            server.on_sensed = self.sensed

    def sensed(self, now: float) -> None:
        """After the world sensed tick ``now``: each robot's blackboard, and the scene with
        each robot's label from its own entries (commitment, role, state) and the
        primitive the world runs for it."""
        from runtime.field.run import frame_of

        server, log = self.server, self.log
        rows = []
        for rid in log.robots:
            bb = server.bb[rid]
            log.write_blackboard(rid, now, bb.entries())
            cur = server.prims.get(rid)
            rows.append(
                RobotTick(
                    rid,
                    bb.get("current.commitment"),
                    None,
                    bb.get("current.commitment.role"),
                    bb.get("current.commitment.state"),
                    cur[1].name if cur is not None else None,
                    cur[2].value if cur is not None else "invalid",
                    (),
                    0,
                    0,
                    0,
                )
            )
        log.write_scene(frame_of(TickRecord(now, tuple(rows)), self.world))

    def finish(self, records: list[Any]) -> None:
        """The merged trace's records (ticks, states, radio); the log put in place."""
        self.server.on_sensed = None
        for rec in records:
            self.log.write(rec)
        self.log.commit()

    def abort(self) -> None:
        self.server.on_sensed = None
        self.log.abort()
