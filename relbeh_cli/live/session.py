"""What a live run shows and how it is paced: :class:`LiveSession`.

The simulation runs in the caller's thread; :meth:`LiveSession.observe` is its
``observer`` (see :func:`runtime.field.run.run_scenario`) and is the only place the run
waits: while paused, until a step, or to keep to the chosen speed. Everything the page
needs is kept here, bounded, under one condition variable: the state changes per robot
(the timeline), the radio's totals, a log of notable events, sampled positions (the
trails) and the latest frame. The server's threads read it with :meth:`updates_since`.

Positions are sampled, not recorded every tick: a frame is built only when a reader
asked for one since the last (the page draws at most :data:`FPS` frames a second), when
the run pauses, or every tick in real time, so a run at full speed pays almost nothing
for being watched.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

#: updates per second the page is sent at most. The target is that the page draws 30
#: frames a second; it draws on the display's beat (requestAnimationFrame, 60 Hz) when an
#: update came, so a cap of exactly 30 gives 29 and some (two updates landing in one
#: display frame are drawn once): the cap leaves a margin above the target
FPS = 40
#: speeds the page offers (simulated seconds per wall second; 0 means as fast as possible)
SPEEDS = (0.1, 0.25, 0.5, 1.0, 2.0, 5.0, 10.0, 0.0)
BREAKPOINTS = ("state", "lost", "conflict")
#: bounds on what is kept for late readers (oldest dropped first)
MAX_CHANGES = 20_000
MAX_LOG = 500
MAX_TRAIL = 3_000


@dataclass
class _Store:
    """Append-only lists with a base offset, so readers keep cursors while old items go."""

    cap: int
    items: list[Any] = field(default_factory=list)
    base: int = 0

    def add(self, item: Any) -> None:
        self.items.append(item)
        if len(self.items) > self.cap:
            drop = len(self.items) - self.cap
            del self.items[:drop]
            self.base += drop

    @property
    def end(self) -> int:
        return self.base + len(self.items)

    def since(self, cursor: int) -> list[Any]:
        return self.items[max(0, cursor - self.base) :]


class LiveSession:
    """One live run: its robots, its controls and what happened so far.

    ``frame_of(record, world)`` builds a frame (``runtime.field.run.frame_of``);
    ``meta`` is what the page needs to draw the field (``render.html.field_meta``) plus
    the title. ``clock`` and ``sleep`` are injectable for tests.
    """

    def __init__(
        self,
        meta: dict[str, Any],
        frame_of: Callable[[Any, Any], dict[str, Any]],
        *,
        paused: bool = True,
        speed: float = 1.0,
        breakpoints: tuple[str, ...] = (),
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.meta = meta
        self.robots = list(meta["robots"])
        self._frame_of = frame_of
        self._clock = clock
        self.cond = threading.Condition()
        self.paused = paused
        self.speed = speed
        self.breakpoints = set(breakpoints)
        self.reason: str | None = "starts paused: press play or step" if paused else None
        self.ended = False
        self.closing = False
        self.version = 0
        self.t = 0.0
        self.ticks = 0
        self.frame: dict[str, Any] | None = None
        self.changes = _Store(MAX_CHANGES)
        self.log = _Store(MAX_LOG)
        self.trail = _Store(MAX_TRAIL)
        self.radio = [[0, 0, 0] for _ in self.robots]
        self.summary: str | None = None
        self._last: list[tuple | None] = [None] * len(self.robots)
        self._step = False
        self._want_frame = True
        self._anchor: tuple[float, float] | None = None  # (wall, simulated) at speed start
        self._latest: tuple[Any, Any] | None = None  # the last tick's (record, world)

    # ------------------------------------------------------------------ the run's side

    def observe(self, record: Any, sim: Any, world: Any) -> None:
        """After every tick: note what happened, draw if asked, then wait as needed."""
        t = record.t
        hit = self._note(record)
        with self.cond:
            self.t, self.ticks = t, self.ticks + 1
            self._latest = (record, world)
            if self._step:
                self._step, self.paused, self.reason = False, True, "stepped"
            if hit is not None:
                self.paused, self.reason = True, f"break: {hit[1]}"
            if self._want_frame or self.paused or 0 < self.speed <= 2:
                self._want_frame = False
                self.frame = self._frame_of(record, world)
                self.trail.add([t, [[r[1], r[2]] for r in self.frame["robots"]]])
            self.version += 1
            self.cond.notify_all()
            while self.paused and not self._step and not self.closing:
                self._anchor = None
                self.cond.wait()
            self._pace(t)

    def _pace(self, t: float) -> None:
        """Wait (with the condition held) until wall time catches up with ``t`` at the
        chosen speed; a change of speed, a pause or a step starts a new anchor."""
        if self.speed <= 0 or self.closing:
            self._anchor = None
            return
        now = self._clock()
        if self._anchor is None:
            self._anchor = (now, t)
            return
        wall0, sim0 = self._anchor
        due = wall0 + (t - sim0) / self.speed
        while not self.closing and not self.paused and self._anchor is not None:
            left = due - self._clock()
            if left <= 0:
                return
            self.cond.wait(min(left, 0.25))

    def _note(self, record: Any) -> tuple[str, str] | None:
        """Record the tick's state changes, radio counts and notable events; the first
        event of a kind with a breakpoint set (``state``, ``lost``, ``conflict``) as
        ``(kind, text)``, or None."""
        t = record.t
        hits: list[tuple[str, str]] = []
        first = self.ticks == 0
        for i, r in enumerate(record.robots):
            now = (r.commitment, r.state, r.primitive)
            if now != self._last[i]:
                was, self._last[i] = self._last[i], now
                with self.cond:
                    self.changes.add([i, t, r.commitment, r.state, r.primitive])
                if not first and (was is None or was[:2] != now[:2]):
                    hits.append(("state", f"state change: {r.id} {_where(was)} -> {_where(now)}"))
            if r.sent or r.lost or r.delivered:
                tot = self.radio[i]
                tot[0] += r.sent
                tot[1] += r.lost
                tot[2] += r.delivered
                if r.lost:
                    hits.append(("lost", f"lost message: {r.id} lost {r.lost}"))
            for e in r.events:
                if e.startswith("conflict:"):
                    hits.append(("conflict", f"rule conflict: {r.id} {e[9:]}"))
                elif e.startswith("end:"):
                    hits.append(("end", f"commitment end: {r.id} {e[4:]}"))
        if not hits:
            return None
        with self.cond:
            for kind, text in hits:
                self.log.add({"t": t, "kind": kind, "text": text})
        return next((h for h in hits if h[0] in self.breakpoints), None)

    def finish(self, summary: str) -> None:
        """The run is over: say so to every reader (with the last tick's frame)."""
        with self.cond:
            if self._latest is not None and (self.frame is None or self.frame["t"] != self.t):
                self.frame = self._frame_of(*self._latest)
                self.trail.add([self.t, [[r[1], r[2]] for r in self.frame["robots"]]])
            self._latest = None
            self.ended, self.paused, self.summary = True, False, summary
            self.reason = "the run is over"
            self.version += 1
            self.cond.notify_all()

    def close(self) -> None:
        """Stop waiting for anything (the process is going)."""
        with self.cond:
            self.closing = True
            self.version += 1
            self.cond.notify_all()

    # ------------------------------------------------------------------ the page's side

    def control(self, action: str, value: Any = None) -> str | None:
        """Apply a control request; None when applied, else what is wrong with it."""
        with self.cond:
            if action == "pause":
                self.paused, self.reason = True, "paused"
            elif action == "play":
                self.paused, self.reason = False, None
            elif action == "step":
                if not self.paused:
                    return "step needs a paused run"
                self._step = True
            elif action == "speed":
                if not isinstance(value, (int, float)) or isinstance(value, bool):
                    return "speed must be a number"
                if float(value) not in SPEEDS:
                    return f"speed must be one of {', '.join(map(str, SPEEDS))}"
                self.speed = float(value)
                self._anchor = None
            elif action == "breakpoints":
                if not isinstance(value, list) or not all(v in BREAKPOINTS for v in value):
                    return f"breakpoints must be a list of {', '.join(BREAKPOINTS)}"
                self.breakpoints = set(value)
            else:
                return f"unknown action {action!r}"
            self.version += 1
            self.cond.notify_all()
        return None

    def status(self) -> dict[str, Any]:
        return {
            "version": self.version,
            "t": self.t,
            "ticks": self.ticks,
            "paused": self.paused,
            "speed": self.speed,
            "breakpoints": sorted(self.breakpoints),
            "reason": self.reason,
            "ended": self.ended,
            "summary": self.summary,
        }

    def updates_since(self, cursor: tuple[int, int, int, int], timeout: float):
        """Wait up to ``timeout`` s for news after ``cursor`` (version, changes, log,
        trail); ``(update or None, new cursor)``. Asks the run for a fresh frame."""
        version, nc, nl, nt = cursor
        with self.cond:
            self._want_frame = True
            if self.version == version and not self.closing:
                self.cond.wait(timeout)
            if self.version == version:
                return None, cursor
            update = {
                "status": self.status(),
                "frame": self.frame,
                "changes": self.changes.since(nc),
                "log": self.log.since(nl),
                "trail": self.trail.since(nt),
                "radio": [list(r) for r in self.radio],
            }
            return update, (self.version, self.changes.end, self.log.end, self.trail.end)


def _where(state: tuple | None) -> str:
    if state is None or state[1] is None:
        return "-"
    return f"{state[0]}.{state[1]}"
