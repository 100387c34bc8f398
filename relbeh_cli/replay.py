"""Replay a checker counterexample in the real runtime (``relbeh run --from-trace``).

``relbeh check --save-trace cex.json`` writes the shortest violating run, tick by tick,
with, for every robot and tick, one valuation of the free world atoms that makes the
rules fire as in the trace (``world``). :func:`run_from_trace` builds a scripted world
(sensed predicates and primitive results follow that valuation) and a scripted radio
(each sync message is lost, delayed or delivered as in the trace), runs the real
runtime (:mod:`runtime.engine`) for the trace's ticks and compares, tick by tick, each
robot's commitment state with the trace's. CLI-level code: it imports both halves.
"""

from __future__ import annotations

import builtins
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from relbeh_dsl import ir
from relbeh_dsl.compiler import compile_file


class ReplayError(ValueError):
    """The trace cannot be read, or names a file or commitment that does not exist."""


@dataclass
class ReplayTick:
    tick: int
    time: float
    runtime: dict[str, str]  # robot -> state in the runtime after the tick
    expected: dict[str, str]  # robot -> state in the trace after the tick

    @property
    def ok(self) -> bool:
        return self.runtime == self.expected


@dataclass
class ReplayResult:
    """What the runtime did on the scripted counterexample."""

    commitment: str
    property: str
    ticks: list[ReplayTick] = field(default_factory=list)
    records: list[Any] = field(default_factory=list)  # runtime.trace.TickRecord
    problems: list[str] = field(default_factory=list)  # what could not be scripted

    @builtins.property  # the field 'property' shadows the builtin in this class
    def diverged_at(self) -> int | None:
        return next((t.tick for t in self.ticks if not t.ok), None)

    @builtins.property
    def reproduced(self) -> bool:
        return bool(self.ticks) and self.diverged_at is None

    def to_json(self) -> dict[str, Any]:
        return {
            "commitment": self.commitment,
            "property": self.property,
            "reproduced": self.reproduced,
            "diverged_at": self.diverged_at,
            "problems": self.problems,
            "ticks": [
                {
                    "tick": t.tick,
                    "time": t.time,
                    "runtime": t.runtime,
                    "expected": t.expected,
                    "ok": t.ok,
                }
                for t in self.ticks
            ],
        }


#: The longest trace replayed, in ticks (the checker's shortest counterexamples are
#: tens of ticks long), and the decision periods a trace may name, in seconds.
MAX_TICKS = 100_000
TICK_RANGE = (1e-3, 60.0)


def load_trace(path: str | Path) -> dict[str, Any]:
    """The counterexample at ``path``, checked to have the shape ``relbeh check
    --save-trace`` writes; anything else raises :class:`ReplayError` naming the place."""
    from relbeh_dsl.compiler import SourceError, read_source

    try:
        doc = json.loads(read_source(path).decode("utf-8"), parse_constant=_no_constant)
    except (SourceError, ValueError, RecursionError) as exc:
        raise ReplayError(f"cannot read trace {path}: {exc}") from None
    if not isinstance(doc, dict) or doc.get("relbeh_trace") != 1:
        raise ReplayError(
            f"{path} is not a relbeh counterexample trace (relbeh check --save-trace)"
        )
    problem = _shape_problem(doc)
    if problem is not None:
        raise ReplayError(f"{path} is not a well-formed counterexample trace: {problem}")
    return doc


def _no_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a number a trace may hold")


_SCALAR = (str, int, float, bool, type(None))


def _shape_problem(doc: dict[str, Any]) -> str | None:
    """What is wrong with the shape of a trace document, or None."""
    for key in ("file", "commitment"):
        if not isinstance(doc.get(key), str):
            return f"'{key}' must be a string"
    if not isinstance(doc.get("property", ""), str):
        return "'property' must be a string"
    options = doc.get("options")
    tick = options.get("tick") if isinstance(options, dict) else None
    if not isinstance(tick, (int, float)) or not TICK_RANGE[0] <= tick <= TICK_RANGE[1]:
        return f"'options.tick' must be a number of seconds in [{TICK_RANGE[0]}, {TICK_RANGE[1]}]"
    ticks = doc.get("ticks")
    if not isinstance(ticks, list) or not 0 < len(ticks) <= MAX_TICKS:
        return f"'ticks' must be a list of 1 to {MAX_TICKS} ticks"
    for i, t in enumerate(ticks):
        where = f"ticks[{i}]"
        if not isinstance(t, dict) or type(t.get("tick")) is not int:
            return f"{where} must be an object with an integer 'tick'"
        if not 0 <= t["tick"] <= MAX_TICKS + 1:
            return f"{where}.tick is out of range"
        robots, channels = t.get("robots"), t.get("channels", {})
        if not isinstance(robots, dict) or not isinstance(channels, dict):
            return f"{where} must have 'robots' and 'channels' objects"
        for role, rec in robots.items():
            problem = _robot_problem(rec)
            if problem is not None:
                return f"{where}.robots.{role}: {problem}"
        for name, ch in channels.items():
            if not isinstance(ch, dict) or not all(
                isinstance(ch.get(k, []), list) and all(isinstance(m, str) for m in ch.get(k, []))
                for k in ("lost", "delayed", "delivered")
            ):
                return f"{where}.channels.{name}: lists of message names expected"
    return None


