"""The relational layer: the commitment protocol of ``docs/protocol.md`` (§4.2, §5.3-5.5).

Two halves:

* :class:`CompiledCommitment` is built once per IR :class:`~relbeh_dsl.ir.Commitment`:
  the state DAG as precomputed *ahead*/*behind* reachability sets, a rank for "furthest
  ahead", switch rules indexed by source state, setup rules, the role table and the
  comm parameters as plain floats. No pydantic object is touched on the hot path.
* :class:`Relational` is one robot's protocol state machine: :meth:`Relational.receive`
  takes one sync message, :meth:`Relational.decide` runs steps 2-3 of one tick and
  returns the one sync message to send (or None).

Roles, role -> robot maps and partner states are N-ary throughout (lists aligned with
``Commitment.roles``, dicts keyed by role), so a commitment of more than two robots is an
extension of the data, not a rewrite (§9.1.2): the initiator commits once every role is
filled, follows the partner furthest ahead, and ends when every partner is known ended.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from typing import Any, NamedTuple

from relbeh_dsl import ir
from relbeh_dsl.ir import ACCEPT, DONE, END_STATES, FAILED, REQUEST
from runtime.conditions import Cond, ConditionCompiler, Ctx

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
    opened: float | None = None

    def request_age(self, now: float) -> float:
        """How long ago this request's instance was opened (its first request)."""
        return now - (self.stamp if self.opened is None else self.opened)

    def nbytes(self) -> int:
        """Size on the air of a compact binary encoding (strings + 12 bytes of header)."""
        n = 12 + len(self.commitment) + len(self.instance) + len(self.sender)
        n += len(self.sender_role) + len(self.state) + (len(self.to) + 1 if self.to else 1)
        for r in self.roles:
            n += len(r) + 1 if r else 1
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


class CompiledCommitment:
    """Indices built once from an IR commitment (read-only afterwards)."""

    def __init__(self, c: ir.Commitment, comp: ConditionCompiler) -> None:
        self.ir = c
        self.name = c.name
        self.roles = tuple(c.roles)
        self.role_index = {r: i for i, r in enumerate(self.roles)}
        self.initiator = c.initiator
        p = c.params
        self.contact_repeat = float(p.contact_repeat)
        self.contact_timeout = float(p.contact_timeout)
        self.repeat_max = int(p.repeat_max)
        self.request_timeout = float(p.request_timeout)
        self.min_time_diff = float(p.setup_min_time_diff)
        self.timeout_eps = self.contact_timeout + _EPS  # "more than contact.timeout"
        self.repeat_eps = self.contact_repeat - _EPS  # "at least contact.repeat"
        self.tiebreak = c.tiebreak
        self.states = tuple(s.name for s in c.states)
        self.phase = {s.name: s.phase.value for s in c.states}
        self.loop_states = frozenset(c.loop_states)
        self.end_states = frozenset(END_STATES)

        edges: dict[str, set[str]] = {s: set() for s in self.states}
        for s in (REQUEST, ACCEPT, DONE, FAILED):
            edges.setdefault(s, set())
        edges[REQUEST].add(ACCEPT)
        for s in c.states:
            for pred in s.predecessors:
                edges.setdefault(pred, set()).add(s.name)
        for r in c.rules:
            for src in r.sources:
                edges.setdefault(src, set()).add(r.target)
        self.edges = {k: frozenset(v) for k, v in edges.items()}
        self.ahead = {s: _reachable(self.edges, s) for s in self.edges}
        self.behind = {
            s: frozenset(x for x in self.edges if s in self.ahead[x]) for s in self.edges
        }
        self.rank = _ranks(self.edges)

        by_src: dict[str, list[tuple[str, str, Cond]]] = {}
        for r in c.rules:
            f = comp.condition(r.condition)
            for src in r.sources:
                by_src.setdefault(src, []).append((r.id, r.target, f))
        self.rules_from = {k: tuple(v) for k, v in by_src.items()}
        self.request_rules = tuple(
            (s.id, comp.condition(s.condition), s.to) for s in c.setup if s.kind == "request"
        )
        self.accept_rules = tuple(
            (s.id, comp.condition(s.condition)) for s in c.setup if s.kind == "accept"
        )
        self.cells = {(t.role, t.state): t.primitive for t in c.table}
        #: per state, what one committed tick needs: (is end state, ahead, behind, rules)
        self.info = {
            st: (
                st in self.end_states,
                self.ahead[st],
                self.behind[st],
                self.rules_from.get(st, ()),
            )
            for st in self.edges
        }

    def is_ahead(self, other: str, mine: str) -> bool:
        """``other`` is ahead of ``mine``: reachable from it in the DAG, and not equal."""
        return other in self.ahead.get(mine, ())


def _reachable(edges: dict[str, frozenset[str]], start: str) -> frozenset[str]:
    seen: set[str] = set()
    todo = deque(edges.get(start, ()))
    while todo:
        s = todo.popleft()
        if s in seen:
            continue
        seen.add(s)
        todo.extend(edges.get(s, ()))
    seen.discard(start)
    return frozenset(seen)


