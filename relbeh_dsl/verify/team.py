"""The joint model of one commitment instance with N >= 2 roles: N robots, N(N-1) lossy
channels, timers (``relbeh check`` on a commitment of more than two roles).

One robot per role: robot 0 (label ``A``) is the initiator; robots 1..N-1 (``B``,
``C``, ...) are the team mates that may accept. Which role an acceptor takes is not
fixed: as in the runtime (``runtime/commitment.py``, docs/protocol.md) it takes the
first non-initiator role the request it heard shows unfilled, so two robots may answer
the same request for the same role. The initiator binds the first accept it hears for
a role; the loser is *superseded* when it hears the initiator name another robot for
its role, goes back to idle, and may accept a role the next request still shows
unfilled once ``setup.minTimeDiff`` has passed. The initiator commits when every role
is filled.

A robot's local state is one tuple (interned to an id by the explorer)::

    (st, role, kn, hd, sent, rep, aux, bind, order, to, pend, cool)

``st`` as in :mod:`.model` (a commitment state, IDLE, or left with an outcome);
``role`` the role index held (-1: none); ``kn[i]`` / ``hd[i]`` the state last heard
for role ``i`` and the age of that message's send stamp in ticks; ``sent`` ticks since
the last send; ``rep`` the repeat counter; ``aux`` the age of the pending request (an
idle acceptor) or of the own request (the initiator before it commits); ``bind[i]`` the
robot this robot believes fills role ``i`` (-1: unknown); ``order`` the roles in the
order first heard (the runtime's ``known`` dict order, which breaks "furthest ahead"
ties); ``to`` the robot a pending request is addressed to (-1: broadcast); ``pend`` the
roles of the request an idle acceptor heard (None: none); ``cool`` ticks since a
superseded robot left (saturating at ``setup.minTimeDiff``). Fields that cannot matter
in a state are canonical (0, NONE, -1), so equal behaviour is one state.

A message is ``(state, sender role, roles)``; ``roles`` (the sender's role -> robot
map) is kept for the initiator's messages only, the only ones whose map a receiver
reads. Channels are as in :mod:`.model`, one per ordered pair of robots; a broadcast
puts the message on every outgoing channel and each copy has its own fate; a request
addressed by a ``to`` heuristic travels on the addressee's channel only. With
``reduce`` (the default) the channels into a robot that left or crashed are emptied:
it ignores them, so they only multiply states.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

from relbeh_dsl import ir
from relbeh_dsl.verify.conditions import (
    Situation,
    latched_outcomes,
    outcomes,
    roles_tested,
    tests_partner_state,
)
from relbeh_dsl.verify.model import (
    FATE_DELAY,
    FATE_DELIVER,
    FATE_LOSE,
    FATE_OVERTAKE,
    R_ACCEPT,
    R_REQUEST,
    CheckOptions,
    ModelError,
    Reaction,
    _setup_reactions,
)
from relbeh_dsl.verify.robot import RobotTick
from relbeh_dsl.verify.states import LABELS, STALE_SHIFT, Channel, Joint, Local, LocalExt

__all__ = ["LABELS", "STALE_SHIFT", "Channel", "Joint", "Local", "TeamModel"]


class TeamModel(RobotTick):
    """The N-robot joint model of ``commitment`` under ``options`` (module doc)."""

    def __init__(
        self, commitment: ir.Commitment, options: CheckOptions, *, reduce: bool = True
    ) -> None:
        c = commitment
        self.commitment, self.options, self.reduce = c, options, reduce
        if c.initiator not in c.roles or len(c.roles) < 2 or len(set(c.roles)) != len(c.roles):
            raise ModelError(f"commitment {c.name!r} needs two or more roles and its initiator")
        if len(c.roles) > len(LABELS):
            raise ModelError(f"commitment {c.name!r} has too many roles for the model")
        self.roles = (c.initiator, *(r for r in c.roles if r != c.initiator))
        self._index()
        self.R = self.robots = len(self.roles)
        self.role_index = {r: i for i, r in enumerate(self.roles)}
        self.rank = self._ranks()
        R = self.R
        #: channels (sender, receiver), sorted; ``incoming[x]``: channel indices into x
        self.channels = tuple((y, x) for y in range(R) for x in range(R) if x != y)
        self.incoming = tuple(
            tuple(i for i, (_, r) in enumerate(self.channels) if r == x) for x in range(R)
        )
        self.outgoing = tuple(
            {r: i for i, (s, r) in enumerate(self.channels) if s == x} for x in range(R)
        )
        #: interned messages (state, sender role, roles or None)
        self.msgs: list[tuple] = []
        #: per message id: the instance's age when a request was sent (0 otherwise)
        self.msg_since: list[int] = []
        self._msg_ids: dict[tuple, int] = {}
        self._react: dict[tuple, tuple[Reaction, ...]] = {}
        self._tested = {
            st: frozenset(
                self.role_index[r]
                for rl in c.rules
                if self.names[st] in rl.sources
                for r in roles_tested(rl.condition)
                if r in self.role_index
            )
            for st in range(self.N)
        }
        self._miss: dict[tuple, int] = {}
        self._opts: dict[tuple, tuple] = {}
        self._fates: dict[tuple, tuple] = {}
        self._req_rules = tuple(s for s in c.setup if s.kind == "request")
        self._acc_rules = tuple(s for s in c.setup if s.kind == "accept")
        self._phases_and_barriers()

    # ----------------------------------------------------------------- phases, barriers

    def _phases_and_barriers(self) -> None:
        """Repeatable phases and barriers (docs/protocol.md, IR 1.2). A commitment that
        has either is *extended*: each local state has ``ph, kph, lat, kb`` -- my phase,
        the phase last heard per role, my latches, the latches last heard per role --
        and each message ``(phase, latches)``. Phases are kept modulo 4: partners are at
        most one phase apart (protocol.md), so a difference of 0, 1 or -1 is read
        exactly, and a difference of 2 is reported as a broken invariant."""
        c, R, idx = self.commitment, self.R, self.index
        self.back = frozenset((idx[a], idx[b]) for a, b in c.back_edges())
        self.barrier_list = c.barriers()
        self.ext = bool(self.back or self.barrier_list)
        self.zero_ext: LocalExt = (
            {"ph": 0, "kph": (0,) * R, "lat": 0, "kb": (0,) * R} if self.ext else {}
        )
        succ = self._successors()
        for a, b in self.back:
            succ[a].add(b)
        ends = sum(1 << e for e in self.END)
        self.end_reach = []
        for s in range(self.N):
            seen, todo = 0, list(succ[s])
            while todo:
                x = todo.pop()
                if not seen >> x & 1:
                    seen |= 1 << x
                    todo.extend(succ[x])
            self.end_reach.append(seen & ends & ~(1 << s))
        bits = {b: 1 << i for i, b in enumerate(self.barrier_list)}
        self.bar_roles = {
            bits[b]: tuple(self.role_index[r] for r in (b.roles or self.roles))
            for b in self.barrier_list
        }
        #: the 'any' barriers (IR 1.3): the partner part holds when one named partner's does
        self.bar_any = frozenset(bits[b] for b in self.barrier_list if b.quantifier == "any")
        self.latch_at: dict[int, tuple] = {}
        self.back_from: dict[int, bool] = {}
        for st in range(self.N):
            name = self.names[st]
            lt: dict[int, ir.Condition] = {}
            for rl in c.rules:
                if name in rl.sources:
                    for bar in _barriers_of(rl.condition):
                        lt.setdefault(bits[bar], bar.condition)
            self.latch_at[st] = tuple(lt.items())
            self.back_from[st] = any(
                (st, idx[rl.target]) in self.back for rl in c.rules if name in rl.sources
            )

    def pos_ahead(self, k: int, kp: int, s: int, p: int) -> bool:
        """Position ``(kp, k)`` is ahead of ``(p, s)`` (phases modulo 4)."""
        if k >= self.N:
            return False
        if k in self.END:
            return s not in self.END and bool(self.end_reach[s] >> k & 1)
        if s in self.END:
            return False
        d = (kp - p) % 4
        if d == 2:
            raise ModelError(
                f"{self.commitment.name}: partners two phases apart; the phase invariant "
                "of docs/protocol.md does not hold"
            )
        if d:
            return d == 1
        return self.ahead(k, s)

    def pos_behind(self, k: int, kp: int, s: int, p: int) -> bool:
        return k < self.N and self.pos_ahead(s, p, k, kp)

    def heard_latches(self, kn, kph, kb, s: int, p: int) -> tuple[int, ...]:
        """The latches heard per role, canonical: a partner's latches are read only at
        my position, so they are kept only while its known position is mine or ahead
        (positions only advance, and a new message replaces them)."""
        if not any(kb):
            return tuple(kb)
        return tuple(
            b if b and ((kn[i] == s and kph[i] == p) or self.pos_ahead(kn[i], kph[i], s, p)) else 0
            for i, b in enumerate(kb)
        )

    # ----------------------------------------------------------------- statics

    def _ranks(self) -> tuple[int, ...]:
        """Longest-path depth from ``request`` (the runtime's "furthest ahead" rank)."""
        succ = self._successors()
        rank = [0] * self.N
        for _ in range(self.N):
            changed = False
            for a, outs in succ.items():
                for b in outs:
                    if rank[b] < rank[a] + 1 and rank[a] < self.N:
                        rank[b] = rank[a] + 1
                        changed = True
            if not changed:
                break
        return tuple(rank)

    def label(self, x: int) -> str:
        """How traces and messages name robot ``x``: with two roles its role (robot 1
        can only take the one other role), else a letter, A the initiator."""
        return self.roles[x] if self.R == 2 else LABELS[x]

    def msg(
        self,
        state: int,
        role: int,
        roles: tuple[int, ...] | None,
        ph: int = 0,
        lat: int = 0,
        since: int = -1,
    ) -> int:
        """The id of a message; ``since`` (a request): the instance's age at sending."""
        key: tuple[int | tuple[int, ...] | None, ...]
        key = (state, role, roles, ph, lat) if self.ext else (state, role, roles)
        if since >= 0:
            key += (since,)
        i = self._msg_ids.get(key)
        if i is None:
            i = self._msg_ids[key] = len(self.msgs)
            if i >= self.max_msgs:  # the packed layout has room for max_msgs ids
                raise ModelError(f"more messages than the model's bound {self.max_msgs}")
            self.msg_since.append(max(since, 0))
            self.msgs.append(key)
        return i

    @property
    def max_msgs(self) -> int:
        """A bound on the distinct messages: every state from every acceptor role; from
        the initiator every state with every roles map, and requests with every age of
        their instance (0 .. the request expiry)."""
        S, R = self.N, self.R
        n = S * (R - 1) + S * R ** (R - 1) + (self.timers.expire + 1) * R ** (R - 1)
        if self.ext:  # with a phase (modulo 4) and the barrier latches
            n *= 4 << len(self.barrier_list)
        return n

    def msg_name(self, mid: int) -> str:
        return self.state_name(self.msgs[mid][0])

    # ----------------------------------------------------------------- symmetry

    def symmetries(self) -> tuple[tuple[int, ...], ...]:
        """The renamings of robots (``p[x]``: the new name of robot x; identity left
        out) under which the joint model is symmetric, so that a search may keep one
        state of each orbit (docs/verification.md, "Symmetry").

        The acceptors are alike: all start idle, take roles by the request they hear
        (not by their name), and the initiator hears them in every order; so does an
        acceptor its fellow acceptors (:meth:`_orders`). Every renaming of robots
        1..N-1 is a symmetry. Repeatable phases have a canonical form of their own
        that is not closed under renaming, so they get none. A model extension whose
        step reads a robot's name must override this (return ``()``), and one that
        stores robot names in a local state or a message must rename them in
        :meth:`permute_loc` / :meth:`permute_msg`."""
        if not self.options.symmetry or self.R < 3 or (self.ext and self.back):
            return ()
        ident = tuple(range(1, self.R))
        return tuple((0, *p) for p in itertools.permutations(ident) if p != ident)

    def permute_loc(self, loc: Local, p: tuple[int, ...]) -> Local:
        """``loc`` with every robot name it holds renamed by ``p`` (the robot a role
        is bound to, the addressee, the roles map of a pending request)."""

        def ren(t: tuple[int, ...]) -> tuple[int, ...]:
            return tuple(p[r] if r >= 0 else r for r in t)

        return loc._replace(
            bind=ren(loc.bind),
            to=p[loc.to] if loc.to >= 0 else -1,
            pend=None if loc.pend is None else ren(loc.pend),
        )

    def permute_msg(self, mid: int, p: tuple[int, ...]) -> int:
        """The id of message ``mid`` with the robot names of its roles map renamed."""
        key = self.msgs[mid]
        roles = key[2]
        if roles is None:
            return mid
        roles = tuple(p[r] if r >= 0 else r for r in roles)
        since = self.msg_since[mid] if len(key) > (5 if self.ext else 3) else -1
        if self.ext:
            return self.msg(key[0], key[1], roles, key[3], key[4], since)
        return self.msg(key[0], key[1], roles, since=since)

    # ----------------------------------------------------------------- states

    def idle_loc(self, x: int) -> Local:
        R, T = self.R, self.timers
        return Local(
            self.IDLE,
            -1,
            (self.NONE,) * R,
            (0,) * R,
            0,
            0,
            0,
            (-1,) * R,
            (),
            -1,
            None,
            T.min_gap,
            **self.zero_ext,
        )

    def left_loc(self, q: int, role: int) -> Local:
        R = self.R
        return Local(
            q, role, (self.NONE,) * R, (0,) * R, 0, 0, 0, (-1,) * R, (), -1, None, 0,
            **self.zero_ext,
        )  # fmt: skip

    def frozen_loc(self, loc: Local) -> Local:
        """A crashed robot: stopped where it was, nothing else matters."""
        return self.left_loc(loc.st, loc.role)

    def initial(self) -> Joint:
        """(locs, channels, crashed, alone per robot): every robot idle, every channel
        empty. A robot's alone counter runs while it is committed and another robot has
        left or crashed (so a robot that joins late counts from its own commit)."""
        return Joint(
            tuple(self.idle_loc(x) for x in range(self.R)),
            tuple(Channel(-1, -1, 0) for _ in self.channels),
            0,
            (0,) * self.R,
        )

    def requesting(self, loc: Local) -> bool:
        """The initiator in request with a role still unfilled (not committed yet)."""
        return loc.st == self.REQ and loc.role == 0 and -1 in loc.bind

    # ----------------------------------------------------------------- reactions

    def situation(
        self, role: int, st: int, kn: tuple, prev: int = -1, lat: int = 0, plat: int = 0
    ) -> Situation:
        """What a robot in role ``role`` knows in state ``st`` hearing ``kn``; the
        primitive running is the table's for ``st`` (``prev`` in the tick of a follow);
        ``lat`` / ``plat``: my latches and the barriers whose partner part holds."""
        c = self.commitment
        state = "idle" if st == self.IDLE else self.names[st]
        run = st if prev < 0 else prev
        prim = None
        if run in self.LOOP:
            call = c.cell(self.roles[role], self.names[run])
            prim = call.name if call is not None else None
        partners = tuple(
            (self.roles[i], self.names[kn[i]] if kn[i] < self.N else None)
            for i in range(self.R)
            if i != role
        )
        return Situation(
            self.roles[role],
            "",
            state,
            None,
            prim,
            partners or (("", None),),
            self.barrier_list,
            lat,
            plat,
        )

    def _key(self, role: int, st: int, kn: tuple, prev: int, ext: tuple = ()) -> tuple:
        """The decision key; ``ext`` (phases or barriers): (my latches, the barriers whose
        partner part holds, the back-edge guard)."""
        tested = self._tested[st]
        proj = tuple(k if i in tested else self.NONE for i, k in enumerate(kn))
        return (role, st, proj, prev, *ext)

    def reactions(self, key: tuple) -> tuple[Reaction, ...]:
        """The reactions the free world may choose at decision ``key``: ``("idle",
        role)`` for setup (request for role 0, accept otherwise), else ``(role, state,
        projected known states, followed-from state or -1)``."""
        got = self._react.get(key)
        if got is None:
            rules, sit = self.decision(key)
            if key[0] == "idle":
                held = outcomes(tuple(r.condition for r in rules), sit)
                kind = R_REQUEST if key[1] == 0 else R_ACCEPT
                got = _setup_reactions(held, rules, kind)
            elif len(key) > 4:
                conds = tuple(r.condition for r in rules)
                pairs = latched_outcomes(conds, self.latch_at[key[1]], sit)
                got = self._switch_reactions([h for h, _ in pairs], rules, [x for _, x in pairs])
            else:
                held = outcomes(tuple(r.condition for r in rules), sit)
                got = self._switch_reactions(held, rules)
            self._react[key] = got
        return got

    def decision(self, key: tuple) -> tuple[tuple, Situation]:
        """The rules and the situation behind the world choice made at ``key``."""
        c = self.commitment
        NONE = self.NONE
        if key[0] == "idle":
            role = key[1]
            kn = [NONE] * self.R
            if role != 0:
                kn[0] = self.REQ
                return self._acc_rules, self.situation(role, self.IDLE, tuple(kn))
            return self._req_rules, self.situation(0, self.IDLE, tuple(kn))
        role, st, kn, prev = key[:4]
        rules = tuple(rl for rl in c.rules if self.names[st] in rl.sources)
        if len(key) > 4:
            lat, plat, guard = key[4:]
            if not guard:  # the back-edge guard: no new phase before every partner's
                rules = tuple(rl for rl in rules if (st, self.index[rl.target]) not in self.back)
            return rules, self.situation(role, st, kn, prev, lat, plat)
        return rules, self.situation(role, st, kn, prev)

    def missing(self, loc: Local | tuple[int, int, tuple[int, ...]]) -> int:
        """1 + the partner role this committed robot sees in a state neither ahead nor
        behind its own, with no rule from its state reacting to it; or 0. ``loc`` is a
        :class:`Local`, or ``(st, role, kn)`` without phases and barriers."""
        st, role, kn = loc[0], loc[1], loc[2]
        if st >= self.N or st in self.END:
            return 0
        kph: tuple[int, ...]
        if self.ext and isinstance(loc, Local):  # a (st, role, kn) has no phases
            ph, kph = loc.ph, loc.kph
        else:
            ph, kph = 0, (0,) * self.R
        key = (st, role, kn, ph, kph)
        got = self._miss.get(key)
        if got is None:
            got = 0
            rules = [rl for rl in self.commitment.rules if self.names[st] in rl.sources]
            sit = None
            for p in range(self.R):
                k = kn[p]
                if p == role or k >= self.N or (k == st and kph[p] == ph):
                    continue
                if self.pos_ahead(k, kph[p], st, ph) or self.pos_behind(k, kph[p], st, ph):
                    continue
                sit = sit or self.situation(role, st, kn)
                if not any(
                    tests_partner_state(rl.condition, self.roles[p], self.names[k])
                    and any(0 in h for h in outcomes((rl.condition,), sit))
                    for rl in rules
                ):
                    got = p + 1
                    break
            self._miss[key] = got
        return got

    # ----------------------------------------------------------------- channel

    def channel_fates(self, ch: tuple[int, int, int]) -> tuple[tuple, ...]:
        """Fates of one channel ``(in flight, held back, loss run)``: ``(fate, delivered
        ((message, age), ...) in arrival order, new held back, new loss run)``. The same
        an overtaken older copy is dropped by the seq filter, so it is not delivered."""
        got = self._fates.get(ch)
        if got is not None:
            return got
        inflight, late, lost = ch
        loss = self.options.loss
        old = ((late, 2),) if late >= 0 else ()
        opts: list[tuple] = []
        if inflight < 0:
            opts.append((FATE_DELIVER, old, -1, 0 if late >= 0 else lost))
        else:
            if late >= 0:
                opts.append((FATE_DELIVER, ((late, 2), (inflight, 1)), -1, 0))
                opts.append((FATE_OVERTAKE, ((inflight, 1),), -1, 0))
            else:
                opts.append((FATE_DELIVER, ((inflight, 1),), -1, 0))
            if loss is None or lost < loss:
                run = 0 if loss is None else (1 if late >= 0 else lost + 1)
                opts.append((FATE_LOSE, old, -1, run))
            if self.options.delay:
                opts.append((FATE_DELAY, old, inflight, 0 if late >= 0 else lost))
        got = self._fates[ch] = tuple(opts)
        return got

    # ----------------------------------------------------------------- properties

    def partner_of(self, y: Local, x: int, xrole: int) -> bool:
        """Robot ``y`` (local state) takes robot ``x`` in role ``xrole`` as a partner:
        another role, and y binds that role to x or to nobody yet."""
        return xrole >= 0 and xrole != y.role and y.bind[xrole] in (-1, x)

    def disagree(self, locs: tuple, crashed: int) -> bool:
        """Two robots that did not crash left in different end states."""
        ends = {loc.st for x, loc in enumerate(locs) if crashed != x + 1}
        return self.Q_DONE in ends and self.Q_FAILED in ends

    def phantom(self, locs: tuple, crashed: int = 0) -> int:
        """1 + a robot (not crashed: a crashed robot runs nothing) running a Loop state
        while the commitment never formed: its initiator (robot 0) is idle, still
        requesting, or left with no outcome (its request expired); or 0. An acceptor
        that left with no outcome does not make a phantom: its accept may have lapsed
        after the commitment formed (docs/protocol.md, step 3.2)."""
        init = locs[0]
        if not (init.st in (self.IDLE, self.Q_NONE) or self.requesting(init)):
            return 0
        for x, loc in enumerate(locs):
            if x and crashed != x + 1 and loc.st in self.LOOP:
                return x + 1
        return 0

    def _ended(self, loc: Local) -> tuple[int, bool]:
        """(end state, left) of a robot that ended or sits in an end state; (-1, _) else."""
        st = loc.st
        if st == self.Q_DONE:
            return self.DONE, True
        if st == self.Q_FAILED:
            return self.FAILED, True
        return (st, False) if st in self.END else (-1, False)

    def _will_resend(self, loc: Local) -> bool:
        if loc.rep >= self.timers.repeat_max:
            return False
        if self.ext:
            return any(self.pos_behind(loc.kn[i], loc.kph[i], loc.st, loc.ph) for i in loc.order)
        return any(self.behind(loc.kn[i], loc.st) for i in loc.order)

    def inform_gap(
        self, locs: tuple[Local, ...], chans: Sequence[Channel], crashed: int
    ) -> tuple[int, int] | None:
        """``(x, y)``: robot y still works in the commitment while its partner x ended,
        and the news of no ended partner can reach y any more: y knows none of their end
        states, none is on the air to y, and none of them will resend it. For two robots
        this is "x's end switch and its resend burst were lost". A partner counts for y
        if y takes it as the robot of its role and, y being an acceptor, y heard it (an
        acceptor that joined after a robot left is not owed its end state)."""
        for y, ys in enumerate(locs):
            if crashed == y + 1 or ys.st >= self.N or ys.st in self.END:
                continue
            first = -1
            for x, xs in enumerate(locs):
                if x == y or crashed == x + 1:
                    continue
                e, left = self._ended(xs)
                xrole = xs.role
                if e < 0 or not self.partner_of(ys, x, xrole):
                    continue
                if ys.role != 0 and ys.kn[xrole] == self.NONE:
                    continue
                ch = chans[self.outgoing[x][y]]
                if ys.kn[xrole] == e or ch.inflight >= 0 or ch.late >= 0:
                    first = -2  # informed, or about to be
                    break
                if not left and self._will_resend(xs):
                    first = -2
                    break
                if first == -1:
                    first = x
            if first >= 0:
                return first, y
        return None

    def spurious(self, before: Sequence[Local], crashed0: int, x: int, stale: int) -> int:
        """1 + a robot still committed (before the tick) that robot ``x`` gave up on:
        it holds one of the ``stale`` roles, x takes it as the robot of that role and x
        had heard it (a role nobody filled in time is the timeout doing its job); or 0."""
        xs = before[x]
        for y, ys in enumerate(before):
            if y == x or crashed0 == y + 1 or ys.st >= self.N:
                continue
            r = ys.role
            if r >= 0 and stale >> r & 1 and xs.bind[r] in (-1, y) and xs.kn[r] != self.NONE:
                return y + 1
        return 0

    def out(self, locs: tuple, crashed: int) -> bool:
        """Every robot is outside the commitment (idle, left or crashed)."""
        return all(loc.st >= self.N or crashed == x + 1 for x, loc in enumerate(locs))


def _barriers_of(cond: ir.Condition) -> list[ir.Barrier]:
    if cond.kind == "barrier":
        return [cond]
    if cond.kind in ("and", "or"):
        return [b for a in cond.args for b in _barriers_of(a)]
    if cond.kind == "not":
        return _barriers_of(cond.arg)
    return []
