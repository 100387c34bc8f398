"""Run a scenario on the field with the decision engine: :func:`run_scenario`.

Cheap enough to call thousands of times: nothing is plotted, nothing is written and no
history is kept unless asked (``trace=`` a sink for the tick records, ``record=True``
for the paths, the observed ball and the replay frames). The seed gives two
independent streams, one for the engine (radio, robots) and one for the world
(sensing, kicker, wander), so the same seed gives the same run, byte for byte.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from relbeh_dsl import ir
from runtime.engine import RobotSpec, RuleBook, RunSummary, Simulation
from runtime.field.fieldworld import TEAM_POSE_KEY, BallSetup, FieldWorld, RobotSetup
from runtime.field.scenario import (
    Scenario,
    ScenarioError,
    check_until,
    primitive_call,
    with_overrides,
)
from runtime.individual import RoleRule
from runtime.radio import BurstLoss, Crash, Partition, RadioConfig
from runtime.trace import TickRecord

_EMPTY_VOCABULARY = ir.Vocabulary(name="soccer")


@dataclass
class RunResult:
    """What one run did: its summary, the ball's events and the per-robot story."""

    scenario: str
    seed: int
    t_end: float
    #: the stop rule's event that ended the run, or "duration" (the scenario's time
    #: limit) or "until" (the caller's)
    stopped_by: str
    summary: RunSummary
    #: ball events (kicked, captured, bumped, lost, out, goal) as JSON-ready dicts
    events: list[dict[str, Any]]
    #: per robot: (t, commitment, state, primitive) at every change
    changes: dict[str, list[tuple[float, str | None, str | None, str | None]]]
    #: per commitment end: the engine's Ended records as dicts
    ends: list[dict[str, Any]]
    outcome: dict[str, Any]
    #: the scenario's radio faults (burst, partitions, crashes) as JSON-ready dicts, so
    #: that a summary can say what the radio did to the commitment
    radio_faults: list[dict[str, Any]] = field(default_factory=list)
    world: FieldWorld | None = None  # only when record=True
    frames: list[dict[str, Any]] = field(default_factory=list)

    def to_json(self) -> dict[str, Any]:
        return {
            "scenario": self.scenario,
            "seed": self.seed,
            "t_end": round(self.t_end, 4),
            "stopped_by": self.stopped_by,
            "ticks": self.summary.ticks,
            "commitments": _commitment_summary(self.ends),
            "changes": {r: [list(c) for c in cs] for r, cs in self.changes.items()},
            "radio": self.summary.radio,
            "radio_faults": self.radio_faults,
            "conflicts": self.summary.conflicts,
            "events": self.events,
            "outcome": self.outcome,
        }


def _commitment_summary(ends: list[dict[str, Any]]) -> list[dict[str, Any]]:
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


def build_world(
    scenario: Scenario,
    seed: np.random.SeedSequence | int,
    record: bool = False,
    modules: Sequence[ir.Module] = (),
) -> FieldWorld:
    """The field of a scenario (robots at their start poses, the ball, the noise)."""
    robots = [
        RobotSetup(r.id, r.team, r.player_role, tuple(r.pose), r.home) for r in scenario.robots
    ]
    b = scenario.ball
    return FieldWorld(
        robots,
        BallSetup(tuple(b.position), tuple(b.velocity), b.held_by),
        seed=seed,
        geometry=scenario.field,
        physics=scenario.physics,
        noise=scenario.noise,
        estimation=scenario.estimation,
        control=scenario.control,
        receive_positions=scenario.receive_positions,
        attack={k: float(v) for k, v in scenario.attack.items()},
        commitment_roles={c.name: tuple(c.roles) for m in modules for c in m.commitments},
        symbols={
            s.name: (s.point.x, s.point.y)
            for m in modules
            for s in m.vocabulary.symbols
            if s.point is not None
        },
        record=record,
    )


