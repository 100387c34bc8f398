"""The decision engine: robots, their layered decision loop, and the simulation clock.

A :class:`Simulation` owns everything of one run — blackboards, the radio, the random
generators (one ``SeedSequence`` spawned per robot and for the radio), the clock — and
drives a :class:`~runtime.world.World` it does not know the inside of. Per tick, per
robot in ``world.robot_ids`` order::

    world.observe -> radio delivery -> organisational layer (player role)
    -> relational layer (docs/protocol.md) -> individual layer -> primitive lifecycle

then, after all robots: radio flush, ``world.advance(decision_period)``, and the
:class:`~runtime.trace.TickRecord` of the tick is returned. Same seed, same records.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from runtime.blackboard import Blackboard, peer_key
from runtime.commitment import CompiledCommitment, Relational, SyncMsg
from runtime.conditions import ConditionCompiler, Ctx
from runtime.individual import Individual, Organisation, RoleRule, Runner
from runtime.radio import Radio, RadioConfig
from runtime.stack import Stack, make_relational
from runtime.trace import RobotTick, TickRecord
from runtime.world import World

if TYPE_CHECKING:
    from relbeh_dsl import ir


@dataclass(frozen=True)
class RobotSpec:
    """One robot of a run: who it is, what it may commit to, how it acts alone.

    ``player_role`` "" means: ask ``world.player_role``. ``policy`` is the individual
    layer for that player role; ``policies`` adds policies for other player roles when
    ``role_rules`` (organisational layer) may change it.
    """

    id: str
    team: str
    player_role: str
    commitments: tuple[ir.Commitment, ...]
    policy: ir.IndividualPolicy | None
    vocabulary: ir.Vocabulary
    policies: tuple[ir.IndividualPolicy, ...] = ()
    role_rules: tuple[RoleRule, ...] = ()
    global_keys: tuple[str, ...] = ()


class VarMsg(NamedTuple):
    """A global blackboard variable on the air (§5.1); stored by receivers at
    :func:`runtime.blackboard.peer_key` ``(sender, key)`` with the sender's stamp."""

    sender: str
    key: str
    value: Any
    stamp: float

    def nbytes(self) -> int:
        return 12 + len(self.sender) + len(self.key) + 8


_new_tick = tuple.__new__  # a RobotTick (or VarMsg) without NamedTuple's Python-level __new__


class RuleBook:
    """Compiled commitments and condition compilers, shared across simulations.

    Compiling is done once per (commitment, vocabulary) object (keyed by identity, with a
    reference kept so the ids stay valid) and per policies value; a sweep of thousands
    of trials passes one RuleBook to every :class:`Simulation` so set-up stays cheap.
    It holds no run state, and each cache is bounded (:attr:`LIMIT`).
    """

    #: entries kept per cache before it starts afresh (memory stays bounded)
    LIMIT = 256

    def __init__(self) -> None:
        self._comp: dict[int, tuple[ir.Vocabulary, ConditionCompiler]] = {}
        self._cc: dict[tuple[int, int], tuple[ir.Commitment, CompiledCommitment]] = {}
        self._ind: dict[tuple, tuple[ir.Vocabulary, Individual]] = {}
        self._derived: dict[tuple[int, ...], tuple[tuple[object, ...], Any]] = {}

    def derived(self, parts: tuple[object, ...], make: Callable[[], Any]) -> Any:
        """``make()`` once per tuple of objects (by identity, references kept): IR built
        from IR, such as a merged vocabulary, stays one object, so the caches above that
        key on identity compile it once."""
        key = tuple(id(p) for p in parts)
        hit = self._derived.get(key)
        if hit is not None and all(a is b for a, b in zip(hit[0], parts, strict=True)):
            return hit[1]
        if len(self._derived) >= self.LIMIT:
            self._derived.clear()
        value = make()
        self._derived[key] = (parts, value)
        return value

    def compiler(self, vocabulary: ir.Vocabulary) -> ConditionCompiler:
        hit = self._comp.get(id(vocabulary))
        if hit is None:
            if len(self._comp) >= self.LIMIT:
                self._comp.clear()
            hit = (vocabulary, ConditionCompiler(vocabulary))
            self._comp[id(vocabulary)] = hit
        return hit[1]

    def individual(
        self, policies: tuple[ir.IndividualPolicy, ...], vocabulary: ir.Vocabulary
    ) -> Individual:
        """The compiled individual layer for these policies (stateless, so shared)."""
        key = (policies, id(vocabulary))  # by value: callers often build policies afresh
        hit = self._ind.get(key)
        if hit is None:
            if len(self._ind) >= self.LIMIT:
                self._ind.clear()
            hit = (vocabulary, Individual(policies, self.compiler(vocabulary)))
            self._ind[key] = hit
        return hit[1]

    def commitment(self, c: ir.Commitment, vocabulary: ir.Vocabulary) -> CompiledCommitment:
        key = (id(c), id(vocabulary))
        hit = self._cc.get(key)
        if hit is None:
            if len(self._cc) >= self.LIMIT:
                self._cc.clear()  # bounded, however many commitment objects a sweep makes
            hit = (c, CompiledCommitment(c, self.compiler(vocabulary)))
            self._cc[key] = hit
        return hit[1]


