"""The pass heuristics of thesis §7.4, as pure functions of believed positions.

Coordinates are field coordinates with the origin at the centre and x towards the
opponent goal (the thesis' ISocRob frame has y towards the goal; its receive positions
(±1.2, 3) are therefore (3, ±1.2) here, scaled with the field when it is resized).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

Point = tuple[float, float]


def side_of_line(a: Point, b: Point, p: Point) -> float:
    """Positive when ``p`` is left of the directed line a -> b, negative right, 0 on it."""
    return (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])


def pass_target(kicker: Point, receiver: Point, goal: Point, shift: float = 0.5) -> Point:
    """The receiver's position moved ``shift`` metres in y towards the line from the
    kicker to the goal centre (Fig 7.4), so the receiver takes the ball from the side.

    Extension: the shift stops at the line rather than crossing it."""
    kx, ky = kicker
    gx, gy = goal
    rx, ry = receiver
    line_y = ky if abs(gx - kx) < 1e-09 else ky + (gy - ky) * (rx - kx) / (gx - kx)
    gap = line_y - ry
    return (rx, ry + math.copysign(min(shift, abs(gap)), gap))


def pass_partner(me: str, positions: Mapping[str, Point], goal: Point) -> str | None:
    """The team mate (not ``me``) closest to the opponent goal; ties by robot id."""
    best: tuple[float, str] | None = None
    for rid, (x, y) in positions.items():
        if rid == me:
            continue
        key = (math.hypot(goal[0] - x, goal[1] - y), rid)
        if best is None or key < best:
            best = key
    return None if best is None else best[1]


def receive_position(
    me: Point, kicker: Point | None, goal: Point, candidates: Sequence[Point]
) -> Point:
    """The nearest candidate that the receiver reaches without crossing the line from
    the kicker to the goal centre (Fig 7.5); the nearest overall if none qualifies."""
    by_distance = sorted(candidates, key=lambda c: (math.hypot(c[0] - me[0], c[1] - me[1]), c))
    if kicker is None:
        return by_distance[0]
    mine = side_of_line(kicker, goal, me)
    for c in by_distance:
        if side_of_line(kicker, goal, c) * mine >= 0:
            return c
    return by_distance[0]


def closest_to_ball(me: str, positions: Mapping[str, Point], ball: Point) -> bool:
    """Whether ``me`` is the team's closest robot to ``ball`` (ties by robot id)."""
    bx, by = ball
    best_d, best = math.inf, ""
    for rid, (x, y) in positions.items():
        d = (x - bx) ** 2 + (y - by) ** 2
        if d < best_d or (d == best_d and rid < best):
            best_d, best = d, rid
    return best == me
