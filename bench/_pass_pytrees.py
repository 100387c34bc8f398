"""Baseline for ``bench/tick.py``: the simple pass's relational layer as a ``py_trees``
behaviour tree, ticked once per decision tick (see ``_pass_hand``)."""

from __future__ import annotations

import py_trees
from _pass_hand import _EPS, AHEAD, BEHIND, END, Base

from runtime.commitment import SyncMsg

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


class PyTreesPass(Base):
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
