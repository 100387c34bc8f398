"""Baselines for ``bench/tick.py``: the simple pass's relational layer by hand (if/elif).

:class:`Base` holds the state and message handling shared by the three baselines
(this one, ``_pass_transitions`` and ``_pass_pytrees``). Each implements exactly the
protocol of ``docs/protocol.md`` for ``behaviours/pass.rb`` (two roles, no tiebreak)
with the inputs and outputs of :class:`runtime.commitment.Relational`:
``receive(msg, now)``, ``decide(now) -> SyncMsg | None``, ``state``/``role``/
``instance`` and the same event strings. The bench checks that all four take the same
states tick by tick before timing them.
"""

from __future__ import annotations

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


class Base:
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


class HandPass(Base):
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
