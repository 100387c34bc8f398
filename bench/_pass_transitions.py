"""Baseline for ``bench/tick.py``: the simple pass's relational layer in ``transitions``
(states and guarded transitions, one trigger per protocol step; see ``_pass_hand``)."""

from __future__ import annotations

from _pass_hand import _EPS, AHEAD, BEHIND, END, Base
from transitions import Machine

from runtime.commitment import SyncMsg

_LOOP = ("accept", "preparing", "intercept", "done", "failed")


class TransitionsPass(Base):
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
