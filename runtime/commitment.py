"""The relational layer: the commitment protocol of ``docs/protocol.md`` (§4.2, §5.3-5.5).

Two halves:

* :class:`~runtime.compiled.CompiledCommitment` (re-exported here) is built once per IR
  :class:`~relbeh_dsl.ir.Commitment`: the indices the hot path reads.
* :class:`Relational` is one robot's protocol state machine: :meth:`Relational.receive`
  takes one sync message, :meth:`Relational.decide` runs steps 2-3 of one tick and
  returns the one sync message to send (or None). With repeatable phases and barriers
  (IR 1.2) it also keeps a phase and latches and reads the partners' (docs/protocol.md).

Roles, role -> robot maps and partner states are N-ary throughout (lists aligned with
``Commitment.roles``, dicts keyed by role), so a commitment of more than two robots is an
extension of the data, not a rewrite (§9.1.2): the initiator commits once every role is
filled, follows the partner furthest ahead, and ends when every partner is known ended.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

from relbeh_dsl.ir_common import ACCEPT, END_STATES, FAILED, REQUEST
from runtime.compiled import CompiledCommitment
from runtime.conditions import Cond, Ctx

__all__ = ["CompiledCommitment", "Ended", "Relational", "SyncMsg"]

_EPS = 1e-9

#: Ending reasons (trace vocabulary of docs/protocol.md).
BOTH_ENDED = "both_ended"
LOST_CONTACT = "lost_contact"
REQUEST_EXPIRED = "request_expired"
SUPERSEDED = "superseded"
TIEBREAK = "tiebreak"


class SyncMsg(NamedTuple):
    """The one protocol message (docs/protocol.md, "Messages").

    ``roles`` is aligned with the commitment's roles (robot id or None while a role is
    unfilled). ``stamp`` is the sender's time of sending: the timestamp every global
    blackboard variable carries (§5.1); receivers measure contact from it. ``opened``
    (a request only): when the instance's first request was sent; an acceptor measures
    ``request.timeout`` from it, as the initiator does, so a keep-alive request does not
    stretch the window in which a robot may still join (None: use ``stamp``).
    """

    commitment: str
    instance: str
    sender: str
    sender_role: str
    state: str
    roles: tuple[str | None, ...]
    to: str | None
    seq: int
    stamp: float
    #: the sender's phase, for a commitment with back edges ('again'); else None
    phase: int | None = None
    #: the sender's latched barriers as a bit mask, for a commitment with barriers
    bits: int | None = None
    opened: float | None = None

    def request_age(self, now: float) -> float:
        """How long ago this request's instance was opened (its first request)."""
        return now - (self.stamp if self.opened is None else self.opened)

    def nbytes(self) -> int:
        """Size on the air of a compact binary encoding (strings + 12 bytes of header;
        the phase as a varint and the barrier bits, when the commitment has them)."""
        n = 12 + len(self.commitment) + len(self.instance) + len(self.sender)
        n += len(self.sender_role) + len(self.state) + (len(self.to) + 1 if self.to else 1)
        for r in self.roles:
            n += len(r) + 1 if r else 1
        if self.phase is not None:
            n += max(1, (self.phase.bit_length() + 6) // 7)
        if self.bits is not None:
            n += max(1, (self.bits.bit_length() + 7) // 8)
        return n


class Ended(NamedTuple):
    """One robot's end of one commitment instance (``outcome``: done, failed or none)."""

    commitment: str
    instance: str
    robot: str
    role: str
    outcome: str
    reason: str
    started: float
    t: float


class _Pending(NamedTuple):
    cc: CompiledCommitment
    msg: SyncMsg


class Relational:
    """One robot's relational layer. Its live variables sit on the shared :class:`Ctx`
    (``role``, ``state``, ``known``, ``entered_at``) so conditions read them directly."""

    #: messages beyond the one :meth:`decide` returns (a stack of nested commitments,
    #: runtime/stack.py, sends one per level); a plain layer never has any
    extra: tuple[SyncMsg, ...] = ()

    __slots__ = (
        "_behind_any",
        "_counter",
        "_heuristic",
        "_oldest",
        "_requesting",
        "_seq",
        "_sync",
        "_tiebroke",
        "by_name",
        "commitments",
        "ctx",
        "cur",
        "dirty",
        "ended",
        "entering",
        "events",
        "heard",
        "instance",
        "last_end_at",
        "last_sent_at",
        "last_seq",
        "pending",
        "repeat_count",
        "request_to",
        "robot",
        "roles",
        "started_at",
    )

    def __init__(
        self,
        robot: str,
        commitments: tuple[CompiledCommitment, ...],
        ctx: Ctx,
        heuristic: Callable[[str], Any],
    ) -> None:
        self.robot = robot
        self.commitments = commitments
        self.by_name = {c.name: c for c in commitments}
        self.ctx = ctx
        self._heuristic = heuristic
        self.cur: CompiledCommitment | None = None
        self.instance: str | None = None
        self.roles: list[str | None] = []
        self.heard: dict[str, float] = {}
        self.last_sent_at = -1e18
        self.repeat_count = 0
        self.last_end_at = -1e18
        self.started_at = 0.0
        self.request_to: str | None = None
        self.pending: dict[str, _Pending] = {}
        self.last_seq: dict[str, int] = {}
        self.events: list[str] = []
        self.ended: list[Ended] = []
        self.dirty = False
        #: called on every state entry when set (runtime/stack.py: a nested cell's
        #: outcome belongs to the position it ran at)
        self.entering: Callable[[], None] | None = None
        self._requesting = False
        self._tiebroke = False
        self._counter = 0
        self._seq = 0
        # cached between ticks: the oldest partner stamp (lost contact), and whether a
        # partner is behind; recomputed only when a known state or my state changed
        self._oldest = 0.0
        self._sync = True
        self._behind_any = False

    # ------------------------------------------------------------------ queries

    @property
    def committed(self) -> bool:
        """In a commitment (a pending, unanswered request does not count)."""
        return self.cur is not None and not self._requesting

    @property
    def requesting(self) -> bool:
        return self._requesting

    def partners(self) -> tuple[str, ...]:
        """Robots filling the other roles of my current commitment."""
        return tuple(r for r in self.roles if r is not None and r != self.robot)

    # ------------------------------------------------------------------ receive

    def receive(self, m: SyncMsg, now: float) -> None:
        """Step 1 (deliver) for one message; step 4 (partner binding, superseded)."""
        if m.seq <= self.last_seq.get(m.sender, -1):
            return  # duplicate or overtaken (extension: never look as if it went back)
        self.last_seq[m.sender] = m.seq
        cc = self.cur
        if cc is not None and m.instance == self.instance:
            self._receive_own(cc, m, now)
            return
        if m.state == REQUEST and (m.to is None or m.to == self.robot):
            mc = self.by_name.get(m.commitment)
            if mc is not None:
                pending = self.pending
                pending.pop(m.instance, None)  # re-insert: arrival order = freshest last
                if len(pending) >= 8:  # bounded while committed (no purge in setup then)
                    for inst in [
                        i
                        for i, p in pending.items()
                        if p.msg.request_age(now) > p.cc.request_timeout
                    ]:
                        del pending[inst]
                pending[m.instance] = _Pending(mc, m)
        elif self.pending:
            p = self.pending.get(m.instance)
            if p is not None and p.msg.sender == m.sender:
                del self.pending[m.instance]  # the initiator moved on: no longer a request

    def _receive_own(self, cc: CompiledCommitment, m: SyncMsg, now: float) -> None:
        ctx = self.ctx
        role = m.sender_role
        ri = cc.role_index.get(role)
        if ri is None or role == ctx.role:
            return
        roles = self.roles
        if self._requesting:
            if roles[ri] is None:
                roles[ri] = m.sender
                self.events.append(f"partner:{role}={m.sender}")
            if roles[ri] != m.sender:
                return  # a later acceptor: it will hear my roles and quit (superseded)
            ctx.known[role] = m.state
            self._heard_phase(role, m)
            self.heard[role] = m.stamp
            self._oldest = min(self.heard.values())
            self._sync = True
            # every required partner accepted (a bound setup pre-fills roles, so count
            # the partners heard, not the roles filled)
            heard = self.heard
            if all(
                roles[i] is not None and (cc.roles[i] in heard or cc.roles[i] == ctx.role)
                for i in cc.required_idx
            ):
                self._requesting = False
                self.events.append("commit")
                if cc.optional:  # role sets: unbound optional members stay absent
                    self._absent(cc, roles)
            self.dirty = True
            return
        if roles[ri] is not None and roles[ri] != m.sender:
            return
        if role in ctx.absent:
            return  # an absent member's late accept: it hears my roles and quits
        if role == cc.initiator:
            # in a commitment (cc is set) my role and state are too; no run-time check on
            # the hot path
            mine = m.roles[cc.role_index[ctx.role]]  # type: ignore[index]
            if mine is not None and mine != self.robot:
                self._quit(SUPERSEDED, "none", now)
                return
            if cc.optional and m.state != REQUEST:  # the initiator has committed
                if mine is None:  # without me: I was an optional member too late
                    self._quit(SUPERSEDED, "none", now)
                    return
                if not ctx.absent and any(m.roles[i] is None for i in range(len(m.roles))):
                    self._absent(cc, m.roles)
            if None in roles:  # N-ary: learn the other partners from the initiator
                for i, r in enumerate(m.roles):
                    if r is not None and roles[i] is None:
                        roles[i] = r
                        self.dirty = True
        if roles[ri] is None:
            roles[ri] = m.sender
            self.dirty = True
        state = m.state
        known = ctx.known
        if known.get(role) != state:
            known[role] = state
            self.dirty = True
            self._sync = True
        if (m.phase is not None or m.bits is not None) and self._heard_phase(role, m):
            self.dirty = True
            self._sync = True
        heard = self.heard
        heard[role] = m.stamp  # seq order makes stamps non-decreasing per sender
        self._oldest = m.stamp if len(heard) == 1 else min(heard.values())
        # ctx.state is set while cc is (the ignores below: no run-time check on the hot path)
        if cc.phased:
            if cc.position_ahead(ctx.state, ctx.phase, state, m.phase or 0):  # type: ignore[arg-type]
                self.repeat_count = 0
        elif state in cc.behind[ctx.state]:  # type: ignore[index]
            self.repeat_count = 0  # §5.4: a partner shows a previous state

    def _absent(self, cc: CompiledCommitment, roles: Any) -> None:
        """Role sets: the optional members unbound when the instance formed are absent
        for its life (docs/protocol.md, "Role sets"): not partners, not waited for."""
        absent = frozenset(r for i, r in enumerate(cc.roles) if roles[i] is None)
        ctx = self.ctx
        ctx.absent = absent
        for r in absent:  # a late acceptor heard before I knew: forget it
            self.heard.pop(r, None)
            ctx.known.pop(r, None)
            ctx.known_phase.pop(r, None)
            ctx.known_bits.pop(r, None)
            self.roles[cc.role_index[r]] = None
        if self.heard:
            self._oldest = min(self.heard.values())
        self._sync = True

    def _heard_phase(self, role: str, m: SyncMsg) -> bool:
        """Record a partner's phase and latches; True when either changed."""
        ctx = self.ctx
        ph, bits = m.phase or 0, m.bits or 0
        if ctx.known_phase.get(role, 0) == ph and ctx.known_bits.get(role, 0) == bits:
            return False
        ctx.known_phase[role] = ph
        ctx.known_bits[role] = bits
        return True

    # ------------------------------------------------------------------ decide

    def _setup(self, now: float) -> SyncMsg | None:
        if not self.commitments:
            return None  # no commitment allowed: "none"
        ctx = self.ctx
        since_end = now - self.last_end_at
        if self.pending:
            for inst in list(self.pending):
                p = self.pending[inst]
                if p.msg.request_age(now) > p.cc.request_timeout + _EPS:
                    del self.pending[inst]
            for cc in self.commitments:
                if since_end < cc.min_time_diff - _EPS:
                    continue
                for inst, p in self.pending.items():
                    if p.cc is not cc:
                        continue
                    m = p.msg
                    role = next(
                        (
                            r
                            for i, r in enumerate(cc.roles)
                            if r != cc.initiator and m.roles[i] is None
                        ),
                        None,
                    )
                    if role is None:
                        continue
                    ctx.role, ctx.state = role, None
                    ctx.known = {cc.initiator: REQUEST}
                    ctx.addressed = m.to == self.robot
                    ok = any(f(ctx) for _, f in cc.accept_rules)
                    ctx.addressed = False
                    if ok:
                        del self.pending[inst]
                        return self._accept(cc, m, role, now)
                    ctx.role, ctx.known = None, {}
        for cc in self.commitments:
            if since_end < cc.min_time_diff - _EPS or not cc.request_rules:
                continue
            ctx.role, ctx.state, ctx.known = cc.initiator, None, {}
            for _rid, f, to_heuristic in cc.request_rules:
                if not f(ctx):
                    continue
                to = None
                if to_heuristic is not None:
                    to = self._heuristic(to_heuristic)
                    if to is None or to == self.robot:
                        continue
                return self._request(cc, to, now)
            ctx.role = None
        return None

    def _accept(self, cc: CompiledCommitment, m: SyncMsg, role: str, now: float) -> SyncMsg:
        ctx = self.ctx
        self.cur, self.instance = cc, m.instance
        self.roles = list(m.roles)
        self.roles[cc.role_index[role]] = self.robot
        ctx.role = role
        ctx.known = {cc.initiator: REQUEST}
        self._reset_phase()
        self.heard = {r: (m.stamp if r == cc.initiator else now) for r in cc.roles if r != role}
        self._oldest = min(self.heard.values())
        self._requesting = False
        self._tiebroke = False
        self.request_to = None
        self.started_at = now
        self._enter(ACCEPT, now)
        self.events.append("accept")
        return self._send(now)

    def bound_request(
        self,
        cc: CompiledCommitment,
        instance: str,
        roles: tuple[str, ...] | None,
        to: str | None,
        now: float,
    ) -> SyncMsg:
        """Open a bound instance as its initiator (a nested cell, docs/protocol.md
        "Nested commitments"): its id is given; ``roles`` (None: unfilled, as a
        request's) and ``to`` as a request's."""
        return self._request(cc, to, now, instance, roles)

    def bound_accept(self, cc: CompiledCommitment, m: SyncMsg, role: str, now: float) -> SyncMsg:
        """Accept the bound request ``m`` in ``role`` (no accept rule is evaluated)."""
        self.last_seq[m.sender] = max(m.seq, self.last_seq.get(m.sender, -1))
        return self._accept(cc, m, role, now)

    def abandon(self, reason: str, now: float) -> None:
        """End the current instance with no outcome and nothing sent (its outer
        commitment left the cell that runs it)."""
        if self.cur is not None:
            self._quit(reason, "none", now)

    def _request(
        self,
        cc: CompiledCommitment,
        to: str | None,
        now: float,
        instance: str | None = None,
        roles: tuple[str, ...] | None = None,
    ) -> SyncMsg:
        ctx = self.ctx
        self._counter += 1
        self.cur, self.instance = cc, instance or f"{self.robot}#{self._counter}"
        self.roles = list(roles) if roles is not None else [None] * len(cc.roles)
        self.roles[cc.role_index[cc.initiator]] = self.robot
        ctx.role, ctx.known = cc.initiator, {}
        self._reset_phase()
        self.heard = {}
        self._requesting = True
        self._tiebroke = False
        self.request_to = to
        self.started_at = now
        self._enter(REQUEST, now)
        self.events.append("request" if to is None else f"request:{to}")
        return self._send(now)

    def _wait_accept(self, now: float) -> SyncMsg | None:
        cc = self.cur
        assert cc is not None
        if now - self.started_at >= cc.request_timeout - _EPS:
            self._quit(REQUEST_EXPIRED, "none", now)
            return None
        if now - self.last_sent_at >= cc.contact_repeat - _EPS:
            self.events.append("keepalive")
            return self._send(now)
        return None

    def decide(self, now: float) -> SyncMsg | None:
        """Steps 2-3 of one tick at time ``now``; the sync message to send, if any."""
        cc = self.cur
        if cc is None:
            return self._setup(now)
        if self._requesting:
            return self._wait_accept(now)
        ctx = self.ctx
        st: str = ctx.state  # type: ignore[assignment]  # set while cc is (no check: hot)
        is_end, ahead, behind, rules = cc.info[st]
        # 1. End (only an end state can end)
        if is_end:
            done, out = self._end_step(cc, st, now)
            if done:
                return out
        # 2. Lost contact: a partner unheard for more than contact.timeout
        if self._oldest < now - cc.timeout_eps:
            return self._lost_contact(st, now)
        # 3. Follow the partner furthest ahead / 4. else resend to a partner behind
        send = False
        best = None
        best_phase = 0
        if self._sync:  # a known state or mine changed: look again
            self._sync = False
            behind_any = False
            rank = cc.rank
            if cc.phased:
                best, best_phase, behind_any = self._furthest(cc, st)
            else:
                for k in ctx.known.values():
                    if k in ahead:
                        if best is None or rank[k] > rank[best]:
                            best = k
                    elif k in behind:
                        behind_any = True
            self._behind_any = behind_any
        else:
            behind_any = self._behind_any
        if best is not None:
            self._enter(best, now)
            if cc.phased and best not in cc.end_states:
                ctx.phase = best_phase
            self.events.append(f"follow:{best}")
            send = True
            st = best
            rules = cc.info[st][3]
        elif behind_any and self.repeat_count < cc.repeat_max:
            self.repeat_count += 1
            self.events.append("resend")
            send = True
        # 5. Switch: every rule from my state, highest priority first; two targets of
        # the deciding priority at once is a conflict
        if rules:
            ctx.now = now
            latch = cc.latch_from.get(st)
            if latch is not None and self._latch(latch):
                send = True
            hit = None
            conflict = None
            for rule in rules:
                if hit is not None and rule[3] < hit[3]:
                    break  # a lower priority never conflicts with the rule that decides
                if rule[2](ctx) and (not rule[4] or self._phase_guard()):
                    if hit is None:
                        hit = rule
                    elif rule[1] != hit[1]:
                        conflict = (conflict or [hit[0]]) + [rule[0]]
            if conflict is not None:
                self.events.append("conflict:" + ",".join(conflict))
            elif hit is not None:
                phase = ctx.phase
                self._enter(hit[1], now)
                if hit[4]:  # a back edge: a new phase
                    ctx.phase = phase + 1
                self.events.append(f"switch:{hit[0]}")
                send = True
        # 6. Keep-alive
        if send or now - self.last_sent_at >= cc.repeat_eps:
            if not send:
                self.events.append("keepalive")
            return self._send(now)
        return None

    def quiet_until(self) -> float:
        """Before when :meth:`decide` surely does nothing while no message arrives and
        the behaviour keeps ``running`` (runtime/stack.py: the outer of a running cell);
        -inf when it may act next tick. Nothing to do: committed in a state of
        ``cc.quiet_while_running``, nobody to follow or resend to, neither keep-alive
        nor lost contact due (1e-6 s keeps :meth:`decide`'s comparisons safe)."""
        cc = self.cur
        if (
            cc is None
            or self._requesting
            or self._sync
            or self.entering is not None
            or self.ctx.status != "running"
            or self.ctx.state not in cc.quiet_while_running
            or (self._behind_any and self.repeat_count < cc.repeat_max)
        ):
            return -1e18
        due = min(self.last_sent_at + cc.repeat_eps, self._oldest + cc.timeout_eps)
        return due - 1e-6

    def _furthest(self, cc: CompiledCommitment, st: str) -> tuple[str | None, int, bool]:
        """Phased follow: the partner position furthest ahead by (end, phase, rank),
        its phase, and whether some partner is behind."""
        ctx = self.ctx
        mine = ctx.phase
        kph = ctx.known_phase
        best, best_key, best_phase, behind_any = None, None, 0, False
        for role, k in ctx.known.items():
            kp = kph.get(role, 0)
            if cc.position_ahead(k, kp, st, mine):
                key = (k in cc.end_states, kp, cc.rank[k])
                if best_key is None or key > best_key:
                    best, best_key, best_phase = k, key, kp
            elif cc.position_ahead(st, mine, k, kp):
                behind_any = True
        return best, best_phase, behind_any

    def _phase_guard(self) -> bool:
        """A back edge is taken only when every partner is known in my phase."""
        ctx = self.ctx
        kph, mine = ctx.known_phase, ctx.phase
        return all(kph.get(role, 0) == mine for role in ctx.known)

    def _latch(self, latch: tuple[tuple[int, Cond], ...]) -> bool:
        """Set the latches whose barrier condition holds now; True when one was set."""
        ctx = self.ctx
        new = False
        for bit, f in latch:
            if not ctx.latched & bit and f(ctx):
                ctx.latched |= bit
                self.events.append(f"latch:{bit.bit_length() - 1}")
                new = True
        return new

    def _end_step(self, cc: CompiledCommitment, st: str, now: float) -> tuple[bool, SyncMsg | None]:
        """Step 3.1: quit when every partner is known ended (with the tiebreak rule)."""
        known = self.ctx.known
        ends = cc.end_states
        partners = len(cc.roles) - 1 - len(self.ctx.absent)
        if len(known) != partners or not all(k in ends for k in known.values()):
            return False, None
        tb = cc.tiebreak
        if tb is None or all(k == st for k in known.values()):
            # all agree (or no tiebreak: each keeps its own end state)
            self._quit(TIEBREAK if self._tiebroke else BOTH_ENDED, st, now)
            return True, None
        if st != tb:  # the end states differ: the tiebreak state wins
            self._tiebroke = True
            self._enter(tb, now)
            self.events.append(f"tiebreak:{tb}")
            return True, self._send(now)
        return False, None

    def _lost_contact(self, st: str, now: float) -> SyncMsg | None:
        """Step 3.2: in an end state quit keeping it; an acceptor that never saw the
        commitment form (in accept, its initiator known only in request) quits with no
        outcome and sends nothing; else fail, say so once, quit."""
        if st in END_STATES:
            self._quit(LOST_CONTACT, st, now)
            return None
        cc = self.cur
        ctx = self.ctx
        if (
            st == ACCEPT
            and cc is not None
            and ctx.role != cc.initiator
            and ctx.known.get(cc.initiator) == REQUEST
        ):
            self._quit(LOST_CONTACT, "none", now)
            return None
        self._enter(FAILED, now)
        out = self._send(now)
        self._quit(LOST_CONTACT, FAILED, now)
        return out

    # ------------------------------------------------------------------ helpers

    def _enter(self, state: str, now: float) -> None:
        if self.entering is not None:
            self.entering()
        ctx = self.ctx
        ctx.state = state
        ctx.entered_at = now
        ctx.latched = 0
        self.repeat_count = 0
        self.dirty = True
        self._sync = True

    def _send(self, now: float) -> SyncMsg:
        self._seq += 1
        self.last_sent_at = now
        cc = self.cur
        assert cc is not None and self.instance is not None
        ctx = self.ctx
        return SyncMsg(
            cc.name,
            self.instance,
            self.robot,
            ctx.role,  # type: ignore[arg-type]
            ctx.state,  # type: ignore[arg-type]
            tuple(self.roles),
            self.request_to if self._requesting else None,
            self._seq,
            now,
            ctx.phase if cc.phased else None,
            ctx.latched if cc.nbar else None,
            self.started_at if self._requesting else None,
        )

    def _quit(self, reason: str, outcome: str, now: float) -> None:
        cc = self.cur
        assert cc is not None and self.instance is not None
        ctx = self.ctx
        inst, role = self.instance, ctx.role or ""
        self.ended.append(
            Ended(cc.name, inst, self.robot, role, outcome, reason, self.started_at, now)
        )
        self.events.append(f"end:{reason}:{outcome}")
        self.cur = None
        self.instance = None
        self.roles = []
        self.heard = {}
        self._requesting = False
        self.request_to = None
        self.last_end_at = now
        ctx.role = None
        ctx.state = None
        ctx.known = {}
        ctx.entered_at = now
        ctx.absent = frozenset()
        self._reset_phase()
        self.repeat_count = 0
        self.dirty = True

    def _reset_phase(self) -> None:
        ctx = self.ctx
        ctx.phase = 0
        ctx.latched = 0
        if ctx.known_phase:
            ctx.known_phase = {}
        if ctx.known_bits:
            ctx.known_bits = {}

    def publish(self, bb: Any, now: float) -> None:
        """Write the §5.3 synchronisation variables into the blackboard (on change)."""
        self.dirty = False
        ctx = self.ctx
        cc = self.cur
        bb.set("current.commitment", cc.name if cc else None, now)
        bb.set("current.commitment.role", ctx.role, now)
        bb.set("current.commitment.state", ctx.state, now)
        if cc is None:
            return
        for i, role in enumerate(cc.roles):
            bb.set(f"{cc.name}.{role}", self.roles[i] if i < len(self.roles) else None, now)
            st = ctx.state if role == ctx.role else ctx.known.get(role)
            bb.set(f"{cc.name}.{role}.state", st, now)
