"""The first tick where two traces diverge, and what differs there.

For comparing a run before and after a change (a behaviour edit, a new seed, a new
version of the engine): :func:`diff_traces` walks two streams of tick records in
lockstep and stops at the first tick whose time, robots or any robot's fields differ.
It reads each trace once, lazily, so memory stays flat however long the runs.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from typing import Any

#: the robot fields of a tick record, in the order a difference is reported
ROBOT_FIELDS = (
    "commitment",
    "instance",
    "role",
    "state",
    "primitive",
    "status",
    "events",
    "sent",
    "lost",
    "delivered",
    "ended",
    "up",
)


@dataclass(frozen=True, slots=True)
class Difference:
    """One field that differs: ``robot`` None for the tick itself (its time, its robots)."""

    robot: str | None
    field: str
    a: Any
    b: Any

    def to_json(self) -> dict[str, Any]:
        return {"robot": self.robot, "field": self.field, "a": self.a, "b": self.b}


@dataclass(frozen=True)
class TraceDiff:
    """The outcome of comparing trace A with trace B."""

    #: tick records read from each trace (up to the divergence and a little past it)
    ticks_a: int
    ticks_b: int
    #: index (0-based) and time of the first differing tick, None when the traces agree
    tick: int | None = None
    t: float | None = None
    differences: tuple[Difference, ...] = ()
    #: header ``meta`` keys whose values differ (scenario, seed, overrides...)
    meta: tuple[Difference, ...] = ()
    #: the last tick both traces agree on, as (index, time), None when they differ at once
    last_same: tuple[int, float] | None = None
    t_end: tuple[float | None, float | None] = field(default=(None, None))

    @property
    def same(self) -> bool:
        return self.tick is None

    def to_json(self) -> dict[str, Any]:
        return {
            "same": self.same,
            "ticks": {"a": self.ticks_a, "b": self.ticks_b},
            "t_end": {"a": self.t_end[0], "b": self.t_end[1]},
            "divergence": None
            if self.same
            else {
                "tick": self.tick,
                "t": self.t,
                "last_same": None
                if self.last_same is None
                else {"tick": self.last_same[0], "t": self.last_same[1]},
                "differences": [d.to_json() for d in self.differences],
            },
            "meta": [d.to_json() for d in self.meta],
        }


def tick_differences(
    a: dict[str, Any], b: dict[str, Any], ignore: Iterable[str] = ()
) -> list[Difference]:
    """What differs between two tick records (dicts as a trace file holds them)."""
    skip = set(ignore)
    out: list[Difference] = []
    if a.get("t") != b.get("t") and "t" not in skip:
        out.append(Difference(None, "t", a.get("t"), b.get("t")))
    ra = {r.get("id"): r for r in a.get("robots", ())}
    rb = {r.get("id"): r for r in b.get("robots", ())}
    if list(ra) != list(rb):
        out.append(Difference(None, "robots", list(ra), list(rb)))
    for rid in (r for r in ra if r in rb):
        x, y = ra[rid], rb[rid]
        for f in ROBOT_FIELDS:
            if f in skip:
                continue
            vx, vy = _field(x, f), _field(y, f)
            if vx != vy:
                out.append(Difference(rid, f, vx, vy))
    return out


def _field(robot: dict[str, Any], name: str) -> Any:
    if name == "up":
        return robot.get("up", True)
    if name in ("ended", "events"):
        return robot.get(name, [])
    return robot.get(name)


def diff_traces(
    meta_a: dict[str, Any],
    records_a: Iterable[dict[str, Any]],
    meta_b: dict[str, Any],
    records_b: Iterable[dict[str, Any]],
    ignore: Iterable[str] = (),
) -> TraceDiff:
    """Compare two traces (header ``meta`` and tick records) up to their first divergence.

    A trace that ends while the other goes on diverges at the first tick it lacks (the
    difference's field is ``"ended"``). Both traces are read to their end, to count them."""
    ignore = tuple(ignore)
    meta = tuple(
        Difference(None, k, meta_a.get(k), meta_b.get(k))
        for k in sorted(set(meta_a) | set(meta_b))
        if meta_a.get(k) != meta_b.get(k)
    )
    it_a, it_b = iter(records_a), iter(records_b)
    n = 0
    last: tuple[int, Any] | None = None  # the time as the trace wrote it
    while True:
        a, b = next(it_a, None), next(it_b, None)
        if a is None and b is None:
            end = None if last is None else last[1]
            return TraceDiff(n, n, meta=meta, last_same=last, t_end=(end, end))
        diffs = (
            [Difference(None, "ended", a is None, b is None)]
            if a is None or b is None
            else tick_differences(a, b, ignore)
        )
        if diffs:
            here = a if a is not None else b
            assert here is not None  # both ended is handled above
            na, ta = _rest(it_a, a, n, last)
            nb, tb = _rest(it_b, b, n, last)
            return TraceDiff(
                na,
                nb,
                tick=n,
                t=here.get("t"),
                differences=tuple(diffs),
                meta=meta,
                last_same=last,
                t_end=(ta, tb),
            )
        assert a is not None  # no difference: neither trace ended
        last = (n, a.get("t"))
        n += 1


def _rest(
    it: Iterator[dict[str, Any]],
    current: dict[str, Any] | None,
    n: int,
    last: tuple[int, float] | None,
) -> tuple[int, float | None]:
    """How many records a trace has in all, and its last time, given that ``n`` came
    before ``current`` (None: the trace has ended)."""
    if current is None:
        return n, None if last is None else last[1]
    count, t = n + 1, current.get("t")
    for rec in it:
        count, t = count + 1, rec.get("t")
    return count, t
