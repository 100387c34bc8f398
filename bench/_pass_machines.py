"""Baselines for ``bench/tick.py``: the simple pass's relational layer written by hand
(if/elif), in ``transitions`` and in ``py_trees``.

Each implements exactly the protocol of ``docs/protocol.md`` for ``behaviours/pass.rb``
(two roles, no tiebreak) with the same inputs and outputs as
:class:`runtime.commitment.Relational`: ``receive(msg, now)``, ``decide(now) -> SyncMsg
| None``, the attributes ``state``/``role``/``instance``, and the same event strings. The
bench checks that all four produce the same states tick by tick before timing them.
"""

from __future__ import annotations

import py_trees
from transitions import Machine

from runtime.commitment import SyncMsg

_EPS = 1e-9
END = frozenset({"done", "failed"})
# the pass DAG by hand: request -> accept -> preparing -> intercept -> done; loop -> failed
AHEAD = {
    "request": frozenset({"accept", "preparing", "intercept", "done", "failed"}),
    "accept": frozenset({"preparing", "intercept", "done", "failed"}),
    "preparing": frozenset({"intercept", "done", "failed"}),
    "intercept": frozenset({"done", "failed"}),
    "done": frozenset(),
    "failed": frozenset(),
}
BEHIND = {s: frozenset(x for x in AHEAD if s in AHEAD[x]) for s in AHEAD}
ROLES = ("kicker", "receiver")


class _Base:
    """State and message handling shared by the three baselines (same as Relational)."""

    def __init__(self, robot: str, bb, params, player_role: str) -> None:
        self.robot = robot
        self.data = bb._data
        self.player_role = player_role
        self.repeat_s = params.contact_repeat
        self.timeout = params.contact_timeout
        self.repeat_max = params.repeat_max
        self.req_timeout = params.request_timeout
        self.min_diff = params.setup_min_time_diff
        self.instance = None
        self.role = None
        self.state = None
        self.partner = None
        self.pstate = None
        self.heard = 0.0
        self.requesting = False
        self.started = 0.0
        self.last_sent = -1e18
        self.last_end = -1e18
        self.repeat = 0
        self.pending = None
        self.last_seq: dict[str, int] = {}
        self.counter = 0
        self.seq = 0
        self.primitive = None
        self.status = "invalid"
        self.events: list[str] = []
        self.ended: list[tuple] = []

    def _flag(self, key: str) -> bool:
        e = self.data.get(key)
        return e is not None and bool(e[0])

    def receive(self, m: SyncMsg, now: float) -> None:
        if m.seq <= self.last_seq.get(m.sender, -1):
            return
        self.last_seq[m.sender] = m.seq
        if self.instance is not None and m.instance == self.instance:
            if m.sender_role == self.role:
                return
            if self.requesting:
                if self.partner is None:
                    self.partner = m.sender
                    self.events.append(f"partner:{m.sender_role}={m.sender}")
                if self.partner != m.sender:
                    return
                self.pstate, self.heard = m.state, m.stamp
                self.requesting = False
                self.events.append("commit")
                return
            if self.partner is not None and self.partner != m.sender:
                return
            if m.sender_role == "kicker":
                mine = m.roles[1]
                if mine is not None and mine != self.robot:
                    self._quit("superseded", "none", m.stamp)
                    return
            self.partner = m.sender
            self.pstate = m.state
            self.heard = max(self.heard, m.stamp)
            if m.state in BEHIND[self.state]:
                self.repeat = 0
            return
        if m.state == "request" and (m.to is None or m.to == self.robot):
            self.pending = m
        elif (
            self.pending is not None
            and self.pending.instance == m.instance
            and self.pending.sender == m.sender
        ):
            self.pending = None

    # -------------------------------------------------------------- shared actions

    def _enter(self, state: str, now: float) -> None:
        self.state = state
        self.entered = now
        self.repeat = 0

    def _send(self, now: float) -> SyncMsg:
        self.seq += 1
        self.last_sent = now
        roles = (self.robot, self.partner) if self.role == "kicker" else (self.partner, self.robot)
        return SyncMsg(
            "pass", self.instance, self.robot, self.role, self.state, roles, None, self.seq, now
        )

    def _quit(self, reason: str, outcome: str, now: float) -> None:
        self.ended.append((self.instance, self.robot, outcome, reason, now))
        self.events.append(f"end:{reason}:{outcome}")
        self.instance = self.role = self.state = self.partner = self.pstate = None
        self.requesting = False
        self.last_end = now
        self.repeat = 0

    def _can_accept(self, now: float) -> bool:
        p = self.pending
        return (
            p is not None
            and p.roles[1] is None
            and self.player_role == "attacker"
            and not self._flag("self.on_own_half")
        )

    def _can_request(self) -> bool:
        return (
            self.player_role == "defender"
            and self._flag("ball.controlled")
            and self._flag("self.on_own_half")
        )

    def _do_accept(self, now: float) -> SyncMsg:
        p = self.pending
        self.pending = None
        self.instance, self.role, self.partner = p.instance, "receiver", p.sender
        self.pstate, self.heard, self.requesting = "request", p.stamp, False
        self._enter("accept", now)
        self.events.append("accept")
        return self._send(now)

    def _do_request(self, now: float) -> SyncMsg:
        self.counter += 1
        self.instance, self.role, self.partner = f"{self.robot}#{self.counter}", "kicker", None
        self.pstate, self.requesting, self.started = None, True, now
        self._enter("request", now)
        self.events.append("request")
        return self._send(now)

    def _rule_intercept(self) -> bool:
        return (
            self.role == "kicker" and self.primitive == "aimAndPass" and self._flag("ball.kicked")
        )

    def _rule_done(self) -> bool:
        return (
            self.role == "receiver" and self.status == "success" and self.primitive == "intercept"
        )


