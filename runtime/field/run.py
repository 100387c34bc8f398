"""Run a scenario on the field with the decision engine: :func:`run_scenario`.

Cheap enough to call thousands of times: nothing is plotted, nothing is written and no
history is kept unless asked (``trace=`` a sink for the tick records, ``record=True``
for the paths, the observed ball and the replay frames). The seed gives two
independent streams, one for the engine (radio, robots) and one for the world
(sensing, kicker, wander), so the same seed gives the same run, byte for byte.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from runtime.engine import RobotSpec, RuleBook, Simulation
from runtime.field.fieldworld import TEAM_POSE_KEY, BallSetup, FieldWorld, RobotSetup
from runtime.field.load import check_until, primitive_call
from runtime.radio import RadioConfig
from runtime.running import RunResult, Stopper, run_world
from runtime.scenario import (
    RobotEntry,
    merged_vocabulary,
    radio_config,
    radio_faults,
    robot_specs,
    with_overrides,
)
from runtime.stack import with_inner
from runtime.trace import TickRecord

if TYPE_CHECKING:
    from relbeh_dsl import ir
    from runtime.field.scenario import Scenario


def build_world(
    scenario: Scenario,
    seed: np.random.SeedSequence | int,
    record: bool = False,
    modules: Sequence[ir.Module] = (),
) -> FieldWorld:
    """The field of a scenario (robots at their start poses, the ball, the noise)."""
    robots = [RobotSetup(r.id, r.team, r.player_role, r.pose, r.home) for r in scenario.robots]
    b = scenario.ball
    return FieldWorld(
        robots,
        BallSetup(b.position, b.velocity, b.held_by),
        seed=seed,
        geometry=scenario.field,
        physics=scenario.physics,
        noise=scenario.noise,
        estimation=scenario.estimation,
        control=scenario.control,
        receive_positions=scenario.receive_positions,
        attack={k: float(v) for k, v in scenario.attack.items()},
        commitment_roles={
            c.name: tuple(c.roles) for m in modules for c in with_inner(m.commitments)
        },
        symbols={
            s.name: (s.point.x, s.point.y)
            for m in modules
            for s in m.vocabulary.symbols
            if s.point is not None
        },
        record=record,
    )


def build_specs(
    scenario: Scenario, modules: Sequence[ir.Module], rulebook: RuleBook | None = None
) -> list[RobotSpec]:
    """One engine RobotSpec per scenario robot: its commitments and its policy (or the
    one primitive a Chapter 8 set-up gives it; the merged vocabulary kept by
    ``rulebook``, if given)."""
    vocabulary = merged_vocabulary([m.vocabulary for m in modules], rulebook)
    entries = [
        RobotEntry(
            r.id,
            r.team,
            r.player_role,
            r.commitments,
            None if r.primitive is None else primitive_call(r.primitive, vocabulary),
        )
        for r in scenario.robots
    ]
    return robot_specs(entries, modules, global_keys=(TEAM_POSE_KEY,), rulebook=rulebook)


@dataclass(frozen=True)
class RunSetup:
    """Everything of a run that does not depend on its seed: the scenario with its
    overrides applied, the engine's robot specs, the radio. Built by
    :func:`prepare_run`; a sweep runs thousands of seeds from one (:func:`run_prepared`)."""

    scenario: Scenario
    modules: tuple[ir.Module, ...]
    specs: tuple[RobotSpec, ...]
    radio: RadioConfig
    radio_faults: tuple[dict[str, Any], ...]


def prepare_run(
    scenario: Scenario,
    overrides: Sequence[str] = (),
    modules: Sequence[ir.Module] = (),
    rulebook: RuleBook | None = None,
) -> RunSetup:
    """The seed-independent part of running ``scenario`` with ``overrides`` (the merged
    vocabulary of the specs kept by ``rulebook``, if given)."""
    scenario = with_overrides(scenario, overrides)
    return RunSetup(
        scenario,
        tuple(modules),
        tuple(build_specs(scenario, modules, rulebook)),
        radio_config(scenario),
        tuple(radio_faults(scenario)),
    )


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
    observer: Callable[[TickRecord, Simulation, FieldWorld], Any] | None = None,
) -> RunResult:
    """Run ``scenario`` (with ``--set`` style ``overrides``) to its stop rule.

    ``modules`` are the compiled behaviour files (see :func:`runtime.field.scenario.load_modules`);
    pass one ``rulebook`` to many calls to compile conditions once. ``until`` replaces the
    scenario's duration. ``trace`` receives every tick record; ``record`` keeps the world
    (paths, observed ball, intercept points) and replay frames in the result.
    ``observer`` is called after every tick with its record, the simulation and the world
    (for read-only use: an MCAP log of the blackboards, a live view; it may block to pause
    the run).
    """
    rulebook = rulebook if rulebook is not None else RuleBook()
    return run_prepared(
        prepare_run(scenario, overrides, modules, rulebook),
        seed,
        until=until,
        trace=trace,
        record=record,
        rulebook=rulebook,
        progress=progress,
        observer=observer,
    )


def run_prepared(
    setup: RunSetup,
    seed: int | None = None,
    *,
    until: float | None = None,
    trace: Callable[[TickRecord], Any] | None = None,
    record: bool = False,
    rulebook: RuleBook | None = None,
    progress: Callable[[float], Any] | None = None,
    observer: Callable[[TickRecord, Simulation, FieldWorld], Any] | None = None,
) -> RunResult:
    """:func:`run_scenario` for a :class:`RunSetup` (the same run, without redoing the
    seed-independent work; pass the ``rulebook`` the setup was prepared with). The field
    itself is built afresh for each seed: a pymunk space numbers its shapes as they are
    added and orders its collision pairs by those numbers, so a reset space would not
    step bit for bit like a new one."""
    scenario = setup.scenario
    if until is not None:
        until = check_until(until)
    seed = scenario.seed if seed is None else int(seed)
    engine_seed, world_seed = np.random.SeedSequence(seed).spawn(2)
    world = build_world(scenario, world_seed, record=record, modules=setup.modules)
    rulebook = rulebook if rulebook is not None else RuleBook()
    sim = Simulation(
        world,
        setup.specs,
        setup.radio,
        engine_seed,
        1.0 / scenario.decision_rate,
        rulebook=rulebook,
    )
    rule = scenario.stop
    stopper = Stopper(rule.on, rule.after, rule.robot, lambda: world.events)
    story = run_world(
        sim,
        until if until is not None else scenario.duration,
        stopper,
        trace=trace,
        frame=(lambda rec: frame_of(rec, world)) if record else None,
        progress=progress,
        observer=observer,
    )
    summary = story.summary
    return RunResult(
        scenario=scenario.name,
        seed=seed,
        t_end=summary.t_end,
        stopped_by=stopper.stopped_by(summary.stopped, until),
        summary=summary,
        events=[e.to_json() for e in world.events],
        changes=story.changes,
        ends=story.ends,
        outcome=world.outcome(),
        radio_faults=[dict(f) for f in setup.radio_faults],
        world=world if record else None,
        frames=story.frames,
    )


def frame_of(rec: TickRecord, world: FieldWorld) -> dict[str, Any]:
    """What the field looks like after the tick of ``rec``: ``{"t", "ball": [x, y],
    "holder", "robots": [[id, x, y, heading, commitment, role, state, primitive,
    status], ...]}`` (the frames of a replay)."""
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
