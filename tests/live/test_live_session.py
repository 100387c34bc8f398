"""The live view's session without a browser: breakpoints, step, play and pacing, with
hand-made tick records fed by a thread as a run would."""

from __future__ import annotations

import threading
import time
from types import SimpleNamespace

from relbeh_cli.live.session import LiveSession


def _robot(rid, state="s1", events=(), lost=0):
    return SimpleNamespace(
        id=rid, commitment="c", state=state, primitive="p", sent=1, lost=lost, delivered=0,
        events=tuple(events),
    )  # fmt: skip


def _frame(rec, world):
    return {"t": rec.t, "ball": [0.0, 0.0], "holder": None,
            "robots": [[r.id, 0.0, 0.0, 0.0, r.commitment, None, r.state, r.primitive, "running"]
                       for r in rec.robots]}  # fmt: skip


def _ticks():
    """Ten ticks: a conflict at tick 3, a state change of r2 at tick 6, a loss at 8."""
    for k in range(10):
        yield SimpleNamespace(
            t=round(0.1 * k, 3),
            robots=[
                _robot("r1", events=("conflict:x.1,x.2",) if k == 3 else ()),
                _robot("r2", state="s2" if k >= 6 else "s1", lost=1 if k == 8 else 0),
            ],
        )


def _run(session):
    def go():
        for rec in _ticks():
            session.observe(rec, None, None)
        session.finish("over")

    thread = threading.Thread(target=go, daemon=True)
    thread.start()
    return thread


def _wait(session, what, timeout=30.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        with session.cond:
            if what(session):
                return session.status()
        time.sleep(0.01)
    raise AssertionError(session.status())


META = {"robots": ["r1", "r2"], "title": "t"}


def test_breakpoints_step_and_play():
    s = LiveSession(META, _frame, paused=True, speed=0.0, breakpoints=("conflict", "state"))
    thread = _run(s)
    st = _wait(s, lambda x: x.ticks == 1)
    assert st["paused"] and st["t"] == 0.0
    assert s.control("step") is None
    st = _wait(s, lambda x: x.ticks == 2 and x.paused)
    assert st["reason"] == "stepped"
    assert s.control("play") is None
    st = _wait(s, lambda x: x.paused and x.ticks == 4)
    assert st["reason"] == "break: rule conflict: r1 x.1,x.2" and st["t"] == 0.3
    s.control("play")
    st = _wait(s, lambda x: x.paused and x.ticks == 7)
    assert st["reason"] == "break: state change: r2 c.s1 -> c.s2"
    assert s.control("breakpoints", ["lost"]) is None
    s.control("play")
    st = _wait(s, lambda x: x.paused and x.ticks == 9)
    assert st["reason"] == "break: lost message: r2 lost 1"
    s.control("play")
    st = _wait(s, lambda x: x.ended)
    thread.join(10)
    assert st["ticks"] == 10 and st["summary"] == "over"
    # what a late reader gets: every change, the log, the radio totals, a frame
    update, _cursor = s.updates_since((-1, 0, 0, 0), 1.0)
    kinds = [e["kind"] for e in update["log"]]
    assert kinds == ["conflict", "state", "lost"]
    assert update["radio"] == [[10, 0, 0], [10, 1, 0]]
    assert [c[0] for c in update["changes"]] == [0, 1, 1]
    assert update["frame"]["t"] == 0.9


def test_bad_controls_change_nothing():
    s = LiveSession(META, _frame, paused=False, speed=1.0)
    assert s.control("step") == "step needs a paused run"
    assert s.control("speed", 3) is not None and s.speed == 1.0
    assert s.control("speed", True) is not None
    assert s.control("breakpoints", "lost") is not None and s.breakpoints == set()
    assert s.control("explode") == "unknown action 'explode'"


def test_speed_keeps_to_simulated_time():
    """At x10, ten ticks of 0.1 s take at least 0.09 s of wall time (the first tick
    sets the clock); as fast as possible they take much less."""
    s = LiveSession(META, _frame, paused=False, speed=10.0)
    t0 = time.monotonic()
    _run(s).join(30)
    assert time.monotonic() - t0 >= 0.085
    fast = LiveSession(META, _frame, paused=False, speed=0.0)
    t0 = time.monotonic()
    _run(fast).join(30)
    assert fast.ended
