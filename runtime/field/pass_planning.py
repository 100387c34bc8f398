"""Pass heuristics beyond the thesis (issue 16), by vocabulary name.

``pass_target_direct``: the receiver's believed position itself. The thesis' pass
target (Fig 7.4) moves it 0.5 m sideways so that a receiver standing still takes the
ball from the side; a receiver that gets onto the ball's path and sets its closing
speed (the ``receive`` primitive) wants the ball aimed at it instead. With
``control.software.direct_target = false`` it is the thesis' ``pass_target``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from runtime.field import heuristics

Point = tuple[float, float]


def pass_target_direct(me: Point, receiver: Point, goal: Point, direct: bool = True) -> Point:
    """The point a pass is aimed at: the receiver (or, not ``direct``, Fig 7.4's)."""
    return receiver if direct else heuristics.pass_target(me, receiver, goal)


#: name -> f(me, receiver, goal, software config) for heuristics of the pass partner
PARTNER_HEURISTICS: Mapping[str, Callable[[Point, Point, Point, Any], Point]] = {
    "pass_target_direct": lambda me, receiver, goal, sw: pass_target_direct(
        me, receiver, goal, sw.direct_target
    ),
}
