"""A robot's relational layer as a stack of commitment instances (IR 1.3).

docs/protocol.md, "Nested commitments", is the statement this module implements. The
bottom level is the robot's ordinary :class:`~runtime.commitment.Relational` (setup and
all); every level above it is a *bound* instance that a lookup-table cell of the level
below runs. Each level is a complete :class:`Relational` with its own known states,
timers, seq filter and messages, so the protocol of every level is literally the one
proved for it; this module only starts, feeds, reads and ends the levels:

* **Contexts.** The robot's :class:`~runtime.conditions.Ctx` (the one the individual
  layer, the primitive runner and the trace read) always belongs to the top level. A
  level with a level above it runs on a private copy, whose ``primitive``/``status`` say
  that its cell's commitment is running; once the level above ends, its outcome is the
  cell's ``success``/``failure`` until the level leaves that position.
* **Messages.** Routed by instance id: a level's own id, a kept request for an id not
  started yet (the latest per id), or the bottom level.
* **Order in a tick.** Levels decide from the top down (an inner end is seen by its
  outer in the same tick); then every level whose outer left the cell's position is
  abandoned; then a cell the top level has just entered pushes its level.
* **A waiting outer is not decided.** A level below the top whose state's every rule
  needs ``succeeded``/``failed`` (its cell's status is ``running``) can do nothing until
  a message reaches it, its keep-alive is due or contact may be lost
  (:meth:`Relational.quiet_until`); until then its decide is skipped, which is the
  same as running it (``bench/identity.py``: the traces do not change).

A robot whose commitments have no nested cell gets a plain :class:`Relational`
(:func:`make_relational`): the thesis' hot path is unchanged.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from typing import TYPE_CHECKING, Any

from relbeh_dsl.ir_common import DONE, REQUEST
from runtime.commitment import CompiledCommitment, Ended, Relational, SyncMsg
from runtime.conditions import Ctx

if TYPE_CHECKING:
    from relbeh_dsl import ir

__all__ = ["OUTER_LEFT", "Stack", "make_relational", "with_inner"]

#: ending reason of an inner instance whose outer left the cell running it
OUTER_LEFT = "outer_left"
#: ending reason of a bound acceptor that never heard its request
NO_REQUEST = "no_request"
#: requests kept for inner instances not started yet (the latest per id)
KEEP = 8
#: the deepest stack: relbeh_dsl.nesting.MAX_DEPTH nested levels over the bottom one
#: (a test keeps the two equal; the runtime imports nothing but the IR)
MAX_LEVELS = 9
_EPS = 1e-9
_NEVER = -1e18


def _move_level(src: Ctx, dst: Ctx) -> None:
    """Copy the fields of a Ctx that belong to one level (the rest is the robot's)."""
    dst.role, dst.state, dst.known, dst.entered_at = src.role, src.state, src.known, src.entered_at
    dst.phase, dst.latched, dst.absent = src.phase, src.latched, src.absent
    dst.known_phase, dst.known_bits = src.known_phase, src.known_bits


def with_inner(commitments: Iterable[ir.Commitment]) -> Iterator[ir.Commitment]:
    """Every commitment and, depth first, each one its cells run (once per name)."""
    seen: set[str] = set()
    todo = list(commitments)[::-1]
    while todo:
        c = todo.pop()
        if c.name in seen:
            continue
        seen.add(c.name)
        yield c
        todo.extend(reversed(c.inner))


def make_relational(
    robot: str,
    commitments: tuple[CompiledCommitment, ...],
    ctx: Ctx,
    heuristic: Callable[[str], Any],
    compile_inner: Callable[[ir.Commitment], CompiledCommitment],
) -> Relational | Stack:
    """The relational layer for a robot: a :class:`Stack` when one of its commitments
    (at any depth) has a nested cell, else the plain :class:`Relational`."""
    if any(cc.nested for cc in commitments):
        return Stack(robot, commitments, ctx, heuristic, compile_inner)
    return Relational(robot, commitments, ctx, heuristic)


class _Bound:
    """A level above the bottom: where it came from and how far its setup got."""

    __slots__ = ("cc", "initiator", "instance", "phase", "position", "request", "role", "since")

    def __init__(
        self,
        instance: str,
        position: tuple[str | None, str | None, int],
        cc: CompiledCommitment,
        role: str,
        initiator: bool,
        since: float,
        request: SyncMsg | None,
    ) -> None:
        self.instance = instance  # <outer id>/<state>@<phase>
        self.position = position  # the outer's (instance, state, phase) running the cell
        self.cc = cc
        self.role = role  # mine in the inner commitment
        self.initiator = initiator
        self.since = since  # when it was pushed
        self.request = request  # a bound acceptor: the request heard, not yet taken
        #: WAIT (a bound acceptor before accepting), RUN, or GAVE_UP
        self.phase = RUN if initiator else WAIT


WAIT, RUN, GAVE_UP = 0, 1, 2


class Stack:
    """One robot's relational layer with nested commitments: the engine uses it as it
    uses a :class:`Relational` (``receive``, ``decide``, ``extra``, ``publish``, ``cur``,
    ``instance``, ``events``, ``ended``, ``dirty``)."""

    __slots__ = (
        "_compile",
        "_heuristic",
        "_cells",
        "_inner",
        "_spare",
        "bound",
        "ctx",
        "ended",
        "events",
        "extra",
        "kept",
        "levels",
        "ran",
        "robot",
        "wake",
    )

    def __init__(
        self,
        robot: str,
        commitments: tuple[CompiledCommitment, ...],
        ctx: Ctx,
        heuristic: Callable[[str], Any],
        compile_inner: Callable[[ir.Commitment], CompiledCommitment],
    ) -> None:
        self.robot = robot
        self.ctx = ctx
        self._heuristic = heuristic
        self._compile = compile_inner
        base = Relational(robot, commitments, ctx, heuristic)
        self.events: list[str] = base.events
        self.ended = base.ended
        self.levels: list[Relational] = [base]
        self.bound: list[_Bound | None] = [None]
        #: per level: the cell that ran at a position, and its status there
        self.ran: list[tuple[tuple[str | None, str | None, int], str, str] | None] = [None]
        #: per level below the top: before when its decide is sure to do nothing
        #: (Relational.quiet_until): the outer of a running cell mostly waits
        self.wake: list[float] = [_NEVER]
        self.kept: dict[str, SyncMsg] = {}
        self.extra: list[SyncMsg] = []
        #: per (outer, inner name): the inner compiled once; per (outer, role, state):
        #: the nested cell there, resolved once (Stack._cell)
        self._inner: dict[tuple[int, str], CompiledCommitment] = {}
        self._cells: dict[
            tuple[int, str, str], tuple[CompiledCommitment, str, tuple[int, ...]] | None
        ] = {}
        #: private contexts of popped levels, reused by the next push
        self._spare: list[Ctx] = []

    # ------------------------------------------------------------------ queries

    @property
    def top(self) -> Relational:
        return self.levels[-1]

    @property
    def cur(self) -> CompiledCommitment | None:
        """The innermost running level's commitment (it selects the primitive)."""
        return self.levels[-1].cur

    @property
    def instance(self) -> str | None:
        return self.levels[-1].instance

    @property
    def committed(self) -> bool:
        return self.levels[0].committed

    @property
    def requesting(self) -> bool:
        return self.levels[-1].requesting

    @property
    def roles(self) -> list[str | None]:
        return self.levels[-1].roles

    @property
    def dirty(self) -> bool:
        levels = self.levels  # the engine asks every tick: no generator
        return (
            levels[0].dirty
            or (len(levels) > 1 and levels[-1].dirty)
            or (len(levels) > 2 and self._mid_dirty())
        )

    def _mid_dirty(self) -> bool:
        return any(rel.dirty for rel in self.levels[1:-1])

    def partners(self) -> tuple[str, ...]:
        return self.levels[-1].partners()

    def depth(self) -> int:
        """How many levels run (1: no nested commitment now)."""
        return len(self.levels)

    # ------------------------------------------------------------------ receive

    def receive(self, m: SyncMsg, now: float) -> None:
        """Route one message to its level by instance id (docs/protocol.md)."""
        inst = m.instance
        levels = self.levels
        top = len(levels) - 1
        for k in range(top, 0, -1):
            rel = levels[k]
            if rel.instance == inst:
                rel.receive(m, now)
                if k < top:
                    self.wake[k] = rel.quiet_until()
                return
            b = self.bound[k]
            if b is not None and b.instance == inst:  # my bound acceptor, still waiting
                if m.state == REQUEST and b.phase == WAIT:
                    old = b.request
                    if old is None or m.seq > old.seq:
                        b.request = m
                return
        if inst == levels[0].instance or "/" not in inst:
            rel = levels[0]
            rel.receive(m, now)
            if top:
                self.wake[0] = rel.quiet_until()
        elif m.state == REQUEST:  # for an inner instance not started here yet
            old = self.kept.get(inst)
            if old is None or m.seq > old.seq:
                self.kept.pop(inst, None)
                if len(self.kept) >= KEEP:
                    del self.kept[next(iter(self.kept))]
                self.kept[inst] = m

    # ------------------------------------------------------------------ decide

    def decide(self, now: float) -> SyncMsg | None:
        """One tick of every level, top down; the first message (the rest in
        :attr:`extra`, which the engine sends and clears)."""
        out = self.extra
        levels = self.levels
        k = len(levels) - 1
        ctx = self.ctx
        bound = self.bound
        while True:  # the top level (the robot's context); again after each pop
            rel = levels[k]
            b = bound[k]
            if b is not None and b.phase != RUN:
                msg = self._await(b, rel, now)
            else:
                ran = self.ran[k]
                if ran is None:
                    msg = rel.decide(now)
                elif ran[0] == (rel.instance, ctx.state, ctx.phase):
                    # the cell's commitment ended: its outcome is the cell's status
                    # (the runner's own values come back after the decision)
                    p, s = ctx.primitive, ctx.status
                    ctx.primitive, ctx.status = ran[1], ran[2]

                    def fresh(p: str | None = p, s: str = s) -> None:
                        ctx.primitive, ctx.status = p, s  # left the position

                    rel.entering = fresh
                    msg = rel.decide(now)
                    rel.entering = None
                    ctx.primitive, ctx.status = p, s
                else:  # a position once left never comes back (docs/protocol.md)
                    self.ran[k] = None
                    msg = rel.decide(now)
            if msg is not None:
                out.append(msg)
            k -= 1
            if b is None or rel.cur is not None or b.phase == WAIT:
                break
            self._pop(self._outcome(b), now)
        wake = self.wake
        while k >= 0:  # the levels below, each on its private context
            if now >= wake[k]:  # else its cell runs and nothing is due: decide is idle
                rel = levels[k]
                lctx = rel.ctx
                lctx.now = now
                lctx.player_role = ctx.player_role
                msg = rel.decide(now)
                if msg is not None:
                    out.append(msg)
                wake[k] = rel.quiet_until()
                b = bound[k]
                if b is not None and rel.cur is None:
                    self._pop(self._outcome(b), now)
            k -= 1
        # a level's position changes only by entering a state or quitting, and both set
        # its entered_at to now: a tick that moved no level abandons and pushes nothing
        n = len(levels)
        if n > 1 and (
            levels[0].ctx.entered_at == now
            or (n > 2 and any(rel.ctx.entered_at == now for rel in levels[1:-1]))
        ):
            self._abandon(now)
        top = levels[-1]
        cc = top.cur
        if cc is not None and cc.nested and top.ctx.entered_at == now:
            self._push(now, out)
        if not out:
            return None
        return out.pop(0)

    def _outcome(self, b: _Bound) -> str:
        for e in reversed(self.ended):
            if e.instance == b.instance:
                return e.outcome
        return "none"

    def _await(self, b: _Bound, rel: Relational, now: float) -> SyncMsg | None:
        """A bound acceptor: accept the request once heard (its window still open);
        give up after ``request.timeout + contact.timeout`` of waiting."""
        m = b.request
        cc = b.cc
        if m is not None:
            b.request = None
            if m.request_age(now) <= cc.request_timeout + _EPS:
                b.phase = RUN
                return rel.bound_accept(cc, m, b.role, now)
        if now - b.since > cc.request_timeout + cc.contact_timeout + _EPS:
            b.phase = GAVE_UP
            self.ended.append(
                Ended(cc.name, b.instance, self.robot, b.role, "none", NO_REQUEST, b.since, now)
            )
            self.events.append(f"end:{NO_REQUEST}:none")
        return None

    # ------------------------------------------------------------------ push / pop

    def _push(self, now: float, out: list[SyncMsg]) -> None:
        """Push the level a cell of the top level runs, if it has just entered one."""
        levels = self.levels
        rel = levels[-1]
        cc = rel.cur
        if cc is None or not cc.nested or rel.requesting or len(levels) >= MAX_LEVELS:
            return
        k = len(levels) - 1
        ctx = self.ctx
        cell = self._cell(cc, ctx.role, ctx.state)  # type: ignore[arg-type]
        if cell is None:
            return
        pos = (rel.instance, ctx.state, ctx.phase)
        ran = self.ran[k]
        if ran is not None and ran[0] == pos:
            return  # once per entry of the position
        icc, role, bound_idx = cell
        roles = rel.roles
        if any(roles[i] is None for i in bound_idx):
            return  # a role still unfilled (cannot happen once committed)
        inst = f"{rel.instance}/{ctx.state}@{ctx.phase}"
        # the outer moves to a private context; the new level takes the robot's
        spare = self._spare
        priv = spare.pop() if spare else Ctx(self.robot, ctx.bb, ctx.world)
        _move_level(ctx, priv)
        priv.player_role, priv.now = ctx.player_role, now
        priv.primitive, priv.status = icc.name, "running"
        rel.ctx = priv
        ctx.role, ctx.state, ctx.known = None, None, {}
        ctx.phase, ctx.latched, ctx.known_phase, ctx.known_bits = 0, 0, {}, {}
        ctx.entered_at, ctx.absent = now, frozenset()
        child = Relational(self.robot, (), ctx, self._heuristic)
        child.events = self.events
        child.ended = self.ended
        initiator = role == icc.initiator
        b = _Bound(inst, pos, icc, role, initiator, now, self.kept.pop(inst, None))
        levels.append(child)
        self.bound.append(b)
        self.ran.append(None)
        self.wake[k] = _NEVER  # the outer now runs on its private context: look again
        self.wake.append(_NEVER)
        self.ran[k] = (pos, icc.name, "running")
        self.events.append(f"nest:{icc.name}@{inst}")
        if initiator:  # a request like any other (unfilled roles, broadcast): the model's
            out.append(child.bound_request(icc, inst, None, None, now))
        else:
            msg = self._await(b, child, now)
            if msg is not None:
                out.append(msg)

    def _cell(
        self, cc: CompiledCommitment, role: str, state: str
    ) -> tuple[CompiledCommitment, str, tuple[int, ...]] | None:
        """The nested cell of ``role`` in ``state``: the inner commitment, the inner
        role ``role`` plays, and the outer role indices the binding names (None: the
        cell runs a primitive)."""
        key = (id(cc), role, state)
        if key in self._cells:
            return self._cells[key]
        nc = cc.nested.get((role, state))
        hit = None
        if nc is not None:
            inner = cc.ir.inner_commitment(nc.commitment)
            assert inner is not None  # the compiler embeds every commitment a cell runs
            icc = self._inner.get((id(cc), inner.name))
            if icc is None:
                icc = self._inner[(id(cc), inner.name)] = self._compile(inner)
            mine = nc.inner_role(role)
            assert mine is not None  # the compiler binds every row's role (RB136)
            hit = (icc, mine, tuple(cc.role_index[o] for _, o in nc.binding))
        self._cells[key] = hit
        return hit

    def _pop(self, outcome: str, now: float) -> None:
        """Pop the top level; its outer takes the robot's context back, with the
        cell's status (``success`` for done, else ``failure``)."""
        levels = self.levels
        levels.pop()
        b = self.bound.pop()
        self.ran.pop()
        self.wake.pop()
        assert b is not None
        parent = levels[-1]
        priv, ctx = parent.ctx, self.ctx
        _move_level(priv, ctx)
        parent.ctx = ctx
        self._spare.append(priv)
        status = "success" if outcome == DONE else "failure"
        k = len(levels) - 1
        self.ran[k] = (b.position, b.cc.name, status)
        parent.dirty = True
        self.events.append(f"unnest:{b.cc.name}:{outcome}")

    def _abandon(self, now: float) -> None:
        """End every level whose outer has left the position of the cell running it
        (an outer failure ends the inner one)."""
        levels = self.levels
        for k in range(1, len(levels)):
            outer = levels[k - 1]
            b = self.bound[k]
            assert b is not None
            octx = outer.ctx
            pos = b.position
            if outer.instance != pos[0] or octx.state != pos[1] or octx.phase != pos[2]:
                while len(levels) > k:
                    top = levels[-1]
                    tb = self.bound[-1]
                    assert tb is not None
                    if top.cur is not None:
                        top.abandon(OUTER_LEFT, now)
                    elif tb.phase == WAIT:  # a bound acceptor that never accepted
                        self.ended.append(
                            Ended(
                                tb.cc.name,
                                tb.instance,
                                self.robot,
                                tb.role,
                                "none",
                                OUTER_LEFT,
                                tb.since,
                                now,
                            )
                        )
                        self.events.append(f"end:{OUTER_LEFT}:none")
                    self._pop("none", now)
                    self.ran[-1] = None  # the position was left: nothing to report
                return

    # ------------------------------------------------------------------ publish

    def publish(self, bb: Any, now: float) -> None:
        """Every level's §5.3 variables, the innermost last (``current.commitment``
        names the one that selects the primitive)."""
        for rel in self.levels:
            rel.publish(bb, now)
