"""What the joint model (:mod:`.team`) knows of a commitment before exploring.

The environment it is checked against (:class:`CheckOptions`), the state codes (the
commitment's states in IR order, then IDLE, Q_DONE / Q_FAILED / Q_NONE: left with that
outcome), the DAG as reachability bitmasks (Python ints: any number of states), the
timers in ticks, and the reactions a free world can choose at a decision.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from relbeh_dsl import ir

# reaction kinds
R_NONE, R_SWITCH, R_CONFLICT, R_REQUEST, R_ACCEPT = range(5)
# option flags
#: F_JOIN: the robot accepted (joined the instance) in this tick
F_CONFLICT, F_LOST, F_QUIT, F_SEND, F_JOIN = 1, 2, 4, 8, 16
# channel fates
FATE_DELIVER, FATE_LOSE, FATE_DELAY, FATE_OVERTAKE = 0, 1, 2, 3
FATE_NAMES = ("deliver", "lose", "delay", "deliver (overtaking)")


@dataclass(frozen=True)
class CheckOptions:
    """The environment a commitment is checked against.

    ``loss``: at most this many consecutive losses per direction (None: any number).
    ``dup`` / ``reorder``: a message may arrive one tick late (a duplicate of a lost
    original, or overtaken); the seq filter of protocol.md makes every other duplicate
    or stale copy a no-op. ``crash``: one robot may stop for good at any tick.
    ``tick``: the decision period, seconds. ``max_states``: the state budget.
    ``symmetry``: merge joint states that differ only by a renaming of interchangeable
    robots (docs/verification.md, "Symmetry"); verdicts and shortest counterexample
    lengths are the same either way, only the state count shrinks.
    """

    loss: int | None = 0
    dup: bool = False
    reorder: bool = False
    crash: bool = False
    max_states: int = 2_000_000
    tick: float = 0.1
    symmetry: bool = True

    @property
    def delay(self) -> bool:
        return self.dup or self.reorder


class ModelError(ValueError):
    """The commitment is outside what the joint model covers (e.g. not two roles)."""


@dataclass(frozen=True)
class Reaction:
    kind: int
    target: int = -1  # state index for R_SWITCH
    rules: tuple[str, ...] = ()  # rule ids that hold
    latch: int = 0  # the barrier latches after the tick (a commitment with barriers)


@dataclass
class Timers:
    repeat: int  # send a keep-alive when this many ticks passed since the last send
    timeout: int  # lost contact when the partner's last stamp is more than this old
    request: int  # an acceptor forgets a request whose stamp is more than this old
    expire: int  # a pending request expires when this many ticks old
    repeat_max: int
    #: a robot that left may accept again once this many ticks have passed
    #: (setup.minTimeDiff; only a superseded robot of an N-ary instance does)
    min_gap: int = 0

    @classmethod
    def of(cls, params: ir.CommParams, tick: float) -> Timers:
        return cls(
            repeat=max(1, math.ceil(params.contact_repeat / tick - 1e-9)),
            timeout=max(0, math.floor(params.contact_timeout / tick + 1e-9)),
            request=max(0, math.floor(params.request_timeout / tick + 1e-9)),
            expire=max(0, math.ceil(params.request_timeout / tick - 1e-9)),
            repeat_max=max(0, params.repeat_max),
            min_gap=max(0, math.ceil(params.setup_min_time_diff / tick - 1e-9)),
        )


class CommitmentIndex:
    """What both joint models (two robots here, N robots in :mod:`.team`) know of a
    commitment before exploring: state codes, the DAG as reachability bitmasks, the
    timers in ticks. Subclasses set ``commitment``, ``options`` and ``roles`` (the
    initiator first) and call :meth:`_index`."""

    commitment: ir.Commitment
    options: CheckOptions
    roles: tuple[str, ...]

    def _index(self) -> None:
        c = self.commitment
        if self.options.loss is not None and self.options.loss < 0:
            raise ModelError("the loss budget must be >= 0")
        self.names = tuple(s.name for s in c.states)
        idx = {n: i for i, n in enumerate(self.names)}
        for fixed in (ir.REQUEST, ir.ACCEPT, ir.DONE, ir.FAILED):
            if fixed not in idx:
                raise ModelError(f"commitment {c.name!r} has no {fixed!r} state")
        self.index = idx
        n = len(self.names)
        self.N = n
        self.NONE = n
        self.IDLE, self.Q_DONE, self.Q_FAILED, self.Q_NONE = n, n + 1, n + 2, n + 3
        self.REQ, self.ACC = idx[ir.REQUEST], idx[ir.ACCEPT]
        self.DONE, self.FAILED = idx[ir.DONE], idx[ir.FAILED]
        self.END = frozenset((self.DONE, self.FAILED))
        self.LOOP = frozenset(idx[s] for s in c.loop_states)
        self.tiebreak = idx[c.tiebreak] if c.tiebreak else -1
        self.timers = Timers.of(c.params, self.options.tick)
        self.heard_cap = max(self.timers.timeout, self.timers.request, self.timers.expire) + 1
        self.max_latency = 2 if self.options.delay else 1
        #: contact is measured from the send stamp, so a robot leaves at most
        #: contact.timeout + one tick after its partner's last message (protocol.md)
        self.solitude_bound = self.timers.timeout + 1
        self.reach = self._reach()

    # ----------------------------------------------------------------- DAG

    def _successors(self) -> dict[int, set[int]]:
        c, idx = self.commitment, self.index
        succ: dict[int, set[int]] = {i: set() for i in range(self.N)}
        succ[self.REQ].add(self.ACC)
        for s in c.states:
            for p in s.predecessors:
                if p in idx:
                    succ[idx[p]].add(idx[s.name])
        for r in c.rules:
            if r.target in (ir.DONE, ir.FAILED):
                for src in r.sources:
                    if src in idx:
                        succ[idx[src]].add(idx[r.target])
        return succ

    def _reach(self) -> tuple[int, ...]:
        """``reach[s]``: bitmask of states reachable from ``s`` (strictly)."""
        succ = self._successors()
        out = []
        for s in range(self.N):
            seen, todo = 0, list(succ[s])
            while todo:
                t = todo.pop()
                if not seen >> t & 1:
                    seen |= 1 << t
                    todo.extend(succ[t])
            out.append(seen & ~(1 << s))
        return tuple(out)

    def ahead(self, k: int, s: int) -> bool:
        """Partner state ``k`` is ahead of my state ``s``."""
        return k < self.N and bool(self.reach[s] >> k & 1)

    def behind(self, k: int, s: int) -> bool:
        return k < self.N and bool(self.reach[k] >> s & 1)

    def _switch_reactions(self, held_sets, rules, latches=None) -> tuple[Reaction, ...]:
        """The distinct reactions to the rule sets that can hold; only the rules of the
        highest priority among those holding count (docs/protocol.md). ``latches``,
        aligned with ``held_sets``, gives the barrier latches after each."""
        seen: dict[tuple, Reaction] = {}
        key: tuple[int, ...]  # (kind, target, latch), shorter without a target or latch
        for n, held in enumerate(held_sets):
            if held:
                top = max(rules[i].priority for i in held)
                held = [i for i in held if rules[i].priority == top]
            ordered = [rules[i] for i in sorted(held)]
            if latches is not None:
                lt = latches[n]
                targets = {rl.target for rl in ordered}
                if not targets:
                    key, rx = (R_NONE, -1, lt), Reaction(R_NONE, -1, (), lt)
                elif len(targets) == 1:
                    t = self.index[ordered[0].target]
                    key, rx = (R_SWITCH, t, 0), Reaction(R_SWITCH, t, (ordered[0].id,))
                else:
                    ids = tuple(rl.id for rl in ordered)
                    key, rx = (R_CONFLICT, -1, lt), Reaction(R_CONFLICT, -1, ids, lt)
                seen.setdefault(key, rx)
                continue
            targets = {rl.target for rl in ordered}
            if not targets:
                key, rx = (R_NONE,), Reaction(R_NONE)
            elif len(targets) == 1:
                t = self.index[ordered[0].target]
                key, rx = (R_SWITCH, t), Reaction(R_SWITCH, t, (ordered[0].id,))
            else:
                key, rx = (R_CONFLICT,), Reaction(R_CONFLICT, -1, tuple(rl.id for rl in ordered))
            seen.setdefault(key, rx)
        return tuple(sorted(seen.values(), key=lambda x: (x.kind, x.target, x.latch)))

    def committed(self, st: int) -> bool:
        return st < self.N

    def state_name(self, st: int) -> str:
        if st < self.N:
            return self.names[st]
        return ("idle", "left(done)", "left(failed)", "left(none)")[st - self.N]


def _setup_reactions(held_sets, rules, kind: int) -> tuple[Reaction, ...]:
    seen: dict[int, Reaction] = {}
    for held in held_sets:
        if held:
            seen.setdefault(kind, Reaction(kind, -1, (rules[min(held)].id,)))
        else:
            seen.setdefault(R_NONE, Reaction(R_NONE))
    return tuple(seen[k] for k in sorted(seen))