def _robot_problem(rec: Any) -> str | None:
    if not isinstance(rec, dict):
        return "an object expected"
    after = rec.get("after")
    if not isinstance(after, dict) or not isinstance(after.get("state"), str):
        return "'after.state' must be a string"
    events = rec.get("events", [])
    if not isinstance(events, list) or not all(isinstance(e, str) for e in events):
        return "'events' must be a list of strings"
    world = rec.get("world") or []
    if not isinstance(world, list):
        return "'world' must be a list"
    for a in world:
        atom = a.get("atom") if isinstance(a, dict) else None
        if (
            not isinstance(atom, list)
            or not atom
            or not all(isinstance(x, str) for x in atom)
            or not isinstance(a.get("value"), _SCALAR)
        ):
            return "each 'world' entry must be {atom: [names...], value: scalar}"
    return None


class _Script:
    """The trace's world valuations, indexed by (role, trace tick)."""

    def __init__(self, doc: dict[str, Any], robots: tuple[str, ...], vocab: ir.Vocabulary) -> None:
        self.robots = robots
        self.ticks = doc["ticks"]
        self.vocab = vocab
        self.problems: list[str] = []
        self.player_role: dict[str, str] = {}
        self.individual: set[str] = set()  # primitives the individual layer must run
        self.world: dict[tuple[str, int], dict[tuple, Any]] = {}
        #: the robot a request with a `to` heuristic names (trace event "addressed to X")
        self.addressee: dict[str, str] = {}
        for t in self.ticks:
            for role, rec in t["robots"].items():
                for e in rec.get("events", ()):
                    if e.startswith("addressed to "):
                        self.addressee[role] = e[len("addressed to ") :]
                val = {tuple(a["atom"]): a["value"] for a in rec.get("world") or ()}
                self.world[(role, t["tick"])] = val
                self._check(role, t["tick"], val)

    def _check(self, role: str, tick: int, val: dict[tuple, Any]) -> None:
        for atom, v in val.items():
            kind = atom[0]
            if kind == "prole":
                if self.player_role.setdefault(role, v) != v:
                    self.problems.append(
                        f"tick {tick}: {role} needs player role {v} (fixed: {self.player_role[role]})"
                    )
            elif kind == "cmp":
                self.problems.append(
                    f"tick {tick}: {role}: cannot script a comparison of sensed values"
                )
            elif kind == "cur" and v != "<other>":
                prim = self.vocab.primitive(v)
                if prim is None or prim.params:
                    self.problems.append(f"tick {tick}: {role}: cannot script running {v!r}")
                else:
                    self.individual.add(v)
            elif kind == "addressed" and v is not True:
                self.problems.append(
                    f"tick {tick}: {role}: the request must not be addressed to it"
                )
            elif kind == "pred":
                d = self.vocab.predicate(atom[1])
                if d is not None and d.key is None and d.definition is not None:
                    self.problems.append(
                        f"tick {tick}: {role}: cannot script defined predicate {atom[1]}"
                    )

    def value(self, role: str, tick: int, atom: tuple, default: Any = None) -> Any:
        return self.world.get((role, tick), {}).get(atom, default)

    def predicates(self, role: str, tick: int) -> dict[str, bool]:
        out: dict[str, bool] = {}
        for atom, v in self.world.get((role, tick), {}).items():
            if atom[0] == "pred":
                out[atom[1]] = bool(v)
        return out