@dataclass
class RunSummary:
    """What a run did, in bounded memory: counts, not histories."""

    t_end: float = 0.0
    ticks: int = 0
    ends: Counter = field(default_factory=Counter)  # (commitment, outcome, reason) -> n
    conflicts: int = 0
    conflict_rules: Counter = field(default_factory=Counter)  # "id,id" -> ticks in conflict
    radio: dict[str, dict[str, float]] = field(default_factory=dict)
    stopped: bool = False


class _Robot:
    __slots__ = ("bb", "ctx", "down", "id", "ind", "org", "rel", "runner", "team")

    def __init__(self, spec: RobotSpec, world: World, book: RuleBook) -> None:
        self.id = spec.id
        self.team = spec.team
        self.bb = Blackboard(spec.id)
        for k in spec.global_keys:
            self.bb.declare_global(k)
        comp = book.compiler(spec.vocabulary)
        self.ctx = Ctx(spec.id, self.bb, world)
        fixed = spec.player_role or world.player_role(spec.id)
        self.ctx.player_role = fixed
        self.org = Organisation(fixed, spec.role_rules, comp) if spec.role_rules else None
        ccs = tuple(book.commitment(c, spec.vocabulary) for c in spec.commitments)
        bb = self.bb
        rid = spec.id
        self.rel = make_relational(
            rid,
            ccs,
            self.ctx,
            lambda name: world.heuristic(rid, name, bb),
            lambda c: book.commitment(c, spec.vocabulary),
        )
        pols = ((spec.policy,) if spec.policy else ()) + tuple(spec.policies)
        self.ind = book.individual(pols, spec.vocabulary)
        self.runner = Runner(spec.id, world, self.bb, self.ctx)
        self.down = False