def merged_vocabulary(
    vocabularies: Sequence[ir.Vocabulary], rulebook: RuleBook | None = None
) -> ir.Vocabulary:
    """One vocabulary with every name of the behaviour files' vocabularies (the first
    definition of a name wins). With a ``rulebook``, the same inputs give the same object
    (kept by the RuleBook, which caches by identity, so each condition compiles once
    across runs); without one, a new object each call."""
    distinct: list[ir.Vocabulary] = []
    for v in vocabularies:
        if all(v is not d and v != d for d in distinct):
            distinct.append(v)
    if not distinct:
        return _EMPTY_VOCABULARY
    if len(distinct) == 1:
        return distinct[0]

    def union(field: str) -> tuple:
        seen: dict[str, object] = {}
        for v in distinct:
            for item in getattr(v, field):
                seen.setdefault(item if isinstance(item, str) else item.name, item)
        return tuple(seen.values())

    def make() -> ir.Vocabulary:
        return ir.Vocabulary(
            name="+".join(v.name for v in distinct),
            player_roles=union("player_roles"),
            symbols=union("symbols"),
            predicates=union("predicates"),
            quantities=union("quantities"),
            heuristics=union("heuristics"),
            primitives=union("primitives"),
        )

    return make() if rulebook is None else rulebook.derived(tuple(distinct), make)


def build_specs(
    scenario: Scenario, modules: Sequence[ir.Module], rulebook: RuleBook | None = None
) -> list[RobotSpec]:
    """One engine RobotSpec per scenario robot: its commitments and its policy (the
    merged vocabulary kept by ``rulebook``, if given)."""
    vocabulary = merged_vocabulary([m.vocabulary for m in modules], rulebook)
    commitments = [c for m in modules for c in m.commitments]
    # the organisational layer (§3.2): the files' player-role rules, first file first;
    # the scenario's player role is what a robot keeps when no rule holds
    role_rules = tuple(
        RoleRule(x.player_role, x.condition) for m in modules for x in m.organisation
    )
    policies = tuple(p for m in modules for p in m.policies) if role_rules else ()
    names = {c.name for c in commitments}
    specs = []
    for i, r in enumerate(scenario.robots):
        if r.commitments is not None:
            unknown = [c for c in r.commitments if c not in names]
            if unknown:
                raise ScenarioError(
                    [
                        (
                            f"robots[{i}].commitments",
                            f"no commitment {', '.join(map(repr, unknown))} in the behaviour files",
                        )
                    ]
                )
            mine = tuple(c for c in commitments if c.name in r.commitments)
        else:
            mine = tuple(commitments)
        if r.primitive is not None:
            call = primitive_call(r.primitive, vocabulary)
            policy = ir.IndividualPolicy(
                player_role=r.player_role, entries=(ir.PolicyEntry(primitive=call),)
            )
        else:
            policy = next((p for m in modules if (p := m.policy(r.player_role)) is not None), None)
        specs.append(
            RobotSpec(
                id=r.id,
                team=r.team,
                player_role=r.player_role,
                commitments=mine,
                policy=policy,
                vocabulary=vocabulary,
                policies=policies,
                role_rules=role_rules,
                global_keys=(TEAM_POSE_KEY,),
            )
        )
    return specs


def radio_faults(scenario: Scenario) -> list[dict[str, Any]]:
    """The scenario's radio faults, one dict each: ``{"kind": "burst", "mean_good",
    "mean_bad", "loss"}``, ``{"kind": "partition", "from", "until", "groups"}``,
    ``{"kind": "crashed" | "silent" | "deaf", "robot", "at", "until"}``."""
    r = scenario.radio
    out: list[dict[str, Any]] = []
    if r.burst is not None:
        out.append({"kind": "burst", **r.burst.model_dump()})
    for p in r.partition:
        groups = [list(g) for g in p.groups]
        out.append({"kind": "partition", "from": p.start, "until": p.until, "groups": groups})
    for c in r.crash:
        out.append({"kind": c.kind, "robot": c.robot, "at": c.at, "until": c.until})
    return out


def radio_config(scenario: Scenario) -> RadioConfig:
    """The engine's radio for a scenario's ``[radio]`` section, faults included."""
    r = scenario.radio
    b = r.burst
    return RadioConfig(
        latency=tuple(r.latency),
        loss=r.loss,
        duplicate=r.duplicate,
        reorder=r.reorder,
        reorder_delay=tuple(r.reorder_delay),
        burst=None if b is None else BurstLoss(b.mean_good, b.mean_bad, b.loss),
        partitions=tuple(Partition(p.start, p.until, tuple(p.groups)) for p in r.partition),
        crashes=tuple(
            Crash(c.robot, c.at, c.until, silent=c.kind == "silent", deaf=c.kind == "deaf")
            for c in r.crash
        ),
    )


