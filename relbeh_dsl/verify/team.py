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
from typing import Any, NamedTuple

from relbeh_dsl import ir
from relbeh_dsl.verify.conditions import (
    Situation,
    latched_outcomes,
    outcomes,
    roles_tested,
    tests_partner_state,
)
from relbeh_dsl.verify.model import (
    F_CONFLICT,
    F_JOIN,
    F_LOST,
    F_QUIT,
    F_SEND,
    FATE_DELAY,
    FATE_DELIVER,
    FATE_LOSE,
    FATE_OVERTAKE,
    R_ACCEPT,
    R_CONFLICT,
    R_REQUEST,
    R_SWITCH,
    CheckOptions,
    CommitmentIndex,
    ModelError,
    Reaction,
    _setup_reactions,
)

#: the stale-role mask of a lost contact sits above the option flags
STALE_SHIFT = 8
LABELS = "ABCDEFGHIJKLMNOPQRSTUVWXYZ"


class Local(NamedTuple):
    """One robot's local state (fields as in the module doc). Fields that cannot matter
    in a state are canonical, so equal behaviour is one state."""

    st: int  # commitment state index, IDLE, or Q_DONE / Q_FAILED / Q_NONE (left)
    role: int  # role index held, -1: none
    kn: tuple[int, ...]  # per role: the state last heard (NONE: never)
    hd: tuple[int, ...]  # per role: age in ticks of that message's send stamp
    sent: int  # ticks since the last send (saturating at contact.repeat)
    rep: int  # repeat counter
    aux: int  # age of a pending request (idle acceptor) or of the own request
    bind: tuple[int, ...]  # per role: the robot believed to fill it (-1: unknown)
    order: tuple[int, ...]  # roles in the order first heard
    to: int  # the addressee of a pending request (-1: broadcast)
    pend: tuple[int, ...] | None  # roles shown by the request an idle acceptor heard
    cool: int  # ticks since a superseded robot left (saturating at minTimeDiff)
    # repeatable phases and barriers (IR 1.2; only for a commitment that has them):
    ph: int = 0  # my phase, modulo 4
    kph: tuple[int, ...] = ()  # per role: the phase last heard (0 for an end state)
    lat: int = 0  # my barrier latches
    kb: tuple[int, ...] = ()  # per role: the latches last heard (canonical, see below)
    #: the instance's age (ticks since its first request) when the pending request was
    #: sent: an acceptor forgets it once ``aux + since`` passes request.timeout
    since: int = 0


class Channel(NamedTuple):
    """One directed channel: message ids (-1: empty) and the run of losses."""

    inflight: int  # sent last tick
    late: int  # held back one tick (--dup / --reorder)
    lost: int  # consecutive losses so far


class Joint(NamedTuple):
    """A decoded joint state."""

    locs: tuple[Local, ...]  # per robot
    chans: tuple[Channel, ...]  # per channel of :attr:`TeamModel.channels`
    crashed: int  # 1 + the crashed robot, 0: none
    alone: tuple[int, ...]  # per robot: ticks committed since another left or crashed


