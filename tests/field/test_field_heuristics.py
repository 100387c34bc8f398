"""The pass heuristics of §7.4."""

from __future__ import annotations

import pytest

from runtime.field.heuristics import closest_to_ball, pass_partner, pass_target, receive_position

GOAL = (4.5, 0.0)


def test_pass_target_moves_the_receiver_half_a_metre_towards_the_kicker_goal_line():
    # kicker on the x axis: the line is y = 0; receiver left of it moves down by 0.5 m
    assert pass_target((-2.0, 0.0), (2.0, 1.5), GOAL) == pytest.approx((2.0, 1.0))
    assert pass_target((-2.0, 0.0), (2.0, -1.5), GOAL) == pytest.approx((2.0, -1.0))


def test_pass_target_does_not_cross_the_line():
    assert pass_target((-2.0, 0.0), (2.0, 0.2), GOAL) == pytest.approx((2.0, 0.0))


def test_pass_partner_is_the_team_mate_closest_to_the_opponent_goal():
    pos = {"me": (4.0, 0.0), "a": (1.0, 1.0), "b": (3.0, -1.0), "c": (-2.0, 0.0)}
    assert pass_partner("me", pos, GOAL) == "b"
    assert pass_partner("me", {"me": (0.0, 0.0)}, GOAL) is None


def test_receive_position_is_on_the_receivers_side_of_the_kicker_goal_line():
    cands = [(3.0, 1.2), (3.0, -1.2)]
    # receiver below the line, but nearer the upper candidate: it must not cross
    me = (2.6, -0.1)
    kicker = (-2.0, -2.0)  # line from (-2,-2) to (4.5, 0): at x = 2.6 it is at y = -0.58
    assert receive_position(me, kicker, GOAL, cands) == (3.0, 1.2)
    kicker = (-2.0, 1.0)  # line at x = 2.6 is at y = 0.29: the receiver is below
    assert receive_position(me, kicker, GOAL, cands) == (3.0, -1.2)
    assert receive_position((2.0, 1.0), None, GOAL, cands) == (3.0, 1.2)


def test_closest_to_ball_breaks_ties_by_id():
    pos = {"a": (1.0, 0.0), "b": (-1.0, 0.0)}
    assert closest_to_ball("a", pos, (0.0, 0.0))
    assert not closest_to_ball("b", pos, (0.0, 0.0))
