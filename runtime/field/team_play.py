"""Heuristics for commitments with a role set (behaviours/attack3.rb, issue 13).

* ``free_position`` (a member of a set): the receive position this member takes. The
  members of the robot's set are assigned the field's receive positions by the least
  total distance from their believed positions, ties to the lower-numbered member
  (docs/protocol.md, "Role sets": where one member must be picked, the lowest wins).
  Every member computes the same assignment from what it believes, so two members do
  not head for one spot while their beliefs agree.
* ``open_receiver`` (the kicker): the believed position of the partner whose pass lane
  (the segment from the kicker to it) is furthest from every opponent; ties to the
  lower-numbered member. The field has no perception of opponents, so the lane test uses
  their true positions: it is the "most open receiver" a real team would judge by eye.

Pure functions of points, plus :func:`heuristic` that reads the world and blackboard.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from typing import Any

Point = tuple[float, float]

#: the heuristics this module answers (the field's load-time needs check lists them)
NAMES = ("free_position", "open_receiver")


def assign_positions(members: Sequence[Point], spots: Sequence[Point]) -> tuple[int, ...]:
    """For each member (in member order), the index of its spot: the assignment of
    least total distance; the first in member order among equals."""
    best: tuple[float, tuple[int, ...]] | None = None
    for perm in itertools.permutations(range(len(spots)), len(members)):
        cost = sum(math.dist(members[i], spots[j]) for i, j in enumerate(perm))
        if best is None or cost < best[0] - 1e-9:
            best = (cost, perm)
    return best[1] if best is not None else ()


def lane_clearance(a: Point, b: Point, others: Sequence[Point]) -> float:
    """The least distance from any of ``others`` to the segment a-b (inf: none)."""
    ax, ay = a
    dx, dy = b[0] - ax, b[1] - ay
    n = dx * dx + dy * dy
    out = math.inf
    for px, py in others:
        t = 0.0 if n <= 0 else max(0.0, min(1.0, ((px - ax) * dx + (py - ay) * dy) / n))
        out = min(out, math.hypot(px - (ax + t * dx), py - (ay + t * dy)))
    return out


def most_open(kicker: Point, receivers: Sequence[Point], opponents: Sequence[Point]) -> int:
    """The index of the receiver with the clearest lane (the first among equals)."""
    scores = [lane_clearance(kicker, r, opponents) for r in receivers]
    return max(range(len(receivers)), key=lambda i: (scores[i], -i)) if receivers else -1


def _members(world: Any, robot: str, bb: Any) -> tuple[str | None, list[tuple[str, str]]]:
    """My role and the (role, robot) of every bound member of the commitment's sets
    (roles named ``S[k]``), in member order."""
    name = bb.get("current.commitment")
    if not name:
        return None, []
    out = []
    for role in world.commitment_roles.get(name, ()):
        rid = bb.get(f"{name}.{role}")
        if "[" in role and isinstance(rid, str) and rid in world.setups:
            out.append((role, rid))
    return bb.get("current.commitment.role"), out


def heuristic(world: Any, robot: str, name: str, bb: Any) -> Any:
    """``free_position`` or ``open_receiver`` for ``robot`` (None when undefined)."""
    me = bb.get("self.position", world.setups[robot].pose[:2])
    positions = bb.get("team.positions") or {robot: me}
    role, members = _members(world, robot, bb)
    if name == "free_position":
        spots = world.receive_positions
        mine = [(r, rid) for r, rid in members if r.split("[")[0] == (role or "").split("[")[0]]
        if not mine or role not in {r for r, _ in mine}:
            return min(spots, key=lambda s: (math.dist(me, s), s))
        pts = [me if rid == robot else positions.get(rid, me) for _, rid in mine]
        if len(pts) > len(spots):
            return min(spots, key=lambda s: (math.dist(me, s), s))
        k = [r for r, _ in mine].index(role)
        return spots[assign_positions(pts, spots)[k]]
    if name == "open_receiver":
        mates = [(r, rid) for r, rid in members if rid != robot and rid in positions]
        if not mates:
            return None
        team = world.setups[robot].team
        truth = world._truth_at(world.now)
        opponents = [(t.x, t.y) for rid, t in truth.items() if world.setups[rid].team != team]
        pick = most_open(me, [positions[rid] for _, rid in mates], opponents)
        return positions[mates[pick][1]]
    return None
