"""The joint model of one commitment instance: two robots, two lossy channels, timers.

A joint state is one flat tuple of small ints (hashable, cheap)::

    (stA, knA, heardA, sentA, repA,  stB, knB, heardB, sentB, repB,
     inAB, lateAB, lostAB,  inBA, lateBA, lostBA,  crashed, alone)

Robot A is the initiator, B the first other role. ``st`` indexes the commitment's
states (request, accept, loop states, done, failed, in IR order) or one of IDLE (not
committed), Q_DONE / Q_FAILED / Q_NONE (left, with that outcome). ``kn`` is the
partner's last heard state (NONE if never); ``heard`` ticks since it was heard (for an
initiator still in request: ticks since the request); ``sent`` ticks since the last send
(saturating at contact.repeat); ``rep`` the repeat counter. A channel holds the message
sent last tick (``in``), a message delayed one extra tick (``late``, with --dup or
--reorder) and the run of consecutive losses (``lost``). ``crashed`` is 0, 1 (A) or 2
(B); ``alone`` counts ticks one robot has stayed committed after its partner left.

One joint tick = both robots run the step of docs/protocol.md on the messages sent in
the previous tick. Nondeterminism: each channel's fate (deliver, lose if the loss run
allows, delay), a crash, and each robot's world (which rules hold, see
:mod:`relbeh_dsl.verify.conditions`). The Promela exporter encodes exactly this step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from relbeh_dsl import ir
from relbeh_dsl.verify.conditions import Situation, outcomes, tests_partner_state

# reaction kinds
R_NONE, R_SWITCH, R_CONFLICT, R_REQUEST, R_ACCEPT = range(5)
# option flags
F_CONFLICT, F_LOST, F_QUIT, F_SEND = 1, 2, 4, 8
# channel fates
FATE_DELIVER, FATE_LOSE, FATE_DELAY, FATE_OVERTAKE = 0, 1, 2, 3
#: a delivered message is ``state`` (sent last tick) or ``state + LATE`` (two ticks ago);
#: ``+ EXTRA * (late + 1)``: the held-back message ``late`` arrived just before it
LATE = 256
EXTRA = 1024


@dataclass(frozen=True)
class CheckOptions:
    """The environment a commitment is checked against.

    ``loss``: at most this many consecutive losses per direction (None: any number).
    ``dup`` / ``reorder``: a message may arrive one tick late (a duplicate of a lost
    original, or overtaken); the seq filter of protocol.md makes every other duplicate
    or stale copy a no-op. ``crash``: one robot may stop for good at any tick.
    ``tick``: the decision period, seconds. ``max_states``: the state budget.
    """

    loss: int | None = 0
    dup: bool = False
    reorder: bool = False
    crash: bool = False
    max_states: int = 2_000_000
    tick: float = 0.1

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

    def _switch_reactions(self, held_sets, rules) -> tuple[Reaction, ...]:
        seen: dict[tuple, Reaction] = {}
        for held in held_sets:
            ordered = [rules[i] for i in sorted(held)]
            targets = {rl.target for rl in ordered}
            if not targets:
                key, rx = (R_NONE,), Reaction(R_NONE)
            elif len(targets) == 1:
                t = self.index[ordered[0].target]
                key, rx = (R_SWITCH, t), Reaction(R_SWITCH, t, (ordered[0].id,))
            else:
                key, rx = (R_CONFLICT,), Reaction(R_CONFLICT, -1, tuple(rl.id for rl in ordered))
            seen.setdefault(key, rx)
        return tuple(sorted(seen.values(), key=lambda x: (x.kind, x.target)))

    def committed(self, st: int) -> bool:
        return st < self.N

    def state_name(self, st: int) -> str:
        if st < self.N:
            return self.names[st]
        return ("idle", "left(done)", "left(failed)", "left(none)")[st - self.N]


@dataclass
class JointModel(CommitmentIndex):
    """The joint model of ``commitment`` under ``options`` (see the module doc)."""

    commitment: ir.Commitment
    options: CheckOptions
    names: tuple[str, ...] = field(init=False)
    timers: Timers = field(init=False)

    def __post_init__(self) -> None:
        c = self.commitment
        if len(c.roles) != 2:
            raise ModelError(
                f"the joint model covers two-role commitments; {c.name!r} has {len(c.roles)}"
            )
        self.roles = (c.initiator, next(r for r in c.roles if r != c.initiator))
        self._index()
        self.reactions = self._reactions()
        self.missing = self._missing()
        self._ropt: dict = {}
        self._copt: dict = {}

    #: robots in the model (the generic interface shared with :class:`.team.TeamModel`)
    robots = 2

    def label(self, x: int) -> str:
        """How traces and messages name robot ``x``: its role."""
        return self.roles[x]

    # ----------------------------------------------------------------- reactions

    def situation(self, r: int, st: int, kn: int, prev: int = -1) -> Situation:
        """What robot ``r`` knows in state ``st`` believing its partner in ``kn``. The
        primitive running is the table's for ``st`` -- or for ``prev`` in the tick the
        robot followed from ``prev`` (the individual layer runs after the relational
        one, so the new primitive starts at the end of that tick)."""
        c = self.commitment
        state = "idle" if st == self.IDLE else self.names[st]
        prim = None
        run = st if prev < 0 else prev
        if run in self.LOOP:
            call = c.cell(self.roles[r], self.names[run])
            prim = call.name if call is not None else None
        known = self.names[kn] if kn < self.N else None
        return Situation(self.roles[r], self.roles[1 - r], state, known, prim)

    def _reactions(self) -> tuple[dict, dict]:
        """Per robot: situation key -> the reactions the world may choose from."""
        c = self.commitment
        out: tuple[dict, dict] = ({}, {})
        req_rules = tuple(s for s in c.setup if s.kind == "request")
        acc_rules = tuple(s for s in c.setup if s.kind == "accept")
        for r in (0, 1):
            if r == 0:
                held = outcomes(
                    tuple(s.condition for s in req_rules), self.situation(0, self.IDLE, self.NONE)
                )
                out[0][("idle",)] = _setup_reactions(held, req_rules, R_REQUEST)
            else:
                sit = self.situation(1, self.IDLE, self.REQ)
                held = outcomes(tuple(s.condition for s in acc_rules), sit)
                out[1][("idle",)] = _setup_reactions(held, acc_rules, R_ACCEPT)
            for st in range(self.N):
                if st in self.END:
                    continue
                name = self.names[st]
                rules = tuple(rl for rl in c.rules if name in rl.sources)
                for kn in range(self.N + 1):
                    sit = self.situation(r, st, kn)
                    held = outcomes(tuple(rl.condition for rl in rules), sit)
                    out[r][(st, kn)] = self._switch_reactions(held, rules)
                for prev in range(self.N):  # the tick of a follow from prev to st
                    if self.ahead(st, prev):
                        sit = self.situation(r, st, st, prev)
                        held = outcomes(tuple(rl.condition for rl in rules), sit)
                        out[r][(st, st, prev)] = self._switch_reactions(held, rules)
        return out

    def _missing(self) -> tuple[frozenset, frozenset]:
        """Per robot: (st, kn) pairs where the partner's state is neither ahead, behind
        nor equal, and no rule from ``st`` reacts to it (a missing reaction)."""
        c = self.commitment
        out = []
        for r in (0, 1):
            bad = set()
            for st in range(self.N):
                if st in self.END:
                    continue
                name = self.names[st]
                rules = [rl for rl in c.rules if name in rl.sources]
                for kn in range(self.N):
                    if kn == st or self.ahead(kn, st) or self.behind(kn, st):
                        continue
                    sit = self.situation(r, st, kn)
                    kname = self.names[kn]
                    if not any(
                        tests_partner_state(rl.condition, self.roles[1 - r], kname)
                        and any(0 in h for h in outcomes((rl.condition,), sit))
                        for rl in rules
                    ):
                        bad.add((st, kn))
            out.append(frozenset(bad))
        return out[0], out[1]

    # ----------------------------------------------------------------- states

    def initial(self) -> tuple[int, ...]:
        idle = (self.IDLE, self.NONE, 0, 0, 0)
        return idle + idle + (-1, -1, 0, -1, -1, 0, 0, 0)

    # ----------------------------------------------------------------- channel

    def channel_options(self, ch: tuple[int, int, int]) -> tuple[tuple, ...]:
        """Fates of one direction: (fate, delivered message, new late, new lost run)."""
        got = self._copt.get(ch)
        if got is not None:
            return got
        inflight, late, lost = ch
        loss = self.options.loss
        opts = []
        old = late + LATE if late >= 0 else -1  # sent two ticks ago
        if inflight < 0:
            opts.append((FATE_DELIVER, old, -1, 0 if late >= 0 else lost))
        else:
            if late >= 0:  # both arrive: in sending order, or the newer first (older stale)
                opts.append((FATE_DELIVER, inflight + EXTRA * (late + 1), -1, 0))
                opts.append((FATE_OVERTAKE, inflight, -1, 0))
            else:
                opts.append((FATE_DELIVER, inflight, -1, 0))
            if loss is None or lost < loss:
                run = 0 if (loss is None) else (1 if late >= 0 else lost + 1)
                opts.append((FATE_LOSE, old, -1, run))
            if self.options.delay:
                opts.append((FATE_DELAY, old, inflight, 0 if late >= 0 else lost))
        got = self._copt[ch] = tuple(opts)
        return got

    # ----------------------------------------------------------------- robot step

    def robot_options(self, r: int, loc: tuple, msg: int, log: list | None = None) -> tuple:
        """The robot's tick on delivered message ``msg`` (-1: none): a tuple of options
        ``(new local state, message sent or -1, flags, reaction)``, one per world choice.
        With ``log``, the events of every option are appended (for traces), and the
        situation key each option's world choice was made in (see :meth:`decision`)."""
        if log is None:
            key = (r, loc, msg)
            got = self._ropt.get(key)
            if got is None:
                got = self._ropt[key] = self._step(r, loc, msg, None)
            return got
        return self._step(r, loc, msg, log)

    def _step(self, r: int, loc: tuple, msg: int, log: list | None) -> tuple:
        st, kn, heard, sent, rep = loc
        T = self.timers
        N = self.N
        if st > N:  # left
            if log is not None:
                log.append([])
            return (((st, self.NONE, 0, 0, 0), -1, 0, None),)
        sent = sent + 1 if sent < T.repeat else T.repeat
        if st == self.IDLE:
            return self._idle(r, kn, heard, msg, log)
        heard = heard + 1 if heard < self.heard_cap else self.heard_cap
        ev: list[str] = []
        if msg >= 0:  # heard_at is the message's send stamp
            older, base = msg // EXTRA - 1, msg % EXTRA
            if older >= 0:
                ev.append(f"heard {self.names[older]} (late)")
                if self.behind(older, st):
                    rep = 0
            kn, heard = base % LATE, 1 + base // LATE
            if self.behind(kn, st):
                rep = 0
            ev.append(f"heard {self.names[kn]}" + (" (late)" if base >= LATE else ""))
        if st == self.REQ and kn == self.NONE:  # request pending, no accept yet
            if heard >= T.expire:
                return self._done(
                    log, [*ev, "request expired"], (self.Q_NONE, self.NONE, 0, 0, 0), -1, F_QUIT
                )
            if sent >= T.repeat:
                return self._done(log, [*ev, "keep-alive"], (st, kn, heard, 0, rep), st, F_SEND)
            return self._done(log, ev, (st, kn, heard, sent, rep), -1, 0)
        end = self.END
        if st in end and kn in end:
            tb = self.tiebreak
            if tb < 0 or st == kn:
                q = self.Q_DONE if st == self.DONE else self.Q_FAILED
                return self._done(
                    log, [*ev, "quit: both ended"], (q, self.NONE, 0, 0, 0), -1, F_QUIT
                )
            if st != tb:
                ev.append(f"tiebreak -> {self.names[tb]}")
                return self._done(log, ev, (tb, kn, heard, 0, 0), tb, F_SEND)
        if heard > T.timeout:
            if st in end:
                q = self.Q_DONE if st == self.DONE else self.Q_FAILED
                return self._done(
                    log,
                    [*ev, "quit: lost contact (in end state)"],
                    (q, self.NONE, 0, 0, 0),
                    -1,
                    F_QUIT,
                )
            ev.append("lost contact -> failed (sent once), quit")
            return self._done(
                log, ev, (self.Q_FAILED, self.NONE, 0, 0, 0), self.FAILED, F_QUIT | F_LOST | F_SEND
            )
        send = False
        key: tuple = (st, kn)
        if self.ahead(kn, st):
            ev.append(f"follow -> {self.names[kn]}")
            key = (kn, kn, st)
            st, rep, send = kn, 0, True
        elif rep < T.repeat_max and self.behind(kn, st):
            rep += 1
            send = True
            ev.append(f"resend ({rep}/{T.repeat_max})")
        if st in end:
            if not send and sent >= T.repeat:
                send = True
                ev.append("keep-alive")
            if send:
                return self._done(log, ev, (st, kn, heard, 0, rep), st, F_SEND)
            return self._done(log, ev, (st, kn, heard, sent, rep), -1, 0)
        opts = []
        for rx in self.reactions[r][key]:
            e = list(ev)
            self._key_log(log, key)
            flags = 0
            if rx.kind == R_SWITCH:
                e.append(f"switch -> {self.names[rx.target]} [{rx.rules[0]}]")
                opts.append(((rx.target, kn, heard, 0, 0), rx.target, F_SEND, rx))
            else:
                if rx.kind == R_CONFLICT:
                    e.append("conflict: " + ", ".join(rx.rules))
                    flags = F_CONFLICT
                s2 = send
                if not s2 and sent >= T.repeat:
                    s2 = True
                    e.append("keep-alive")
                if s2:
                    opts.append(((st, kn, heard, 0, rep), st, flags | F_SEND, rx))
                else:
                    opts.append(((st, kn, heard, sent, rep), -1, flags, rx))
            if log is not None:
                log.append(e)
        return tuple(opts)

    def _idle(self, r: int, kn: int, heard: int, msg: int, log: list | None) -> tuple:
        T = self.timers
        rx_all = self.reactions[r][("idle",)]
        ev: list[str] = []
        if r == 1:
            if msg >= 0 and msg % LATE == self.REQ:
                kn, heard = self.REQ, 1 + (msg % EXTRA) // LATE
                ev.append("heard request")
            elif kn == self.REQ:
                heard += 1
            if kn != self.REQ or heard > T.request:
                if log is not None:
                    log.append(ev + (["request forgotten"] if kn == self.REQ else []))
                return (((self.IDLE, self.NONE, 0, 0, 0), -1, 0, None),)
        opts = []
        for rx in rx_all:
            e = list(ev)
            self._key_log(log, ("idle",))
            if rx.kind == R_REQUEST:
                e.append(f"request [{rx.rules[0]}]")
                opts.append(((self.REQ, self.NONE, 0, 0, 0), self.REQ, F_SEND, rx))
            elif rx.kind == R_ACCEPT:
                e.append(f"accept [{rx.rules[0]}]")
                opts.append(((self.ACC, kn, heard, 0, 0), self.ACC, F_SEND, rx))
            else:
                opts.append(((self.IDLE, kn, heard if kn == self.REQ else 0, 0, 0), -1, 0, rx))
            if log is not None:
                log.append(e)
        return tuple(opts)

    @staticmethod
    def _key_log(log: list | None, key: tuple) -> None:
        if log is not None:
            log.append(("decision", key))

    def decision(self, r: int, key: tuple) -> tuple[tuple, Situation]:
        """The rules (switch, or setup for ``("idle",)``) and the situation behind the
        world choice made at ``key``: what a replay must make true or false."""
        c = self.commitment
        if key == ("idle",):
            kind = "request" if r == 0 else "accept"
            rules = tuple(x for x in c.setup if x.kind == kind)
            kn = self.NONE if r == 0 else self.REQ
            return rules, self.situation(r, self.IDLE, kn)
        st, kn = key[0], key[1]
        prev = key[2] if len(key) == 3 else -1
        rules = tuple(rl for rl in c.rules if self.names[st] in rl.sources)
        return rules, self.situation(r, st, kn, prev)

    @staticmethod
    def _done(log: list | None, ev: list, loc: tuple, out: int, flags: int) -> tuple:
        if log is not None:
            log.append(ev)
        return ((loc, out, flags, None),)

    # ----------------------------------------------------------------- properties

    def inform_gap(self, s: tuple, x: int) -> bool:
        """Robot ``x`` ended but its partner, still working in the commitment, does not
        know it, nothing is in flight and ``x`` will not resend: the end switch did not
        reach the partner (the resend burst was lost)."""
        o = 5 * x
        xs, xkn, xrep = s[o], s[o + 1], s[o + 4]
        crashed = s[16]
        if crashed == x + 1:
            return False
        if xs == self.Q_DONE:
            e, quit_ = self.DONE, True
        elif xs == self.Q_FAILED:
            e, quit_ = self.FAILED, True
        elif xs in self.END:
            e, quit_ = xs, False
        else:
            return False
        p = 5 * (1 - x)
        ys, ykn = s[p], s[p + 1]
        if crashed == 2 - x or ys >= self.N or ys in self.END or ykn == e:
            return False
        ch = 10 if x == 0 else 13
        if s[ch] >= 0 or s[ch + 1] >= 0:
            return False
        return not (not quit_ and xrep < self.timers.repeat_max and self.behind(xkn, xs))

    def phantom(self, s: tuple) -> bool:
        """Someone runs a Loop state while the partner never committed."""
        for x in (0, 1):
            if s[5 * x] in self.LOOP:
                y = 5 * (1 - x)
                ys = s[y]
                if ys in (self.IDLE, self.Q_NONE) or (ys == self.REQ and s[y + 1] == self.NONE):
                    return True
        return False

    def disagree(self, s: tuple) -> bool:
        a, b = s[0], s[5]
        return s[16] == 0 and {a, b} == {self.Q_DONE, self.Q_FAILED}

    def missing_reaction(self, s: tuple) -> int:
        """1 + robot index of a robot facing a missing reaction, or 0."""
        for x in (0, 1):
            if s[16] != x + 1 and (s[5 * x], s[5 * x + 1]) in self.missing[x]:
                return x + 1
        return 0

    def out(self, s: tuple) -> bool:
        """Both robots are outside the commitment (idle, left or crashed)."""
        crashed = s[16]
        return all(s[5 * x] >= self.N or crashed == x + 1 for x in (0, 1))


def _setup_reactions(held_sets, rules, kind: int) -> tuple[Reaction, ...]:
    seen: dict[int, Reaction] = {}
    for held in held_sets:
        if held:
            seen.setdefault(kind, Reaction(kind, -1, (rules[min(held)].id,)))
        else:
            seen.setdefault(R_NONE, Reaction(R_NONE))
    return tuple(seen[k] for k in sorted(seen))