def _ranks(edges: dict[str, frozenset[str]]) -> dict[str, int]:
    """Longest-path depth from ``request`` (breaks "furthest ahead" ties by depth)."""
    rank = dict.fromkeys(edges, 0)
    for _ in range(len(edges)):  # Bellman-Ford style relaxation; a DAG settles fast
        changed = False
        for a, outs in edges.items():
            for b in outs:
                if rank[b] < rank[a] + 1 and rank[a] < len(edges):
                    rank[b] = rank[a] + 1
                    changed = True
        if not changed:
            break
    return rank


class _Pending(NamedTuple):
    cc: CompiledCommitment
    msg: SyncMsg


class Relational:
    """One robot's relational layer. Its live variables sit on the shared :class:`Ctx`
    (``role``, ``state``, ``known``, ``entered_at``) so conditions read them directly."""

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
            self.heard[role] = m.stamp
            self._oldest = min(self.heard.values())
            self._sync = True
            if all(r is not None for r in roles):
                self._requesting = False
                self.events.append("commit")
            self.dirty = True
            return
        if roles[ri] is not None and roles[ri] != m.sender:
            return
        if role == cc.initiator:
            mine = m.roles[cc.role_index[ctx.role]]
            if mine is not None and mine != self.robot:
                self._quit(SUPERSEDED, "none", now)
                return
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
        heard = self.heard
        heard[role] = m.stamp  # seq order makes stamps non-decreasing per sender
        self._oldest = m.stamp if len(heard) == 1 else min(heard.values())
        if state in cc.behind[ctx.state]:
            self.repeat_count = 0  # §5.4: a partner shows a previous state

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
        self.heard = {r: (m.stamp if r == cc.initiator else now) for r in cc.roles if r != role}
        self._oldest = min(self.heard.values())
        self._requesting = False
        self._tiebroke = False
        self.request_to = None
        self.started_at = now
        self._enter(ACCEPT, now)
        self.events.append("accept")
        return self._send(now)

    def _request(self, cc: CompiledCommitment, to: str | None, now: float) -> SyncMsg:
        ctx = self.ctx
        self._counter += 1
        self.cur, self.instance = cc, f"{self.robot}#{self._counter}"
        self.roles = [None] * len(cc.roles)
        self.roles[cc.role_index[cc.initiator]] = self.robot
        ctx.role, ctx.known = cc.initiator, {}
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
        st = ctx.state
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
        if self._sync:  # a known state or mine changed: look again
            self._sync = False
            behind_any = False
            rank = cc.rank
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
            self.events.append(f"follow:{best}")
            send = True
            st = best
            rules = cc.info[st][3]
        elif behind_any and self.repeat_count < cc.repeat_max:
            self.repeat_count += 1
            self.events.append("resend")
            send = True
        # 5. Switch: every rule from my state; two targets at once is a conflict
        if rules:
            ctx.now = now
            hit = None
            conflict = None
            for rule in rules:
                if rule[2](ctx):
                    if hit is None:
                        hit = rule
                    elif rule[1] != hit[1]:
                        conflict = (conflict or [hit[0]]) + [rule[0]]
            if conflict is not None:
                self.events.append("conflict:" + ",".join(conflict))
            elif hit is not None:
                self._enter(hit[1], now)
                self.events.append(f"switch:{hit[0]}")
                send = True
        # 6. Keep-alive
        if send or now - self.last_sent_at >= cc.repeat_eps:
            if not send:
                self.events.append("keepalive")
            return self._send(now)
        return None

    def _end_step(self, cc: CompiledCommitment, st: str, now: float) -> tuple[bool, SyncMsg | None]:
        """Step 3.1: quit when every partner is known ended (with the tiebreak rule)."""
        known = self.ctx.known
        ends = cc.end_states
        if len(known) != len(cc.roles) - 1 or not all(k in ends for k in known.values()):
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
        """Step 3.2: in an end state quit keeping it; else fail, say so once, quit."""
        if st in END_STATES:
            self._quit(LOST_CONTACT, st, now)
            return None
        self._enter(FAILED, now)
        out = self._send(now)
        self._quit(LOST_CONTACT, FAILED, now)
        return out

    # ------------------------------------------------------------------ helpers

    def _enter(self, state: str, now: float) -> None:
        ctx = self.ctx
        ctx.state = state
        ctx.entered_at = now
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
            self.started_at if self._requesting else None,
        )

    def _quit(self, reason: str, outcome: str, now: float) -> None:
        cc = self.cur
        assert cc is not None and self.instance is not None
        ctx = self.ctx
        self.ended.append(
            Ended(
                cc.name,
                self.instance,
                self.robot,
                ctx.role or "",
                outcome,
                reason,
                self.started_at,
                now,
            )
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
        self.repeat_count = 0
        self.dirty = True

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
