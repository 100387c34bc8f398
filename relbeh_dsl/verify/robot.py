"""One robot's tick in the joint model (docs/protocol.md, steps 1-3): hear the messages
delivered to it, then set up (request or accept), or follow, resend, switch and keep
contact in the commitment. :class:`RobotTick` is a part of :class:`.team.TeamModel`
(which holds the commitment's index, timers, messages and reactions it reads); the joint
tick -- channels, crashes, every robot at once -- is the explorer's (:mod:`.explore`).

An option is ``(new local state, message sent or -1, addressee or -1, flags,
reaction)``; with ``log`` each option's events are appended, preceded by the decision
key its world choice was made at (what traces print).
"""

from __future__ import annotations

import itertools
from typing import TYPE_CHECKING, Any

from relbeh_dsl.verify.model import (
    F_CONFLICT,
    F_JOIN,
    F_LOST,
    F_QUIT,
    F_SEND,
    R_ACCEPT,
    R_CONFLICT,
    R_REQUEST,
    R_SWITCH,
    CommitmentIndex,
    Reaction,
)
from relbeh_dsl.verify.states import STALE_SHIFT, Local, LocalExt

if TYPE_CHECKING:
    from relbeh_dsl import ir


class RobotTick(CommitmentIndex):
    """One robot's tick; a part of :class:`.team.TeamModel`, which sets up what is
    declared here (annotations only: nothing is stored or looked up on this class)."""

    R: int
    reduce: bool
    rank: tuple[int, ...]
    #: interned messages and, per message, the instance's age at a request's sending
    msgs: list[tuple]
    msg_since: list[int]
    _opts: dict[tuple, tuple]
    _req_rules: tuple[ir.SetupRule, ...]
    # phases and barriers (TeamModel._phases_and_barriers)
    ext: bool
    zero_ext: LocalExt
    back: frozenset[tuple[int, int]]
    back_from: dict[int, bool]
    barrier_list: tuple[ir.Barrier, ...]
    bar_roles: dict[int, tuple[int, ...]]
    bar_any: frozenset[int]
    latch_at: dict[int, tuple]

    if TYPE_CHECKING:  # TeamModel's methods this part calls

        def label(self, x: int) -> str: ...
        def msg(
            self,
            state: int,
            role: int,
            roles: tuple[int, ...] | None,
            ph: int = 0,
            lat: int = 0,
            since: int = -1,
        ) -> int: ...
        def idle_loc(self, x: int) -> Local: ...
        def left_loc(self, q: int, role: int) -> Local: ...
        def requesting(self, loc: Local) -> bool: ...
        def reactions(self, key: tuple) -> tuple[Reaction, ...]: ...
        def _key(self, role: int, st: int, kn: tuple, prev: int, ext: tuple = ()) -> tuple: ...
        def pos_ahead(self, k: int, kp: int, s: int, p: int) -> bool: ...
        def pos_behind(self, k: int, kp: int, s: int, p: int) -> bool: ...
        def heard_latches(self, kn, kph, kb, s: int, p: int) -> tuple[int, ...]: ...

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

    def _options(self, x: int, loc: Local, blocks: tuple, log: list | None) -> tuple:
        live = [b for b in blocks if b]
        orders = self._orders(x, loc, live)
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
        st, role, _, _, sent, rep, aux, _, _, to, pend, cool, ph, _, lat, _, since = loc
        N, NONE, T, R = self.N, self.NONE, self.timers, self.R
        ext = self.ext
        kph, kb = list(loc.kph), list(loc.kb)
        if st > N:  # left: deaf for good
            if log is not None:
                log.append([])
            return ((loc, -1, -1, 0, None),)
        sent = sent + 1 if sent < T.repeat else T.repeat
        kn, hd, bind, order = list(loc.kn), list(loc.hd), list(loc.bind), list(loc.order)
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

    def _setup(
        self,
        x: int,
        ev: list[str],
        aux: int,
        pend: tuple[int, ...] | None,
        cool: int,
        since: int,
        flags: int,
        log: list | None,
    ) -> tuple:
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
        if pend is None or cand < 0 or cool < T.min_gap:
            return _one(log, ev, here, -1, -1, flags)
        opts = []
        for rx in self.reactions(("idle", cand)):
            e = list(ev)
            _key_log(log, ("idle", cand))
            if rx.kind == R_ACCEPT:
                e.append(f"accept {self.roles[cand]} [{rx.rules[0]}]")
                taken = list(pend)
                taken[cand] = x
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
                    tuple(taken),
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

    def _committed(
        self,
        x: int,
        st: int,
        role: int,
        kn: list[int],
        hd: list[int],
        sent: int,
        rep: int,
        bind: list[int],
        order: list[int],
        ev: list[str],
        flags: int,
        log: list | None,
        xt: tuple[int, list[int], int, list[int]],
    ) -> tuple:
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
            if role != 0 and st == self.ACC and kn[0] == self.REQ:
                # never saw the commitment form: the accept lapses (docs/protocol.md 3.2)
                ev.append(f"lost contact with {who} before the commitment formed: quit, no outcome")
                fl = flags | F_QUIT | F_LOST | stale << STALE_SHIFT
                return _one(log, ev, self.left_loc(self.Q_NONE, role), -1, -1, fl)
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
                heard = (
                    kn[q] == st and kph[q] == ph and kb[q] & bit
                    for q in self.bar_roles[bit]
                    if q != role
                )
                if (any if bit in self.bar_any else all)(heard):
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