class HandPass(_Base):
    """The pass machine as a hand-written if/elif."""

    def decide(self, now: float) -> SyncMsg | None:
        if self.instance is None:
            if self.pending is not None and now - self.pending.stamp > self.req_timeout + _EPS:
                self.pending = None
            if now - self.last_end < self.min_diff - _EPS:
                return None
            if self._can_accept(now):
                return self._do_accept(now)
            if self._can_request():
                return self._do_request(now)
            return None
        if self.requesting:
            if now - self.started >= self.req_timeout - _EPS:
                self._quit("request_expired", "none", now)
                return None
            if now - self.last_sent >= self.repeat_s - _EPS:
                self.events.append("keepalive")
                return self._send(now)
            return None
        st, ps = self.state, self.pstate
        if st in END and ps in END:
            self._quit("both_ended", st, now)
            return None
        if now - self.heard > self.timeout + _EPS:
            if st in END:
                self._quit("lost_contact", st, now)
                return None
            self._enter("failed", now)
            m = self._send(now)
            self._quit("lost_contact", "failed", now)
            return m
        send = False
        if ps in AHEAD[st]:
            self._enter(ps, now)
            self.events.append(f"follow:{ps}")
            st, send = ps, True
        elif self.repeat < self.repeat_max and ps in BEHIND[st]:
            self.repeat += 1
            self.events.append("resend")
            send = True
        if st == "accept":
            if self.role == "kicker" and ps == "accept":
                self._enter("preparing", now)
                self.events.append("switch:pass.preparing.1")
                send = True
        elif st == "preparing":
            a, b = self._rule_intercept(), self.status == "failure"
            if a and b:
                self.events.append("conflict:pass.intercept.1,pass.failed.1")
            elif a:
                self._enter("intercept", now)
                self.events.append("switch:pass.intercept.1")
                send = True
            elif b:
                self._enter("failed", now)
                self.events.append("switch:pass.failed.1")
                send = True
        elif st == "intercept":
            a, b = self._rule_done(), self.status == "failure"
            if a and b:
                self.events.append("conflict:pass.done.1,pass.failed.1")
            elif a:
                self._enter("done", now)
                self.events.append("switch:pass.done.1")
                send = True
            elif b:
                self._enter("failed", now)
                self.events.append("switch:pass.failed.1")
                send = True
        if not send and now - self.last_sent >= self.repeat_s - _EPS:
            self.events.append("keepalive")
            send = True
        return self._send(now) if send else None


# ------------------------------------------------------------------ transitions

_LOOP = ("accept", "preparing", "intercept", "done", "failed")


