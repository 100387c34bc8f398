"""Sensing: vision noise grows with distance and own motion, dropouts, drifting pose."""

from __future__ import annotations

import math

import numpy as np
import pytest

from runtime.blackboard import Blackboard
from runtime.field.config import EstimationConfig, NoiseConfig
from runtime.field.fieldworld import BallSetup, FieldWorld, RobotSetup
from runtime.field.sensing import Sensor, Truth


def _errors(dist, speed=0.0, turn=0.0, n=400, **noise):
    cfg = NoiseConfig(dropout=0.0, pose_sigma=0.0, heading_sigma=0.0, vision_latency=0.0, **noise)
    s = Sensor(cfg, EstimationConfig(), np.random.default_rng(5))
    truth = Truth(0.0, 0.0, 0.0, speed, 0.0, turn)
    out = []
    for k in range(n):
        now = 0.05 * k
        s.sample_ball(truth, (0.0, 0.0, 0.0), (dist, 0.0, speed, 0.0), now)
        _, x, y = s.estimator.samples[-1]
        out.append(math.hypot(x - dist, y))
    return float(np.mean(out))


def test_vision_error_grows_with_distance_and_own_motion():
    near, far = _errors(0.5), _errors(4.0)
    assert far > 2 * near
    assert _errors(1.0, speed=0.8) > 1.5 * _errors(1.0)
    assert _errors(1.0, turn=2.0) > 1.5 * _errors(1.0)


def test_noise_off_sees_the_truth():
    w = FieldWorld(
        [RobotSetup("r", "blue", "attacker", (1.0, -0.5, 0.3))],
        BallSetup((2.0, 1.0)),
        noise=NoiseConfig(enabled=False),
    )
    bb = Blackboard("r")
    w.observe("r", bb, 0.0)
    assert bb.get("self.pose") == pytest.approx((1.0, -0.5, 0.3))
    assert bb.get("ball.position") == pytest.approx((2.0, 1.0))
    assert bb.get("ball.distance") == pytest.approx(math.hypot(1.0, 1.5))
    assert bb.get("ball.visible") and not bb.get("ball.controlled")
    assert not bb.get("self.on_own_half")


def test_dropout_rate_and_vision_rate():
    cfg = NoiseConfig(dropout=0.3)
    s = Sensor(cfg, EstimationConfig(), np.random.default_rng(2))
    seen = sum(
        s.sample_ball(Truth(0, 0, 0, 0, 0, 0), (0, 0, 0), (1.0, 0.0, 0.0, 0.0), 0.1 * k)
        for k in range(1, 501)
    )
    # 20 samples a second for 50 s, 30 % dropped
    assert seen == pytest.approx(1000 * 0.7, rel=0.06)


def test_ball_beyond_vision_range_is_not_seen():
    w = FieldWorld(
        [RobotSetup("r", "blue", "attacker", (-4.0, 0.0, 0.0))],
        BallSetup((4.0, 0.0)),
        noise=NoiseConfig(vision_range=3.0),
    )
    bb = Blackboard("r")
    w.observe("r", bb, 0.0)
    assert bb.get("ball.visible") is False
    assert "ball.position" not in bb


def test_localisation_error_is_a_slow_drift_with_the_configured_size():
    cfg = NoiseConfig(pose_sigma=0.1, heading_sigma=0.05, pose_tau=2.0)
    s = Sensor(cfg, EstimationConfig(), np.random.default_rng(9))
    truth = Truth(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    xs = [s.believed_pose(truth, 0.1 * k)[0] for k in range(1, 20001)]
    assert np.std(xs) == pytest.approx(0.1, rel=0.25)
    lag1 = np.corrcoef(xs[:-1], xs[1:])[0, 1]
    assert lag1 > 0.9  # a drift, not white jitter (Fig 9.1: the phantom stays off)


def test_a_still_ball_appears_to_move_more_when_the_robot_moves():
    """Fig 9.2: estimated velocity of a still ball, robot still vs moving."""

    def mean_speed(robot_speed):
        s = Sensor(NoiseConfig(), EstimationConfig(), np.random.default_rng(4))
        out = []
        for k in range(1, 200):
            t = 0.1 * k
            truth = Truth(-2.0 + robot_speed * t, -1.0, 0.0, robot_speed, 0.0, 0.0)
            s.sample_ball(truth, s.believed_pose(truth, t), (0.0, 0.0, 0.0, 0.0), t)
            out.append(math.hypot(*s.estimator.velocity()))
        return float(np.mean(out[10:]))

    still, moving = mean_speed(0.0), mean_speed(0.4)
    assert still > 0.05
    assert moving > 1.3 * still


def test_team_mates_positions_over_the_world_channel_arrive_late():
    robots = [
        RobotSetup("a", "blue", "defender", (-1.0, 0.0, 0.0)),
        RobotSetup("b", "blue", "attacker", (1.0, 0.0, 0.0)),
    ]
    w = FieldWorld(
        robots, noise=NoiseConfig(enabled=False, teammate_via="world", teammate_latency=0.15)
    )
    bbs = {r: Blackboard(r) for r in ("a", "b")}
    for k in range(3):
        for r in ("a", "b"):
            w.observe(r, bbs[r], 0.1 * k)
        if k == 0:
            assert set(bbs["a"].get("team.positions")) == {"a"}
    assert bbs["a"].get("team.positions")["b"] == pytest.approx((1.0, 0.0))


def _seen_count(ball, heading=0.0, **noise):
    cfg = NoiseConfig(dropout=0.0, **noise)
    s = Sensor(cfg, EstimationConfig(), np.random.default_rng(1))
    return sum(
        s.sample_ball(Truth(0, 0, heading, 0, 0, 0), (0, 0, heading), (*ball, 0.0, 0.0), 0.1 * k)
        for k in range(1, 11)
    )


def test_front_camera_sees_far_ahead_omni_camera_only_near_behind():
    assert _seen_count((4.0, 0.0), omni_range=2.5) > 0  # ahead, in the front camera's view
    assert _seen_count((-4.0, 0.0), omni_range=2.5) == 0  # behind and beyond the omni range
    assert _seen_count((-2.0, 0.0), omni_range=2.5) > 0  # behind but near: the omni camera


def test_vision_latency_delays_what_the_robot_knows():
    cfg = NoiseConfig(vision_latency=0.1, dropout=0.0)
    s = Sensor(cfg, EstimationConfig(), np.random.default_rng(1))
    s.sample_ball(Truth(0, 0, 0, 0, 0, 0), (0, 0, 0), (1.0, 0.0, 0.0, 0.0), 0.05)
    assert s.last_seen == -math.inf  # the frame shot at t = 0 is not in yet
    s.sample_ball(Truth(0, 0, 0, 0, 0, 0), (0, 0, 0), (1.0, 0.0, 0.0, 0.0), 0.2)
    assert s.last_seen == pytest.approx(0.1)