class _Stopper:
    """The scenario's stop rule over tick records and the world's ball events."""

    def __init__(self, scenario: Scenario, world: FieldWorld) -> None:
        self.rule = scenario.stop
        self.world = world
        self.seen_events = 0
        self.fired_at: float | None = None
        self.reason: str | None = None

    def __call__(self, rec: TickRecord) -> bool:
        if self.fired_at is None:
            self.reason = self._check(rec)
            if self.reason is not None:
                self.fired_at = rec.t
        return self.fired_at is not None and rec.t >= self.fired_at + self.rule.after - 1e-9

    def _check(self, rec: TickRecord) -> str | None:
        on, robot = self.rule.on, self.rule.robot
        events = self.world.events
        for e in events[self.seen_events :]:
            if e.kind in on and (robot is None or e.robot in (robot, None)):
                self.seen_events = len(events)
                return e.kind
        self.seen_events = len(events)
        for r in rec.robots:
            if robot is not None and r.id != robot:
                continue
            if "commitment_end" in on and r.ended:
                return "commitment_end"
            if "primitive_end" in on and r.status in ("success", "failure"):
                return "primitive_end"
        return None


def run_scenario(
    scenario: Scenario,
    seed: int | None = None,
    overrides: Sequence[str] = (),
    *,
    modules: Sequence[ir.Module] = (),
    until: float | None = None,
    trace: Callable[[TickRecord], Any] | None = None,
    record: bool = False,
    rulebook: RuleBook | None = None,
    progress: Callable[[float], Any] | None = None,
) -> RunResult:
    """Run ``scenario`` (with ``--set`` style ``overrides``) to its stop rule.

    ``modules`` are the compiled behaviour files (see :func:`runtime.field.scenario.load_modules`);
    pass one ``rulebook`` to many calls to compile conditions once. ``until`` replaces the
    scenario's duration. ``trace`` receives every tick record; ``record`` keeps the world
    (paths, observed ball, intercept points) and replay frames in the result.
    """
    scenario = with_overrides(scenario, overrides)
    if until is not None:
        until = check_until(until)
    seed = scenario.seed if seed is None else int(seed)
    engine_seed, world_seed = np.random.SeedSequence(seed).spawn(2)
    world = build_world(scenario, world_seed, record=record, modules=modules)
    rulebook = rulebook if rulebook is not None else RuleBook()
    sim = Simulation(
        world,
        build_specs(scenario, modules, rulebook),
        radio_config(scenario),
        engine_seed,
        1.0 / scenario.decision_rate,
        rulebook=rulebook,
    )
    stopper = _Stopper(scenario, world)
    changes: dict[str, list[tuple[float, str | None, str | None, str | None]]] = {
        r: [] for r in world.robot_ids
    }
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
        if record:
            frames.append(_frame(rec, world))
        if trace is not None:
            trace(rec)
        if progress is not None and rec.t >= next_report[0]:
            next_report[0] = rec.t + 0.5
            progress(rec.t)

    summary = sim.run(until if until is not None else scenario.duration, sink=sink, stop=stopper)
    if progress is not None:
        progress(summary.t_end)
    outcome = world.outcome()
    return RunResult(
        scenario=scenario.name,
        seed=seed,
        t_end=summary.t_end,
        stopped_by=stopper.reason
        if summary.stopped
        else ("duration" if until is None else "until"),
        summary=summary,
        events=[e.to_json() for e in world.events],
        changes=changes,
        ends=ends,
        outcome=outcome,
        radio_faults=radio_faults(scenario),
        world=world if record else None,
        frames=frames,
    )


def _frame(rec: TickRecord, world: FieldWorld) -> dict[str, Any]:
    phys = world.physics
    bx, by = phys.ball.position
    robots = []
    for r in rec.robots:
        body = phys.robots[r.id].body
        x, y = body.position
        robots.append(
            [
                r.id,
                round(x, 3),
                round(y, 3),
                round(body.angle, 3),
                r.commitment,
                r.role,
                r.state,
                r.primitive,
                r.status,
            ]
        )
    return {
        "t": round(world.now, 3),
        "ball": [round(bx, 3), round(by, 3)],
        "holder": phys.holder,
        "robots": robots,
    }