class Simulation:
    """One run: a world, a team of robots, a radio, a seed, a clock.

    ``now`` is the time of the next tick (``k * decision_period``, exact).
    """

    def __init__(
        self,
        world: World,
        robots: Sequence[RobotSpec],
        radio: RadioConfig | None = None,
        seed: int | np.random.SeedSequence = 0,
        decision_period: float = 0.1,
        *,
        rulebook: RuleBook | None = None,
    ) -> None:
        if decision_period <= 0:
            raise ValueError("decision_period must be positive")
        ids = tuple(world.robot_ids)
        specs = {s.id: s for s in robots}
        if len(specs) != len(robots) or set(specs) != set(ids):
            raise ValueError(
                f"robot specs {sorted(specs)} must name each of world.robot_ids {list(ids)} once"
            )
        self.world = world
        self.dt = float(decision_period)
        self.config = radio or RadioConfig()
        ss = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
        children = _children(ss, 1 + len(ids))
        #: one generator per robot (for worlds/primitives that want robot-local noise)
        self.rngs = {r: np.random.default_rng(s) for r, s in zip(ids, children[1:], strict=True)}
        book = rulebook or RuleBook()
        self._robots = tuple(_Robot(specs[r], world, book) for r in ids)
        self._by_id = {r.id: r for r in self._robots}
        self.radio = Radio(
            self.config, {r.id: r.team for r in self._robots}, np.random.default_rng(children[0])
        )
        self._k = 0
        self._now = 0.0
        self.summary = RunSummary()

    # ------------------------------------------------------------------ queries

    @property
    def now(self) -> float:
        return self._now

    def blackboard(self, robot_id: str) -> Blackboard:
        return self._by_id[robot_id].bb

    def relational(self, robot_id: str) -> Relational | Stack:
        """The robot's relational layer (read-only use: state, role, partners)."""
        return self._by_id[robot_id].rel

    def ctx(self, robot_id: str) -> Ctx:
        return self._by_id[robot_id].ctx

    def align(self, tick: int) -> None:
        """Make ``tick`` the next tick to run (``now = tick * decision_period``): a robot
        process on its team's wall clock (:mod:`runtime.deploy`) skips the ticks it was
        too late for. Never backwards."""
        if tick < self._k:
            raise ValueError(f"cannot go back from tick {self._k} to {tick}")
        self._k = tick
        self._now = round(tick * self.dt, 9)

    # ------------------------------------------------------------------ stepping

    def step(self) -> TickRecord:
        """One decision tick for every robot, then ``world.advance``; its record."""
        return self._tick(True)  # type: ignore[return-value]

    def _tick(self, record: bool) -> TickRecord | None:
        now = self._now
        radio = self.radio
        radio.begin_tick(now, self.dt)
        world = self.world
        down_now = radio.is_down
        deliver = radio.deliver
        send = radio.send
        for rb in self._robots:
            rid = rb.id
            rel = rb.rel
            if down_now(rid):
                if not rb.down:
                    rb.down = True
                    rb.runner.stop()
                    rel.events.append("down")
                deliver(rid, now)  # a crashed robot loses what arrives
                continue
            rb.down = False
            bb = rb.bb
            ctx = rb.ctx
            world.observe(rid, bb, now)
            ctx.now = now
            msgs = deliver(rid, now)
            if msgs:
                for m in msgs:
                    if type(m) is SyncMsg:
                        rel.receive(m, now)
                    else:  # a team mate's global variable; an overtaken copy is stale
                        key = peer_key(m.sender, m.key)
                        old = bb._data.get(key)
                        if old is None or old[1] <= m.stamp:
                            bb.set(key, m.value, m.stamp)
            if rb.org is not None:
                ctx.player_role = rb.org.choose(ctx)
            msg = rel.decide(now)
            if msg is not None:
                send(rid, msg.to, msg, msg.nbytes())
                extra = rel.extra
                if extra:  # one message per level of nested commitments
                    for m in extra:
                        send(rid, m.to, m, m.nbytes())
                    if isinstance(extra, list):  # always: only a Stack has extra messages
                        extra.clear()
            if rel.dirty:
                rel.publish(bb, now)
            rb.runner.step(rb.ind.select(ctx, rel), now)
            if bb._outbox:
                for key, value, stamp in bb.drain_outbox():
                    vm = _new_tick(VarMsg, (rid, key, value, stamp))
                    send(rid, None, vm, vm.nbytes())
        radio.flush(now)
        rows: list[RobotTick] | None = [] if record else None
        tc = radio.tick_counts
        summary = self.summary
        for rb in self._robots:
            rel = rb.rel
            ended, events = rel.ended, rel.events
            if rows is not None:
                ctx = rb.ctx
                c = tc[rb.id]
                cc = rel.cur
                rows.append(
                    _new_tick(
                        RobotTick,
                        (
                            rb.id,
                            cc.name if cc is not None else None,
                            rel.instance,
                            ctx.role,
                            ctx.state,
                            ctx.primitive,
                            ctx.status,
                            tuple(events) if events else (),
                            c[0],
                            c[1],
                            c[2],
                            tuple(ended) if ended else (),
                            not rb.down,
                        ),
                    )
                )
            if ended:
                for e in ended:
                    summary.ends[(e.commitment, e.outcome, e.reason)] += 1
                ended.clear()
            if events:
                for ev in events:
                    if ev.startswith("conflict:"):
                        summary.conflicts += 1
                        summary.conflict_rules[ev[9:]] += 1
                events.clear()
        world.advance(self.dt)
        self._k += 1
        self._now = round(self._k * self.dt, 9)  # exact multiples: no drift over long runs
        summary.ticks += 1
        summary.t_end = self._now
        return TickRecord(now, tuple(rows)) if rows is not None else None

    def run(
        self,
        until: float,
        sink: Callable[[TickRecord], Any] | None = None,
        stop: Callable[[TickRecord], bool] | None = None,
    ) -> RunSummary:
        """Tick until simulated time ``until`` (exclusive), or until ``stop(record)``.

        Each record goes to ``sink`` (e.g. a :class:`~runtime.trace.TraceWriter`) and is
        then dropped: memory does not grow with the length of the run.
        """
        need = sink is not None or stop is not None
        end_k = math.ceil(until / self.dt - 1e-9)  # the ticks at t < until
        while self._k < end_k:
            rec = self._tick(need)
            if rec is not None:
                if sink is not None:
                    sink(rec)
                if stop is not None and stop(rec):
                    self.summary.stopped = True
                    break
        self.summary.radio = self.radio.stats(self.summary.t_end)
        return self.summary


def _children(ss: np.random.SeedSequence, n: int) -> list[np.random.SeedSequence]:
    """What ``ss.spawn(n)`` returns on a fresh ``ss``, without advancing ``ss``: the
    same SeedSequence given twice gives the same run."""
    return [
        np.random.SeedSequence(ss.entropy, spawn_key=(*ss.spawn_key, i), pool_size=ss.pool_size)
        for i in range(n)
    ]
