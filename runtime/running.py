"""Running a scenario of any world to its stop rule: :func:`run_world`, :class:`RunResult`.

The field (:func:`runtime.field.run.run_scenario`), the scripted world and plug-in
worlds (:func:`run_scripted`) all end here: a :class:`~runtime.engine.Simulation` ticks
until the stop rule fires or the duration ends, and the records become a
:class:`RunResult` (per-robot state changes, commitment ends, radio counts) without
keeping the history unless asked (``trace`` sink, ``frame`` hook).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from runtime.engine import RunSummary, Simulation
from runtime.trace import TickRecord

Change = tuple[float, str | None, str | None, str | None]


@dataclass
class RunResult:
    """What one run did: its summary, the world's events and the per-robot story."""

    scenario: str
    seed: int
    t_end: float
    #: the stop rule's event that ended the run, or "duration" (the scenario's time
    #: limit) or "until" (the caller's)
    stopped_by: str
    summary: RunSummary
    #: the world's events (the field's ball events) as JSON-ready dicts
    events: list[dict[str, Any]]
    #: per robot: (t, commitment, state, primitive) at every change
    changes: dict[str, list[Change]]
    #: per commitment end: the engine's Ended records as dicts
    ends: list[dict[str, Any]]
    outcome: dict[str, Any]
    #: the scenario's radio faults (burst, partitions, crashes) as JSON-ready dicts, so
    #: that a summary can say what the radio did to the commitment
    radio_faults: list[dict[str, Any]] = field(default_factory=list)
    world: Any = None  # only when record=True
    frames: list[dict[str, Any]] = field(default_factory=list)
    #: the world's kind ("field", "scripted", a plug-in's name)
    world_kind: str = "field"

    def to_json(self) -> dict[str, Any]:
        return {
            "scenario": self.scenario,
            "world": self.world_kind,
            "seed": self.seed,
            "t_end": round(self.t_end, 4),
            "stopped_by": self.stopped_by,
            "ticks": self.summary.ticks,
            "commitments": commitment_summary(self.ends),
            "changes": {r: [list(c) for c in cs] for r, cs in self.changes.items()},
            "radio": self.summary.radio,
            "radio_faults": self.radio_faults,
            "conflicts": self.summary.conflicts,
            "events": self.events,
            "outcome": self.outcome,
        }


def commitment_summary(ends: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Commitment ends grouped per instance, each robot's outcome, and the instance's
    outcome (``mixed`` when the robots disagree)."""
    by_instance: dict[tuple[str, str], dict[str, Any]] = {}
    for e in ends:
        key = (e["commitment"], e["instance"])
        entry = by_instance.setdefault(
            key, {"commitment": e["commitment"], "instance": e["instance"], "robots": {}}
        )
        entry["robots"][e["robot"]] = {
            "role": e["role"],
            "outcome": e["outcome"],
            "reason": e["reason"],
            "started": round(e["started"], 4),
            "t": round(e["t"], 4),
        }
    out = []
    for entry in by_instance.values():
        outcomes = {r["outcome"] for r in entry["robots"].values()}
        entry["outcome"] = outcomes.pop() if len(outcomes) == 1 else "mixed"
        out.append(entry)
    return out


class Stopper:
    """A stop rule (``on`` events, ``after`` seconds more, restricted to ``robot``) over
    tick records and, when given, ``world_events()``: the world's events so far (objects
    with ``kind`` and ``robot``)."""

    def __init__(
        self,
        on: Sequence[str],
        after: float,
        robot: str | None,
        world_events: Callable[[], Sequence[Any]] | None = None,
    ) -> None:
        self.on, self.after, self.robot = tuple(on), float(after), robot
        self.world_events = world_events
        #: whether a tick record can fire the rule (else only the world's events can)
        self._on_robots = "commitment_end" in self.on or "primitive_end" in self.on
        self.seen_events = 0
        self.fired_at: float | None = None
        self.reason: str | None = None

    def stopped_by(self, stopped: bool, until: float | None) -> str:
        """What ended the run: the rule's reason when it ``stopped`` the run (it only
        answers true once a reason is set), else the bound (``duration`` or ``until``)."""
        if stopped and self.reason is not None:
            return self.reason
        return "duration" if until is None else "until"

    def __call__(self, rec: TickRecord) -> bool:
        if self.fired_at is None:
            self.reason = self._check(rec)
            if self.reason is not None:
                self.fired_at = rec.t
        return self.fired_at is not None and rec.t >= self.fired_at + self.after - 1e-9

    def _check(self, rec: TickRecord) -> str | None:
        on, robot = self.on, self.robot
        if self.world_events is not None:
            events = self.world_events()
            if len(events) > self.seen_events:  # only the events new since the last tick
                for e in events[self.seen_events :]:
                    if e.kind in on and (robot is None or e.robot in (robot, None)):
                        self.seen_events = len(events)
                        return e.kind
                self.seen_events = len(events)
        if not self._on_robots:
            return None
        for r in rec.robots:
            if robot is not None and r.id != robot:
                continue
            # a robot superseded in a race for a role, or a nested commitment's end (its id
            # has a '/'), is not the commitment ending
            if "commitment_end" in on and any(
                e.reason != "superseded" and "/" not in e.instance for e in r.ended
            ):
                return "commitment_end"
            if "primitive_end" in on and r.status in ("success", "failure"):
                return "primitive_end"
        return None


@dataclass
class RunStory:
    """What :func:`run_world` gathered: the summary, the changes, the ends, the frames."""

    summary: RunSummary
    changes: dict[str, list[Change]]
    ends: list[dict[str, Any]]
    frames: list[dict[str, Any]]


def run_world(
    sim: Simulation,
    until: float,
    stop: Callable[[TickRecord], bool] | None = None,
    *,
    trace: Callable[[TickRecord], Any] | None = None,
    frame: Callable[[TickRecord], dict[str, Any]] | None = None,
    progress: Callable[[float], Any] | None = None,
    observer: Callable[[TickRecord, Simulation, Any], Any] | None = None,
) -> RunStory:
    """Tick ``sim`` until ``until`` or ``stop``; ``trace`` gets every record, ``frame``
    turns each into a replay frame, ``progress(t)`` is called every half second, and
    ``observer(record, sim, world)`` after every tick (read-only; it may block)."""
    changes: dict[str, list[Change]] = {r: [] for r in sim.world.robot_ids}
    last: dict[str, tuple[str | None, str | None, str | None]] = {}
    ends: list[dict[str, Any]] = []
    frames: list[dict[str, Any]] = []
    next_report = [0.0]

    def sink(rec: TickRecord) -> None:
        for r in rec.robots:
            now = (r.commitment, r.state, r.primitive)
            if last.get(r.id) != now:
                last[r.id] = now
                changes[r.id].append((round(rec.t, 4), *now))
            for e in r.ended:
                ends.append(e._asdict())
        if frame is not None:
            frames.append(frame(rec))
        if trace is not None:
            trace(rec)
        if observer is not None:
            observer(rec, sim, sim.world)
        if progress is not None and rec.t >= next_report[0]:
            next_report[0] = rec.t + 0.5
            progress(rec.t)

    summary = sim.run(until, sink=sink, stop=stop)
    if progress is not None:
        progress(summary.t_end)
    return RunStory(summary, changes, ends, frames)