class TransitionsPass(_Base):
    """The same machine in ``transitions``: states and guarded transitions per step."""

    def __init__(self, robot, bb, params, player_role) -> None:
        super().__init__(robot, bb, params, player_role)
        self._now = 0.0
        self._out = None
        self._sent = False
        tr = [
            {
                "trigger": "setup",
                "source": "idle",
                "dest": "accept",
                "conditions": "c_accept",
                "after": "a_accept",
            },
            {
                "trigger": "setup",
                "source": "idle",
                "dest": "request",
                "conditions": "c_request",
                "after": "a_request",
            },
            {
                "trigger": "wait",
                "source": "request",
                "dest": "idle",
                "conditions": "c_expired",
                "after": "a_expired",
            },
            {"trigger": "heard_accept", "source": "request", "dest": "request_ok"},
            {
                "trigger": "end",
                "source": ["done", "failed"],
                "dest": "idle",
                "conditions": "c_both",
                "after": "a_both",
            },
            {
                "trigger": "lost",
                "source": ["done", "failed"],
                "dest": "idle",
                "conditions": "c_lost",
                "after": "a_lost_end",
            },
            {
                "trigger": "lost",
                "source": ["request_ok", "accept", "preparing", "intercept"],
                "dest": "idle",
                "conditions": "c_lost",
                "after": "a_lost",
            },
        ]
        for src, ahead in AHEAD.items():
            s = "request_ok" if src == "request" else src
            for dst in sorted(ahead):
                tr.append(
                    {
                        "trigger": "follow",
                        "source": s,
                        "dest": dst,
                        "conditions": f"p_{dst}",
                        "after": "a_follow",
                    }
                )
        tr += [
            {
                "trigger": "switch",
                "source": "accept",
                "dest": "preparing",
                "conditions": ["is_kicker", "p_accept"],
                "after": "a_sw_prep",
            },
            {
                "trigger": "switch",
                "source": "preparing",
                "dest": "intercept",
                "conditions": "_rule_intercept",
                "unless": "prim_failed",
                "after": "a_sw_int",
            },
            {
                "trigger": "switch",
                "source": "preparing",
                "dest": "failed",
                "conditions": "prim_failed",
                "unless": "_rule_intercept",
                "after": "a_sw_fail",
            },
            {
                "trigger": "switch",
                "source": "intercept",
                "dest": "done",
                "conditions": "_rule_done",
                "unless": "prim_failed",
                "after": "a_sw_done",
            },
            {
                "trigger": "switch",
                "source": "intercept",
                "dest": "failed",
                "conditions": "prim_failed",
                "unless": "_rule_done",
                "after": "a_sw_fail",
            },
        ]
        self.machine = Machine(
            model=self,
            states=["idle", "request", "request_ok", *_LOOP],
            transitions=tr,
            initial="idle",
            auto_transitions=False,
            ignore_invalid_triggers=True,
            model_attribute="fsm",
        )

    # the machine's state is `fsm`; `state` mirrors it for the driver
    def on_enter(self) -> None:
        st = self.fsm
        self.state = None if st == "idle" else ("request" if st == "request_ok" else st)

    # conditions
    def c_accept(self):
        return self._can_accept(self._now)

    def c_request(self):
        return self._can_request()

    def c_expired(self):
        return self._now - self.started >= self.req_timeout - _EPS

    def c_both(self):
        return self.pstate in END

    def c_lost(self):
        return self._now - self.heard > self.timeout + _EPS

    def is_kicker(self):
        return self.role == "kicker"

    def prim_failed(self):
        return self.status == "failure"

    def p_accept(self):
        return self.pstate == "accept"

    def p_preparing(self):
        return self.pstate == "preparing"

    def p_intercept(self):
        return self.pstate == "intercept"

    def p_done(self):
        return self.pstate == "done"

    def p_failed(self):
        return self.pstate == "failed"

    # actions
    def a_accept(self):
        self._out = self._do_accept(self._now)

    def a_request(self):
        self._out = self._do_request(self._now)

    def a_expired(self):
        self._quit("request_expired", "none", self._now)

    def a_both(self):
        self._quit("both_ended", self.state, self._now)

    def a_lost_end(self):
        self._quit("lost_contact", self.state, self._now)

    def a_lost(self):
        self._enter("failed", self._now)
        self._out = self._send(self._now)
        self._quit("lost_contact", "failed", self._now)

    def a_follow(self):
        self._enter(self.fsm, self._now)
        self.events.append(f"follow:{self.fsm}")
        self._sent = True

    def _switched(self, rid):
        self._enter(self.fsm, self._now)
        self.events.append(f"switch:{rid}")
        self._sent = True

    def a_sw_prep(self):
        self._switched("pass.preparing.1")

    def a_sw_int(self):
        self._switched("pass.intercept.1")

    def a_sw_done(self):
        self._switched("pass.done.1")

    def a_sw_fail(self):
        self._switched("pass.failed.1")

    def receive(self, m, now):
        was = self.requesting
        super().receive(m, now)
        if was and not self.requesting and self.instance is not None:
            self.heard_accept()
        elif self.instance is None and self.fsm != "idle":
            self.fsm = "idle"  # superseded while committed

    def decide(self, now: float) -> SyncMsg | None:
        self._now, self._out, self._sent = now, None, False
        fsm = self.fsm
        if fsm == "idle":
            if self.pending is not None and now - self.pending.stamp > self.req_timeout + _EPS:
                self.pending = None
            if now - self.last_end >= self.min_diff - _EPS:
                self.setup()
            self.on_enter()
            return self._out
        if fsm == "request":
            if not self.wait() and now - self.last_sent >= self.repeat_s - _EPS:
                self.events.append("keepalive")
                self._out = self._send(now)
            self.on_enter()
            return self._out
        if self.end() or self.lost():
            self.on_enter()
            return self._out
        if (
            not self.follow()
            and self.repeat < self.repeat_max
            and self.pstate in BEHIND[self.state]
        ):
            self.repeat += 1
            self.events.append("resend")
            self._sent = True
        st = self.fsm
        if (st == "preparing" and self._rule_intercept() and self.prim_failed()) or (
            st == "intercept" and self._rule_done() and self.prim_failed()
        ):
            nxt = "intercept" if st == "preparing" else "done"
            self.events.append(f"conflict:pass.{nxt}.1,pass.failed.1")
        self.switch()
        self.on_enter()
        if not self._sent and now - self.last_sent >= self.repeat_s - _EPS:
            self.events.append("keepalive")
            self._sent = True
        return self._send(now) if self._sent else None