class TeamModel(CommitmentIndex):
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
        self.zero_ext = {"ph": 0, "kph": (0,) * R, "lat": 0, "kb": (0,) * R} if self.ext else {}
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
        self.latch_at: dict[int, tuple] = {}
        self.back_from: dict[int, bool] = {}
        for st in range(self.N):
            name = self.names[st]
            lt: dict[int, ir.Condition] = {}
            for rl in c.rules:
                if name in rl.sources:
                    for b in _barriers_of(rl.condition):
                        lt.setdefault(bits[b], b.condition)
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

    def role_name(self, i: int) -> str:
        return self.roles[i] if i >= 0 else "-"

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

    def missing(self, loc: tuple) -> int:
        """1 + the partner role this committed robot sees in a state neither ahead nor
        behind its own, with no rule from its state reacting to it; or 0."""
        st, role, kn = loc[0], loc[1], loc[2]
        if st >= self.N or st in self.END:
            return 0
        ph, kph = (loc.ph, loc.kph) if self.ext else (0, (0,) * self.R)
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
        opts = []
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

    # ----------------------------------------------------------------- robot step

    def robot_options(self, x: int, loc: Local, blocks: tuple, log: list | None = None) -> tuple:
        """Robot ``x``'s tick in local state ``loc`` on the delivered ``blocks`` (per
        sender, in sender order: ``(sender, message, age), ...``): a tuple of options
        ``(new local state, message sent or -1, addressee or -1, flags, reaction)``.

        The initiator may hear the senders in any order (the radio's latencies differ),
        which decides who wins a role two robots claimed at once: every order is tried
        and the distinct outcomes kept. With ``log``, the events of every option are
        appended, preceded by the decision key its world choice was made at."""
        if log is None:
            key = (x, loc, blocks)
            got = self._opts.get(key)
            if got is None:
                got = self._opts[key] = self._options(x, loc, blocks, None)
            return got
        return self._options(x, loc, blocks, log)

    def _orders(self, x: int, loc: Local, live: list) -> list | None:
        """The orders robot x may hear this tick's senders in, or None for sender order.
        The initiator, while requesting, hears them in every order (which decides who
        wins a role two robots claimed at once). An acceptor hears the initiator first
        and, with four robots or more, its fellow acceptors in every order: their names
        must not decide which it heard first (the model is then symmetric under every
        renaming of the acceptors); with three robots it has one fellow."""
        if len(live) < 2:
            return None
        if x == 0:
            return list(itertools.permutations(live)) if self.requesting(loc) else None
        head = [b for b in live if b[0][0] == 0]
        rest = [b for b in live if b[0][0] != 0]
        if len(rest) < 2:
            return None
        return [head + list(p) for p in itertools.permutations(rest)]

    def _options(self, x: int, loc: tuple, blocks: tuple, log: list | None) -> tuple:
        live = [b for b in blocks if b]
        orders = self._orders(x, loc, live)  # type: ignore[arg-type]
        if orders is None:
            return self._step(x, loc, live, log)
        out: list = []
        seen: set = set()
        for perm in orders:
            sub: list | None = [] if log is not None else None
            opts = self._step(x, loc, list(perm), sub)
            per = _split_log(sub, len(opts)) if sub is not None else None
            for k, o in enumerate(opts):
                rx = o[4]
                sig = (o[0], o[1], o[2], o[3], None if rx is None else (rx.kind, rx.target))
                if sig in seen:
                    continue
                seen.add(sig)
                out.append(o)
                if log is not None and per is not None:
                    log.extend(per[k])
        return tuple(out)

    def _step(self, x: int, loc: Local, blocks: list, log: list | None) -> tuple:
        st, role, kn, hd, sent, rep, aux, bind, order, to, pend, cool, ph, kph, lat, kb, since = loc
        N, NONE, T, R = self.N, self.NONE, self.timers, self.R
        ext = self.ext
        kph, kb = list(kph), list(kb)
        if st > N:  # left: deaf for good
            if log is not None:
                log.append([])
            return ((loc, -1, -1, 0, None),)
        sent = sent + 1 if sent < T.repeat else T.repeat
        kn, hd, bind, order = list(kn), list(hd), list(bind), list(order)
        cap = self.heard_cap
        ev: list[str] = []
        flags = 0
        requesting = st == self.REQ and role == 0 and -1 in bind
        if st < N:
            if requesting:
                aux = aux + 1 if aux < cap else cap
            for i in range(R):
                if i != role and (role != 0 or bind[i] >= 0):
                    hd[i] = hd[i] + 1 if hd[i] < cap else cap
        elif x != 0:
            if pend is not None:
                aux += 1
            cool = cool + 1 if cool < T.min_gap else T.min_gap
        names = self.names
        for blk in blocks:
            for y, mid, age in blk:
                mst, mrole, mroles = self.msgs[mid][:3]
                late = " (late)" if age > 1 else ""
                if st < N:  # a message of my instance (the model has one)
                    if mrole == role:
                        continue
                    if requesting:
                        if bind[mrole] < 0:
                            bind[mrole] = y
                            if R > 2:  # with two roles the label is the role
                                ev.append(f"{self.roles[mrole]} is {self.label(y)}")
                        if bind[mrole] != y:
                            continue
                        if kn[mrole] == NONE:
                            order.append(mrole)
                        kn[mrole], hd[mrole] = mst, age
                        if ext:
                            kph[mrole], kb[mrole] = self.msgs[mid][3:5]
                        ev.append(f"heard {self.roles[mrole]} {names[mst]}{late}")
                        if -1 not in bind:
                            requesting, aux = False, 0
                            ev.append("every role filled: committed")
                        continue
                    if bind[mrole] >= 0 and bind[mrole] != y:
                        continue
                    if mrole == 0:
                        mine = mroles[role]
                        if mine >= 0 and mine != x:
                            ev.append(
                                f"superseded: {self.roles[role]} is {self.label(mine)}, back to idle"
                            )
                            st, role = self.IDLE, -1
                            kn, hd, bind, order = [NONE] * R, [0] * R, [-1] * R, []
                            rep, aux, pend, cool, to = 0, 0, None, 0, -1
                            if ext:
                                ph, kph, lat, kb = 0, [0] * R, 0, [0] * R
                            flags |= F_QUIT
                            continue
                        if -1 in bind:
                            for i, r in enumerate(mroles):
                                if r >= 0 and bind[i] < 0:
                                    bind[i] = r
                    if bind[mrole] < 0:
                        bind[mrole] = y
                    if kn[mrole] == NONE:
                        order.append(mrole)
                    kn[mrole], hd[mrole] = mst, age
                    ev.append(f"heard {self.roles[mrole]} {names[mst]}{late}")
                    if ext:
                        kph[mrole], kb[mrole] = self.msgs[mid][3:5]  # 0 for an end state
                        if self.pos_behind(mst, kph[mrole], st, ph):
                            rep = 0
                    elif self.behind(mst, st):
                        rep = 0
                elif x != 0:  # idle: only the initiator's requests matter
                    if mrole != 0:
                        continue
                    if mst == self.REQ:
                        pend, aux, since = mroles, age, self.msg_since[mid]
                        ev.append(f"heard request{late}")
                    elif pend is not None:
                        pend, aux, since = None, 0, 0
                        ev.append("request withdrawn")
        if st == self.IDLE:
            return self._setup(x, ev, aux, pend, cool, since, flags, log)
        if requesting:
            if aux >= T.expire:
                ev.append("request expired")
                return _one(log, ev, self.left_loc(self.Q_NONE, 0), -1, -1, flags | F_QUIT)
            new = Local(
                st, role, tuple(kn), tuple(hd), sent, rep, aux, tuple(bind), tuple(order), to,
                None, 0, **self.zero_ext,
            )  # fmt: skip
            if ext:
                new = new._replace(kph=tuple(kph), kb=tuple(kb))
            if sent >= T.repeat:
                ev.append("keep-alive")
                m = self.msg(st, 0, tuple(bind), since=aux)
                return _one(log, ev, new._replace(sent=0), m, to, flags | F_SEND)
            return _one(log, ev, new, -1, -1, flags)
        return self._committed(
            x, st, role, kn, hd, sent, rep, bind, order, ev, flags, log, (ph, kph, lat, kb)
        )

    def _setup(self, x, ev, aux, pend, cool, since, flags, log) -> tuple:
        """Step 2 of protocol.md for an idle robot: request (robot 0), accept (others)."""
        T, R, NONE = self.timers, self.R, self.NONE
        idle = self.idle_loc(x)
        if x == 0:
            opts = []
            for rx in self.reactions(("idle", 0)):
                if rx.kind != R_REQUEST:
                    _key_log(log, ("idle", 0))
                    opts.append((idle, -1, -1, flags, rx))
                    if log is not None:
                        log.append(list(ev))
                    continue
                rule = next(s for s in self._req_rules if s.id == rx.rules[0])
                bind = (0, *([-1] * (R - 1)))
                m = self.msg(self.REQ, 0, bind, since=0)
                # a `to` heuristic may name any team mate: the request goes to it alone
                for to in range(1, R) if rule.to is not None else (-1,):
                    _key_log(log, ("idle", 0))
                    new = Local(
                        self.REQ, 0, (NONE,) * R, (0,) * R, 0, 0, 0, bind, (), to, None, 0,
                        **self.zero_ext,
                    )  # fmt: skip
                    opts.append((new, m, to, flags | F_SEND, rx))
                    if log is not None:
                        e = [*ev, f"request [{rx.rules[0]}]"]
                        log.append(e if to < 0 else [*e, f"addressed to {self.label(to)}"])
            return tuple(opts)
        # request.timeout counts from the instance's first request (docs/protocol.md)
        if pend is not None and aux + since > T.request:
            pend, aux, since = None, 0, 0
            ev.append("request forgotten")
        here = idle._replace(aux=aux if pend is not None else 0, pend=pend, cool=cool, since=since)
        cand = next((i for i in range(1, R) if pend is not None and pend[i] < 0), -1)
        if cand < 0 or cool < T.min_gap:
            return _one(log, ev, here, -1, -1, flags)
        opts = []
        for rx in self.reactions(("idle", cand)):
            e = list(ev)
            _key_log(log, ("idle", cand))
            if rx.kind == R_ACCEPT:
                e.append(f"accept {self.roles[cand]} [{rx.rules[0]}]")
                bind = list(pend)  # type: ignore[arg-type]
                bind[cand] = x
                kn = [NONE] * R
                kn[0] = self.REQ
                hd = [0] * R
                hd[0] = aux
                new = Local(
                    self.ACC,
                    cand,
                    tuple(kn),
                    tuple(hd),
                    0,
                    0,
                    0,
                    tuple(bind),
                    (0,),
                    -1,
                    None,
                    0,
                    **self.zero_ext,
                )
                opts.append((new, self.msg(self.ACC, cand, None), -1, flags | F_SEND | F_JOIN, rx))
            else:
                opts.append((here, -1, -1, flags, rx))
            if log is not None:
                log.append(e)
        return tuple(opts)

    def _committed(self, x, st, role, kn, hd, sent, rep, bind, order, ev, flags, log, xt) -> tuple:
        """Step 3 of protocol.md: end, lost contact, follow, resend, switch, keep-alive
        (``xt``: phase, partners' phases, latches, partners' latches when extended)."""
        T, END, ext = self.timers, self.END, self.ext
        partners = [i for i in range(self.R) if i != role]
        tbind = tuple(bind)
        ph, kph, lat, kb = xt
        tkph = tuple(kph)

        def out(state: int, p: int = 0, lt: int = 0) -> int:
            p = 0 if state in END else p % 4  # an end state is ahead in every phase
            return self.msg(state, role, tbind if role == 0 else None, p, lt)

        def behind(s: int, p: int) -> bool:
            if ext:
                return any(self.pos_behind(kn[i], kph[i], s, p) for i in order)
            return any(self.behind(kn[i], s) for i in order)

        def loc_of(s: int, snt: int, rp: int, p: int = 0, lt: int = 0) -> Local:
            if rp and self.reduce and not behind(s, p):
                # nobody behind: the counter is reset before it is read again (a
                # message showing a partner behind resets it, so does a state change)
                rp = 0
            base = Local(
                s, role, tuple(kn), tuple(hd), snt, rp, 0, tbind, tuple(order), -1, None, 0
            )
            if not ext:
                return base
            p = 0 if s in END else p % 4  # an end state is ahead in every phase
            return base._replace(ph=p, kph=tkph, lat=lt, kb=self.heard_latches(kn, kph, kb, s, p))

        if st in END and all(kn[i] in END for i in partners):
            tb = self.tiebreak
            if tb < 0 or all(kn[i] == st for i in partners):
                q = self.Q_DONE if st == self.DONE else self.Q_FAILED
                ev.append("quit: all ended")
                return _one(log, ev, self.left_loc(q, role), -1, -1, flags | F_QUIT)
            if st != tb:
                ev.append(f"tiebreak -> {self.names[tb]}")
                return _one(log, ev, loc_of(tb, 0, 0, ph), out(tb, ph), -1, flags | F_SEND)
        stale = 0
        for i in partners:
            if hd[i] > T.timeout:
                stale |= 1 << i
        if stale:
            who = ", ".join(self.roles[i] for i in partners if stale >> i & 1)
            if st in END:
                q = self.Q_DONE if st == self.DONE else self.Q_FAILED
                ev.append(f"quit: lost contact with {who} (in end state)")
                return _one(log, ev, self.left_loc(q, role), -1, -1, flags | F_QUIT)
            ev.append(f"lost contact with {who} -> failed (sent once), quit")
            fl = flags | F_QUIT | F_LOST | F_SEND | stale << STALE_SHIFT
            return _one(log, ev, self.left_loc(self.Q_FAILED, role), out(self.FAILED), -1, fl)
        best, behind_any, rank = -1, False, self.rank
        if ext:
            best_key: tuple = ()
            best_ph = ph
            for i in order:
                k, kp = kn[i], kph[i]
                if self.pos_ahead(k, kp, st, ph):
                    bk = (k in END, (kp - ph) % 4 == 1, rank[k])
                    if best < 0 or bk > best_key:
                        best, best_key, best_ph = k, bk, kp
                elif self.pos_behind(k, kp, st, ph):
                    behind_any = True
        else:
            for i in order:
                k = kn[i]
                if self.ahead(k, st):
                    if best < 0 or rank[k] > rank[best]:
                        best = k
                elif self.behind(k, st):
                    behind_any = True
        send, prev = False, -1
        if best >= 0:
            ev.append(f"follow -> {self.names[best]}")
            prev, st, rep, send = st, best, 0, True
            if ext:
                lat = 0
                if best not in END:
                    ph = best_ph
        elif behind_any and rep < T.repeat_max:
            rep += 1
            send = True
            ev.append(f"resend ({rep}/{T.repeat_max})")
        if st in END:
            if not send and sent >= T.repeat:
                send = True
                ev.append("keep-alive")
            if send:
                return _one(log, ev, loc_of(st, 0, rep, ph), out(st, ph), -1, flags | F_SEND)
            return _one(log, ev, loc_of(st, sent, rep, ph), -1, -1, flags)
        xkey: tuple = ()
        if ext:
            plat = 0
            for bit, _ in self.latch_at[st]:
                if all(
                    kn[q] == st and kph[q] == ph and kb[q] & bit
                    for q in self.bar_roles[bit]
                    if q != role
                ):
                    plat |= bit
            guard = not self.back_from[st] or all(kph[i] == ph for i in partners)
            xkey = (lat, plat, guard)
        key = self._key(role, st, tuple(kn), prev, xkey)
        opts = []
        for rx in self.reactions(key):
            e = list(ev)
            _key_log(log, key)
            fl = flags
            if rx.kind == R_SWITCH:
                e.append(f"switch -> {self.names[rx.target]} [{rx.rules[0]}]")
                p2 = ph + 1 if (st, rx.target) in self.back else ph
                opts.append((loc_of(rx.target, 0, 0, p2), out(rx.target, p2), -1, fl | F_SEND, rx))
            else:
                if rx.kind == R_CONFLICT:
                    e.append("conflict: " + ", ".join(rx.rules))
                    fl |= F_CONFLICT
                lt = rx.latch if ext else 0
                s2 = send
                if lt != lat:
                    s2 = True
                    e.append("latched " + ", ".join(self._latched_names(lt & ~lat)))
                if not s2 and sent >= T.repeat:
                    s2 = True
                    e.append("keep-alive")
                if s2:
                    opts.append((loc_of(st, 0, rep, ph, lt), out(st, ph, lt), -1, fl | F_SEND, rx))
                else:
                    opts.append((loc_of(st, sent, rep, ph, lt), -1, -1, fl, rx))
            if log is not None:
                log.append(e)
        return tuple(opts)

    def _latched_names(self, bits: int) -> list[str]:
        return [f"barrier {i}" for i in range(len(self.barrier_list)) if bits >> i & 1]

    # ----------------------------------------------------------------- properties

    def partner_of(self, y: Local, x: int, xrole: int) -> bool:
        """Robot ``y`` (local state) takes robot ``x`` in role ``xrole`` as a partner:
        another role, and y binds that role to x or to nobody yet."""
        return xrole >= 0 and xrole != y.role and y.bind[xrole] in (-1, x)

    def disagree(self, locs: tuple, crashed: int) -> bool:
        """Two robots that did not crash left in different end states."""
        ends = {loc.st for x, loc in enumerate(locs) if crashed != x + 1}
        return self.Q_DONE in ends and self.Q_FAILED in ends

    def phantom(self, locs: tuple) -> int:
        """1 + a robot running a Loop state while another robot never committed (idle,
        left with no outcome, or the initiator still requesting); or 0."""
        for x, loc in enumerate(locs):
            if loc.st in self.LOOP:
                for y, other in enumerate(locs):
                    if y != x and (other.st in (self.IDLE, self.Q_NONE) or self.requesting(other)):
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


def _one(log: list | None, ev: list, loc: tuple, m: int, to: int, flags: int) -> tuple:
    if log is not None:
        log.append(ev)
    return ((loc, m, to, flags, None),)


def _key_log(log: list | None, key: tuple) -> None:
    if log is not None:
        log.append(("decision", key))


def _split_log(log: list, n: int) -> list[list[Any]]:
    """The entries of one option each: an optional decision key, then its events."""
    per: list[list[Any]] = []
    cur: list[Any] = []
    for e in log:
        cur.append(e)
        if not isinstance(e, tuple):
            per.append(cur)
            cur = []
    assert len(per) == n, (len(per), n)
    return per
