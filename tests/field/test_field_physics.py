"""The pymunk field: drive limits, non-holonomic motion, rolling ball, kicker, springs."""

from __future__ import annotations

import math

import pytest

from runtime.field.config import CaptureConfig, FieldGeometry, KickerConfig, PhysicsConfig
from runtime.field.physics import Physics


def _phys(robots=(("r", (0.0, 0.0, 0.0)),), ball=(3.0, 2.0), vel=(0.0, 0.0), **cfg):
    return Physics(FieldGeometry(), PhysicsConfig(**cfg), list(robots), ball, vel)


def _steps(p, seconds):
    for _ in range(round(seconds * p.config.rate)):
        p.step()


def test_ball_rolls_with_constant_deceleration():
    p = _phys(ball=(-3.0, 0.0), vel=(1.2, 0.0))
    _steps(p, 4.0)
    travelled = p.ball.position.x + 3.0
    assert travelled == pytest.approx(1.2**2 / (2 * p.config.ball.rolling_decel), rel=0.03)
    assert abs(p.ball.velocity) < 1e-6


def test_robot_respects_speed_and_acceleration_limits():
    p = _phys()
    p.command("r", 5.0, 0.0)  # clipped to max_speed
    _steps(p, 0.2)
    v02 = p.robots["r"].body.velocity.x
    assert v02 == pytest.approx(0.2 * p.config.robot.max_accel, rel=0.1)
    _steps(p, 2.0)
    assert p.robots["r"].body.velocity.x == pytest.approx(p.config.robot.max_speed, rel=0.02)


def test_robot_never_slides_sideways_while_turning():
    p = _phys()
    p.command("r", 0.6, 1.0)
    worst = 0.0
    for k in range(300):
        p.step()
        if k < 60:  # while accelerating the capped pivot force may slip a little
            continue
        b = p.robots["r"].body
        lateral = -math.sin(b.angle) * b.velocity.x + math.cos(b.angle) * b.velocity.y
        worst = max(worst, abs(lateral))
    assert worst < 0.005
    assert abs(p.robots["r"].body.angular_velocity - 1.0) < 0.05


def test_slow_ball_is_captured_fast_ball_bumps_off_the_springs():
    slow = _phys(ball=(0.6, 0.0), vel=(-0.5, 0.0))
    _steps(slow, 3.0)
    assert slow.holder == "r"
    assert [e.kind for e in slow.events] == ["captured"]
    fast = _phys(ball=(1.0, 0.0), vel=(-1.5, 0.0))
    _steps(fast, 1.0)
    assert fast.holder is None
    assert fast.events[0].kind == "bumped" and fast.events[0].data["front"]
    assert fast.ball.velocity.x > 0.3  # bounced back


def test_capture_threshold_is_the_parameter_that_decides():
    p = _phys(ball=(1.0, 0.0), vel=(-1.5, 0.0), capture=CaptureConfig(speed_threshold=5.0))
    _steps(p, 1.0)
    assert p.holder == "r"


def test_ball_from_behind_is_not_captured():
    p = _phys(ball=(-1.0, 0.0), vel=(0.3, 0.0))
    _steps(p, 4.0)
    assert p.holder is None


def test_kicker_gives_one_speed_unless_controlled():
    for asked in (0.8, 3.5):
        p = _phys()
        p.hold("r")
        assert p.kick("r", speed=asked)
        assert abs(p.ball.velocity) == pytest.approx(p.config.kicker.speed, rel=1e-6)
        assert p.holder is None and p.events[-1].kind == "kicked"
    p = _phys(kicker=KickerConfig(controlled=True))
    p.hold("r")
    p.kick("r", speed=1.3)
    assert abs(p.ball.velocity) == pytest.approx(1.3, rel=1e-6)


def test_cannot_kick_a_ball_out_of_reach():
    p = _phys(ball=(2.0, 0.0))
    assert not p.kick("r")
    assert not p.events


def test_turning_on_the_spot_with_the_ball_loses_it():
    """§7.2: the robot cannot just rotate in place with the ball."""
    p = _phys()
    p.hold("r")
    p.command("r", 0.0, 3.0)
    _steps(p, 2.0)
    assert p.holder is None
    assert "lost" in [e.kind for e in p.events]


def test_dribbling_forward_while_turning_gently_keeps_the_ball():
    p = _phys()
    p.hold("r")
    p.command("r", 0.25, 0.8)
    _steps(p, 3.0)
    assert p.holder == "r"


def test_ball_leaving_the_field_is_an_event_and_a_goal_is_told_apart():
    p = _phys(ball=(3.5, 1.8), vel=(0.0, 2.0))
    _steps(p, 1.0)
    assert [e.kind for e in p.events][:1] == ["out"]
    g = _phys(ball=(3.5, 0.0), vel=(2.5, 0.0))
    _steps(g, 1.0)
    assert [e.kind for e in g.events][:1] == ["goal"]
