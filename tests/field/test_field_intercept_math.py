"""Eq. 7.5 and its degenerate cases (§7.3.2)."""

from __future__ import annotations

import math

import pytest

from runtime.field.primitives import interception_point, interception_time


def _meets(ball, vel, robot, speed, t):
    bx, by = ball[0] + vel[0] * t, ball[1] + vel[1] * t
    return math.hypot(bx - robot[0], by - robot[1]) == pytest.approx(speed * t, abs=1e-9)


@pytest.mark.parametrize(
    "ball,vel,robot",
    [
        ((-1.0, -1.5), (1.053, 0.575), (1.0, 0.0)),
        ((2.0, 0.0), (-1.2, 0.0), (0.0, 0.0)),
        ((0.0, 2.0), (0.3, -0.2), (0.0, 0.0)),
    ],
)
def test_root_satisfies_the_meeting_equation_and_is_the_smallest_positive(ball, vel, robot):
    t = interception_time(ball, vel, robot, 0.5)
    assert t is not None and t > 0
    assert _meets(ball, vel, robot, 0.5, t)
    # no earlier positive time meets (scan)
    assert all(not _meets(ball, vel, robot, 0.5, s) for s in [t * k / 50 for k in range(1, 49)])


def test_still_ball_is_its_own_interception_point():
    point, kind = interception_point((1.0, 2.0), (0.0, 0.0), (0.0, 0.0), 0.5, 0.5, still=0.05)
    assert kind == "still" and point == (1.0, 2.0)
    assert interception_time((3.0, 4.0), (0.0, 0.0), (0.0, 0.0), 0.5) == pytest.approx(10.0)


def test_equal_speeds_leave_a_linear_equation():
    # |v_b| = v'_r = 0.5, ball coming straight at the robot: they meet halfway
    t = interception_time((2.0, 0.0), (-0.5, 0.0), (0.0, 0.0), 0.5)
    assert t == pytest.approx(2.0)
    # going away at the robot's own speed: never
    assert interception_time((2.0, 0.0), (0.5, 0.0), (0.0, 0.0), 0.5) is None


def test_too_fast_ball_has_no_root_and_the_robot_chases_ahead():
    ball, vel = (1.0, 0.0), (2.0, 0.0)  # running away at 2 m/s from a 0.5 m/s robot
    assert interception_time(ball, vel, (0.0, 0.0), 0.5) is None
    point, kind = interception_point(ball, vel, (0.0, 0.0), 0.5, horizon=0.5)
    assert kind == "chase"
    assert point == pytest.approx((2.0, 0.0))


def test_fast_ball_crossing_far_away_has_no_real_root():
    assert interception_time((-3.0, 3.0), (3.0, 0.0), (0.0, 0.0), 0.5) is None
