"""What ``relbeh robot`` and ``relbeh team`` share: a scenario's team, ready to deploy.

:func:`load_team` loads and checks a scenario (any world whose kind can ``build`` its
parts: the field, the scripted world, a plug-in's), and gives each robot's engine spec
(as the world's own runs make it: the field's robots share ``team.pose``), the radio
faults the transport injects, the decision period, and the names the world process
evaluates for the robots (heuristics, native predicates without arguments).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any


class TeamError(ValueError):
    """A scenario that cannot be deployed (exit 2)."""


@dataclass
class Team:
    kind: Any
    scenario: Any
    modules: list[Any]
    registry: Any
    specs: dict[str, Any]
    radio: Any
    period: float
    heuristics: tuple[str, ...]
    natives: tuple[str, ...]
    name: str
    #: robot -> team time at which ``relbeh team`` kills its process (kill -9): the
    #: scenario's ``[[radio.crash]]`` entries of kind ``crashed`` with no ``until``
    kills: dict[str, float]
    #: the stop rule's world events (``stop.on`` beyond commitment and primitive ends,
    #: e.g. the field's ``captured``): the world process watches for these
    world_stops: tuple[str, ...] = ()

    def world_server_parts(self, seed: int) -> Any:
        """The world of the scenario, built as ``relbeh run`` would (seeded)."""
        return self.kind.build(self.scenario, seed, self.modules, self.registry).world


def load_team(path: str | Path, overrides: tuple[str, ...] = (), *, processes: bool = True) -> Team:
    """The deployable team of a scenario (:class:`TeamError` if it cannot be deployed).

    ``processes``: one process per robot (``relbeh team --transport zenoh``), where the
    transport injects only per-copy faults and a crash is a SIGKILL; False for the
    simulated radio in one process (``--transport sim``), which models every fault."""
    from relbeh_cli.cmd_run import prepare_any
    from relbeh_dsl.diagnostics import has_errors
    from runtime.field.kind import standard_registry
    from runtime.needs import needs
    from runtime.scenario import RobotEntry, radio_config, robot_specs

    registry = standard_registry()
    kind, sc, modules, diags = prepare_any(path, overrides, registry)
    if has_errors(diags):
        raise TeamError("; ".join(d.message for d in diags if d.severity.value == "error"))
    if kind.build is None:
        raise TeamError(
            f"the {kind.name} world cannot run as its own process: its world kind has no "
            "build (docs/plugins.md, docs/deploy.md)"
        )
    teams = {r.team for r in sc.robots}
    if len(teams) != 1:
        raise TeamError(f"one team per deployment; this scenario has {sorted(teams)}")
    if kind.specs is not None:
        specs = kind.specs(sc, modules)
    else:
        specs = robot_specs(
            [RobotEntry(r.id, r.team, r.player_role, r.commitments) for r in sc.robots], modules
        )
    need = needs(modules, {r.player_role for r in sc.robots})
    natives_with_args = sorted(
        p.name
        for m in modules
        for p in m.vocabulary.predicates
        if p.name in need.natives and p.params
    )
    if natives_with_args:
        raise TeamError(
            "native predicates with arguments cannot be evaluated across processes yet: "
            + ", ".join(natives_with_args)
        )
    kills: dict[str, float] = {}
    for c in sc.radio.crash if processes else ():
        if c.kind != "crashed" or c.until is not None:
            raise TeamError(
                f"radio.crash for {c.robot}: only a crash for good (kind crashed, no until) "
                "can be done to a process (it is killed with SIGKILL)"
            )
        kills[c.robot] = min(c.at, kills.get(c.robot, c.at))
    if processes and (sc.radio.burst is not None or sc.radio.partition):
        raise TeamError("burst loss and partitions are not injected across processes yet")
    return Team(
        kind=kind,
        scenario=sc,
        modules=modules,
        registry=registry,
        specs={s.id: s for s in specs},
        radio=radio_config(sc),
        period=1.0 / sc.decision_rate,
        heuristics=tuple(sorted(need.heuristics)),
        natives=tuple(sorted(need.natives)),
        name=teams.pop(),
        kills=kills,
        world_stops=tuple(e for e in sc.stop.on if e not in ("commitment_end", "primitive_end")),
    )


class RobotStop:
    """A robot's own stop rule: its part of a commitment over (done or failed; a
    superseded request is not an end of the robot's part), then ``stop.after`` more."""

    def __init__(self, scenario: Any) -> None:
        self.after = float(scenario.stop.after)
        self.on_end = "commitment_end" in scenario.stop.on
        self.ended_at: float | None = None

    def __call__(self, rec: Any) -> bool:
        ended = self.ended_at is None and self.on_end
        if ended and any(e.outcome != "none" for e in rec.robots[0].ended):
            self.ended_at = rec.t
        return self.ended_at is not None and rec.t >= self.ended_at + self.after - 1e-9


def node_report(node: Any, cpu_s: float) -> dict[str, Any]:
    """What a robot's node says at the end: ticks, lateness (ms), frames accepted and
    dropped per reason, injected losses, CPU seconds, messages sent."""
    lat = sorted(node.times.lateness)

    def q(p: float) -> float:
        return lat[min(len(lat) - 1, int(p * len(lat)))] if lat else float("nan")

    faults = getattr(node.transport, "faults", None)
    return {
        "robot": node.id,
        "ticks": node.sim.summary.ticks,
        "skipped": node.times.skipped,
        "lateness_ms": {"p50": 1e3 * q(0.5), "p99": 1e3 * q(0.99), "max": 1e3 * q(1.0)},
        "accepted": node.verifier.accepted,
        "dropped": dict(node.verifier.dropped),
        "injected_lost": faults.lost if faults else 0,
        "max_loss_run": dict(faults.max_run) if faults else {},
        "cpu_s": cpu_s,
        "sent": node.radio.counts[node.id].sent,
    }