# ------------------------------------------------------------------ py_trees

S, F = py_trees.common.Status.SUCCESS, py_trees.common.Status.FAILURE


class _Leaf(py_trees.behaviour.Behaviour):
    def __init__(self, name, fn):
        super().__init__(name)
        self.fn = fn

    def update(self):
        return S if self.fn() else F


def _seq(name, *children):
    s = py_trees.composites.Sequence(name, memory=False)
    s.add_children(list(children))
    return s


def _sel(name, *children):
    s = py_trees.composites.Selector(name, memory=False)
    s.add_children(list(children))
    return s


class PyTreesPass(_Base):
    """The same machine as a ``py_trees`` behaviour tree, ticked once per decision tick."""

    def __init__(self, robot, bb, params, player_role) -> None:
        super().__init__(robot, bb, params, player_role)
        self._now, self._out, self._sent = 0.0, None, False
        L = _Leaf
        ok = lambda: True  # noqa: E731
        now = lambda: self._now  # noqa: E731

        def act(fn):
            def run():
                fn()
                return True

            return run

        def set_out(fn):
            def run():
                self._out = fn(now())
                return True

            return run

        def enter(state, rid):
            def run():
                self._enter(state, now())
                self.events.append(f"switch:{rid}")
                self._sent = True
                return True

            return run

        def follow():
            self._enter(self.pstate, now())
            self.events.append(f"follow:{self.state}")
            self._sent = True
            return True

        def resend():
            self.repeat += 1
            self.events.append("resend")
            self._sent = True
            return True

        def lost_loop():
            self._enter("failed", now())
            self._out = self._send(now())
            self._quit("lost_contact", "failed", now())
            return True

        def conflict(nxt):
            def run():
                self.events.append(f"conflict:pass.{nxt}.1,pass.failed.1")
                return True

            return run

        def keepalive():
            self.events.append("keepalive")
            self._sent = True
            return True

        def drop_stale():
            if self.pending is not None and now() - self.pending.stamp > self.req_timeout + _EPS:
                self.pending = None
            return True

        in_state = lambda s: lambda: self.state == s  # noqa: E731
        failed = lambda: self.status == "failure"  # noqa: E731
        idle = _seq(
            "idle",
            L("not committed", lambda: self.instance is None),
            L("drop stale", drop_stale),
            _sel(
                "setup",
                L("too soon", lambda: now() - self.last_end < self.min_diff - _EPS),
                _seq(
                    "accept",
                    L("can accept", lambda: self._can_accept(now())),
                    L("do accept", set_out(self._do_accept)),
                ),
                _seq(
                    "request",
                    L("can request", self._can_request),
                    L("do request", set_out(self._do_request)),
                ),
                L("nothing", ok),
            ),
        )
        waiting = _seq(
            "requesting",
            L("requesting", lambda: self.requesting),
            _sel(
                "wait",
                _seq(
                    "expired",
                    L("expired?", lambda: now() - self.started >= self.req_timeout - _EPS),
                    L("expire", act(lambda: self._quit("request_expired", "none", now()))),
                ),
                _seq(
                    "repeat",
                    L("due?", lambda: now() - self.last_sent >= self.repeat_s - _EPS),
                    L(
                        "keepalive",
                        lambda: (self.events.append("keepalive"), set_out(self._send)())[1],
                    ),
                ),
                L("nothing", ok),
            ),
        )
        committed = _seq(
            "committed",
            L("committed", ok),
            _sel(
                "steps",
                _seq(
                    "end",
                    L("both ended?", lambda: self.state in END and self.pstate in END),
                    L("quit", act(lambda: self._quit("both_ended", self.state, now()))),
                ),
                _seq(
                    "lost",
                    L("lost?", lambda: now() - self.heard > self.timeout + _EPS),
                    _sel(
                        "where",
                        _seq(
                            "in end",
                            L("end state", lambda: self.state in END),
                            L("quit", act(lambda: self._quit("lost_contact", self.state, now()))),
                        ),
                        L("fail", lost_loop),
                    ),
                ),
                _seq(
                    "run",
                    _sel(
                        "sync",
                        _seq(
                            "follow",
                            L("ahead?", lambda: self.pstate in AHEAD[self.state]),
                            L("follow", follow),
                        ),
                        _seq(
                            "resend",
                            L("can?", lambda: self.repeat < self.repeat_max),
                            L("behind?", lambda: self.pstate in BEHIND[self.state]),
                            L("resend", resend),
                        ),
                        L("in step", ok),
                    ),
                    _sel(
                        "switch",
                        _seq(
                            "c1",
                            in_state_leaf := L("preparing?", in_state("preparing")),
                            L("r1", self._rule_intercept),
                            L("f1", failed),
                            L("conflict", conflict("intercept")),
                        ),
                        _seq(
                            "c2",
                            L("intercept?", in_state("intercept")),
                            L("r2", self._rule_done),
                            L("f2", failed),
                            L("conflict", conflict("done")),
                        ),
                        _seq(
                            "preparing",
                            L("accept?", in_state("accept")),
                            L("kicker?", lambda: self.role == "kicker"),
                            L("receiver accept?", lambda: self.pstate == "accept"),
                            L("go", enter("preparing", "pass.preparing.1")),
                        ),
                        _seq(
                            "intercept",
                            L("preparing?", in_state("preparing")),
                            L("rule", self._rule_intercept),
                            L("go", enter("intercept", "pass.intercept.1")),
                        ),
                        _seq(
                            "done",
                            L("intercept?", in_state("intercept")),
                            L("rule", self._rule_done),
                            L("go", enter("done", "pass.done.1")),
                        ),
                        _seq(
                            "failed",
                            L("loop?", lambda: self.state in ("preparing", "intercept")),
                            L("failed?", failed),
                            L("go", enter("failed", "pass.failed.1")),
                        ),
                        L("stay", ok),
                    ),
                    _sel(
                        "keepalive",
                        _seq(
                            "due",
                            L("not sent", lambda: not self._sent),
                            L("due?", lambda: now() - self.last_sent >= self.repeat_s - _EPS),
                            L("send", keepalive),
                        ),
                        L("no", ok),
                    ),
                    L(
                        "emit",
                        lambda: (
                            setattr(self, "_out", self._send(now()) if self._sent else None),
                            True,
                        )[1],
                    ),
                ),
            ),
        )
        del in_state_leaf
        self.tree = _sel("relational", idle, waiting, committed)

    def decide(self, now: float) -> SyncMsg | None:
        self._now, self._out, self._sent = now, None, False
        self.tree.tick_once()
        return self._out