def _replay_world(script: _Script, dt: float):
    from runtime.world import Status

    robots = script.robots
    keys = {p.name: p.key for p in script.vocab.predicates if p.key}
    default_role = script.vocab.player_roles[0] if script.vocab.player_roles else ""

    class ReplayPrimitive:
        """Returns, at runtime tick k, the status the trace needs seen at tick k + 1."""

        def __init__(self, robot: str, call: ir.PrimitiveCall) -> None:
            self.robot, self.name = robot, call.name

        def initialise(self) -> None:
            pass

        def update(self, now: float) -> Status:
            k = round(now / dt)
            want = script.value(self.robot, k + 2, ("status",), "running")
            return {"success": Status.SUCCESS, "failure": Status.FAILURE}.get(want, Status.RUNNING)

        def terminate(self, status: Status) -> None:
            pass

    class ReplayWorld:
        robot_ids = robots

        def __init__(self) -> None:
            self.now = 0.0

        def player_role(self, robot: str) -> str:
            return script.player_role.get(robot, default_role)

        def observe(self, robot: str, blackboard, now: float) -> None:
            preds = script.predicates(robot, round(now / dt) + 1)
            for name, key in keys.items():
                blackboard.set(key, preds.get(name, False), now)

        def make_primitive(self, robot: str, call: ir.PrimitiveCall, blackboard):
            return ReplayPrimitive(robot, call)

        def heuristic(self, robot: str, name: str, blackboard) -> Any:
            h = script.vocab.heuristic(name)
            if h is not None and h.type.type is ir.ValueType.ROBOT:
                if robot in script.addressee:
                    return script.addressee[robot]
                return next(r for r in robots if r != robot)
            return (0.0, 0.0)

        def predicate(self, robot: str, name: str, args: tuple, blackboard) -> bool:
            k = round(self.now / dt)
            if name.startswith(_RUN):  # the individual layer picks, at tick k, what runs at k+1
                return script.value(robot, k + 2, ("cur",)) == name[len(_RUN) :]
            return script.predicates(robot, k + 1).get(name, False)

        def advance(self, step: float) -> None:
            self.now = round(self.now + step, 9)

    return ReplayWorld()


def _replay_radio(script: _Script, config, teams: dict[str, str], rng, dt: float):
    from runtime.commitment import SyncMsg
    from runtime.radio import Radio

    class ReplayRadio(Radio):
        """Each sync message is lost, delayed a tick or delivered as the trace says."""

        def arrivals(self, sender: str, dst: str, payload: Any, now: float) -> tuple[float, ...]:
            k = round(now / dt)
            nxt = script.ticks[k + 1] if k + 1 < len(script.ticks) else None
            if type(payload) is SyncMsg and nxt is not None:
                ch = nxt.get("channels", {}).get(f"{sender}->{dst}", {})
                if payload.state in ch.get("lost", ()):
                    return ()
                if payload.state in ch.get("delayed", ()):
                    return (now + 2 * dt,)
            return (now + dt,)

    return ReplayRadio(config, teams, rng)


_RUN = "replay_runs_"


def _individual(script: _Script, role: str) -> tuple[ir.Vocabulary, ir.IndividualPolicy | None]:
    """The vocabulary plus one native predicate per primitive the script must run
    outside the Loop, and a policy running it (else a parameterless fallback), so that
    a primitive's status can be scripted in the setup phase as the checker assumes."""
    vocab = script.vocab
    names = sorted(script.individual)
    extra = tuple(ir.PredicateDef(name=_RUN + n) for n in names)
    vocab = vocab.model_copy(update={"predicates": vocab.predicates + extra})
    entries = [
        ir.PolicyEntry(
            primitive=ir.PrimitiveCall(name=n), condition=ir.PredicateCall(name=_RUN + n)
        )
        for n in names
    ]
    fallback = next(
        (p.name for p in vocab.primitives if not p.params and p.name == "standBy"), None
    )
    fallback = fallback or next((p.name for p in vocab.primitives if not p.params), None)
    if fallback is not None:
        entries.append(ir.PolicyEntry(primitive=ir.PrimitiveCall(name=fallback)))
    prole = script.player_role.get(role, vocab.player_roles[0] if vocab.player_roles else "")
    return vocab, (
        ir.IndividualPolicy(player_role=prole, entries=tuple(entries)) if entries else None
    )


def _runtime_state(sim, robot: str, left: dict[str, str]) -> str:
    if robot in left:
        return left[robot]
    rel, ctx = sim.relational(robot), sim.ctx(robot)
    if rel.cur is None:
        return "idle"
    if rel.requesting:
        return ir.REQUEST
    return ctx.state


