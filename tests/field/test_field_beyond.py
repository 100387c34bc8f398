"""Software beyond the thesis on the thesis' hardware (issue 16): softPass, receive,
pass_target_direct. Noise off unless said, a tick cap on every run."""

from __future__ import annotations

import math

import numpy as np
import pytest
from field_drive import run_primitives

from relbeh_dsl.ir import PointLiteral, PrimitiveCall
from runtime.field.config import ControlConfig, NoiseConfig, PassSoftware
from runtime.field.fieldworld import BallSetup, FieldWorld, RobotSetup
from runtime.field.pass_planning import pass_target_direct
from runtime.field.primitives import fit_track, reverse_speed
from runtime.world import Status

QUIET = NoiseConfig(enabled=False)


def _world(robots, ball, **kw):
    kw.setdefault("noise", QUIET)
    return FieldWorld(
        [RobotSetup(rid, "blue", "attacker", pose) for rid, pose in robots], ball, **kw
    )


def _call(name, *args):
    return PrimitiveCall(name=name, args=tuple(PointLiteral(x=a[0], y=a[1]) for a in args))


def test_reverse_speed_makes_the_fixed_kick_arrive_slowly():
    u = reverse_speed(3.0, kick=2.2, decel=0.3, arrival=0.35, limit=0.85)
    assert (2.2 - u) ** 2 == pytest.approx(0.35**2 + 2 * 0.3 * 3.0)
    assert reverse_speed(30.0, 2.2, 0.3, 0.35, 0.85) == 0.0  # far: kick standing
    assert reverse_speed(0.1, 2.2, 0.3, 0.35, 0.85) == 0.85  # near: as slow as it can


def test_soft_pass_kicks_the_fixed_2_2_m_s_kick_from_a_reversing_base():
    """The kicker keeps its one speed; the ball leaves slower and arrives near 0.35 m/s."""
    w = _world([("k", (0.0, 0.0, math.pi))], BallSetup(held_by="k"))
    status, _ = run_primitives(w, {"k": _call("softPass", (-3.3, 0.0))}, until=6.0, stop_on_end="k")
    assert status["k"] is Status.SUCCESS
    kick = next(e for e in w.events if e.kind == "kicked")
    assert kick.data["speed"] == pytest.approx(2.2)  # the kicker's own, fixed speed
    assert kick.data["reverse_speed"] > 0.5
    for _ in range(100):  # roll to the target
        if w.physics.ball.position.x <= -3.0:
            break
        w.advance(0.1)
    assert abs(w.physics.ball.velocity) == pytest.approx(0.35, abs=0.15)


def test_fit_track_recovers_a_decelerating_ball_from_noisy_frames():
    rng = np.random.default_rng(4)
    ts = np.arange(0.0, 0.6, 0.1)
    speed = 1.0 - 0.3 * ts  # rolling at 1 m/s, slowing 0.3 m/s²
    x = 1.0 * ts - 0.15 * ts**2
    frames = [
        (t, xi + 0.01 * rng.standard_normal(), 0.01 * rng.standard_normal())
        for t, xi in zip(ts, x, strict=True)
    ]
    pos, vel = fit_track(frames, decel=0.3)
    assert vel[0] == pytest.approx(speed[-1], abs=0.08)
    assert pos[0] == pytest.approx(x[-1], abs=0.03)
    assert fit_track(frames[:2], 0.3) is None


@pytest.mark.parametrize("name", ["intercept", "receive"])
def test_receive_holds_a_ball_rolling_at_it_too_fast_for_the_springs(name):
    """A 1.0 m/s ball rolling straight at the robot: the springs hold below 0.55 m/s.
    intercept drives at it and bumps it; receive backs off, takes it, holds it."""
    w = _world([("r", (1.0, 0.0, math.pi))], BallSetup((-1.5, 0.0), (1.1, 0.0)))
    status, _ = run_primitives(w, {"r": _call(name)}, until=8.0, stop_on_end="r")
    bumps = [e for e in w.events if e.kind == "bumped"]
    if name == "intercept":
        assert bumps
        return
    assert status["r"] is Status.SUCCESS and not bumps
    capture = next(e for e in w.events if e.kind == "captured")
    assert w.physics.holder == "r"
    assert w.now - capture.t >= 1.0 - 1e-6  # it held the ball a second before success


def test_receive_without_active_reception_is_the_thesis_intercept():
    off = ControlConfig(software=PassSoftware(active_reception=False, settle_ball=False))
    w = _world([("r", (1.0, 0.0, math.pi))], BallSetup((-1.5, 0.0), (1.1, 0.0)), control=off)
    run_primitives(w, {"r": _call("receive")}, until=8.0, stop_on_end="r")
    ref = _world([("r", (1.0, 0.0, math.pi))], BallSetup((-1.5, 0.0), (1.1, 0.0)))
    run_primitives(ref, {"r": _call("intercept")}, until=8.0, stop_on_end="r")
    assert [e.to_json() for e in w.events] == [e.to_json() for e in ref.events]


def test_pass_target_direct_aims_at_the_receiver_or_falls_back_to_fig_7_4():
    assert pass_target_direct((-1.5, 0.6), (2.0, -0.8), (4.5, 0.0)) == (2.0, -0.8)
    thesis = pass_target_direct((-1.5, 0.6), (2.0, -0.8), (4.5, 0.0), direct=False)
    assert thesis[0] == 2.0 and thesis[1] == pytest.approx(-0.3)