def run_from_trace(
    path: str | Path, *, behaviour_file: str | Path | None = None, seed: int = 0
) -> ReplayResult:
    """Replay the counterexample at ``path`` in the runtime; compare state by state.

    ``behaviour_file`` overrides the ``.rb`` file named in the trace (resolved against
    the current directory, then the trace's directory). A trace whose records lack a
    field or hold a value of the wrong type is a :class:`ReplayError`, never a crash.
    """
    try:
        return _run_from_trace(path, behaviour_file, seed)
    except ReplayError:
        raise
    except (KeyError, TypeError, ValueError, AttributeError, IndexError) as exc:
        raise ReplayError(f"malformed trace: {type(exc).__name__}: {exc}") from None


def _run_from_trace(path: str | Path, behaviour_file: str | Path | None, seed: int) -> ReplayResult:
    import numpy as np

    from runtime.engine import RobotSpec, Simulation
    from runtime.radio import Crash, RadioConfig

    doc = load_trace(path)
    src = Path(behaviour_file or doc.get("file", ""))
    if not src.is_file():
        alt = Path(path).resolve().parent / src
        if not alt.is_file():
            raise ReplayError(f"cannot find the behaviour file {src} named by the trace")
        src = alt
    res = compile_file(src, pause_gc=True)
    if res.module is None or not res.ok:
        raise ReplayError(f"{src} does not compile")
    c = res.module.commitment(doc["commitment"])
    if c is None:
        raise ReplayError(f"no commitment {doc['commitment']!r} in {src}")
    # the trace's robot labels, the initiator first: the roles (two roles), A, B, ...
    robots = tuple(doc["ticks"][0]["robots"]) if doc["ticks"] else (c.initiator,)
    if len(robots) != len(c.roles):
        raise ReplayError(
            f"the trace has {len(robots)} robots but {c.name!r} has {len(c.roles)} roles"
        )
    missing = [
        f"tick {t['tick']}: {r}" for t in doc["ticks"] for r in robots if r not in t["robots"]
    ]
    if missing:
        raise ReplayError(f"the trace has no record of {missing[0]} (robots of {c.name!r})")
    dt = float(doc["options"]["tick"])
    script = _Script(doc, robots, res.module.vocabulary)
    out = ReplayResult(c.name, doc.get("property", ""), problems=list(script.problems))
    crashes = []
    for t in doc["ticks"]:
        for role, rec in t["robots"].items():
            if any(e.startswith("crashed (silent") for e in rec.get("events", ())):
                crashes.append(Crash(role, at=round((t["tick"] - 1) * dt, 9)))
    config = RadioConfig(latency=(dt, dt), crashes=tuple(crashes))
    world = _replay_world(script, dt)
    specs = []
    for r in robots:
        vocab, policy = _individual(script, r)
        specs.append(RobotSpec(r, "team", "", (c,), policy, vocab))
    sim = Simulation(world, specs, config, seed=seed, decision_period=dt)
    sim.radio = _replay_radio(
        script, config, {r: "team" for r in robots}, np.random.default_rng(seed), dt
    )
    left: dict[str, str] = {}
    instance = None
    # a progress counterexample spans instances (request, expire, request again): its
    # states are the robots' current ones, not those of the first instance
    every_instance = doc.get("property") == "progress"
    for t in doc["ticks"]:
        rec = sim.step()
        out.records.append(rec)
        for row in rec.robots:
            if instance is None and row.instance is not None:
                instance = row.instance
            for e in row.ended:
                if e.instance == instance and not every_instance:
                    left.setdefault(row.id, f"left({e.outcome})")
        got = {r: _runtime_state(sim, r, left) for r in robots}
        want = {r: t["robots"][r]["after"]["state"] for r in robots}
        out.ticks.append(ReplayTick(t["tick"], round(rec.t, 6), got, want))
    return out


def render_replay(r: ReplayResult) -> str:
    """Text: one line per tick, runtime vs trace, and the verdict."""
    lines = [f"replay of {r.commitment} ({r.property} counterexample) in the runtime:"]
    for p in r.problems:
        lines.append(f"  warning: {p}")
    for t in r.ticks:
        mark = "ok" if t.ok else "DIFFERS"
        row = ", ".join(f"{k} {v}" for k, v in t.runtime.items())
        exp = (
            ""
            if t.ok
            else "   (trace: " + ", ".join(f"{k} {v}" for k, v in t.expected.items()) + ")"
        )
        lines.append(f"  t={t.time:.1f}s tick {t.tick}: {row}  {mark}{exp}")
    if r.reproduced:
        lines.append(f"  => reproduced: the runtime took the counterexample's {len(r.ticks)} ticks")
    else:
        d = r.diverged_at
        lines.append(
            f"  => not reproduced: the runtime diverges at tick {d}" if d else "  => empty trace"
        )
    return "\n".join(lines)
