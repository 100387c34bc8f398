"""One switch per imperfection (issue 16): each removes exactly its own, and
``noise.enabled`` is the preset of the perception switches."""

from __future__ import annotations

import math

import numpy as np
import pytest

from runtime.field.config import (
    CaptureConfig,
    EstimationConfig,
    FieldGeometry,
    NoiseConfig,
    NoiseSwitches,
    PhysicsConfig,
)
from runtime.field.estimation import VelocityEstimator
from runtime.field.physics import Physics
from runtime.field.sensing import Sensor, Truth

SWITCHES = ("localisation", "vision", "latency", "dropout", "field_of_view")
TRUTH = Truth(0.0, 0.0, 0.0, 0.5, 0.0, 0.0)


def _watch(noise: NoiseConfig, ball=(1.5, 0.0), seconds=5.0):
    """Samples a sensor takes of a still ball at ``ball``, and the believed poses."""
    s = Sensor(noise, EstimationConfig(), np.random.default_rng(3))
    poses, samples = [], []
    for k in range(1, round(seconds * 10) + 1):
        now = 0.1 * k
        pose = s.believed_pose(TRUTH, now)
        poses.append(pose)
        s.sample_ball(TRUTH, pose, (*ball, 0.0, 0.0), now)
        samples.extend(s.estimator.samples)
        s.estimator.samples.clear()
    return poses, samples


def _only(name: str, value: bool) -> NoiseConfig:
    return NoiseConfig(on=NoiseSwitches(**{name: value}))


def test_enabled_is_the_preset_of_the_switches():
    for name in SWITCHES:
        assert NoiseConfig().active(name) and not NoiseConfig(enabled=False).active(name)
        assert NoiseConfig(enabled=False, on=NoiseSwitches(**{name: True})).active(name)
    all_off = NoiseConfig(on=NoiseSwitches(**dict.fromkeys(SWITCHES, False)))
    assert _watch(all_off) == _watch(NoiseConfig(enabled=False))


def test_localisation_switch_removes_only_the_pose_error():
    poses, samples = _watch(_only("localisation", False))
    assert all(p == (0.0, 0.0, 0.0) for p in poses)
    assert np.std([y for _, _, y in samples]) > 0.01  # the vision noise stays
    noisy, _ = _watch(NoiseConfig())
    assert max(abs(p[0]) for p in noisy) > 0.005


def test_vision_switch_removes_only_the_ball_noise():
    def rms(samples):
        return math.sqrt(np.mean([(x - 1.5) ** 2 + y**2 for _, x, y in samples]))

    _, noisy = _watch(NoiseConfig())
    _, no_vision = _watch(_only("vision", False))
    assert 0.0 < rms(no_vision) < 0.5 * rms(noisy)  # the localisation bias remains
    _, neither = _watch(NoiseConfig(on=NoiseSwitches(vision=False, localisation=False)))
    assert rms(neither) < 0.06  # only the robot's motion between frames (0.5 m/s)


def test_latency_dropout_and_field_of_view_switches():
    _, on = _watch(NoiseConfig(), seconds=5.0)
    _, no_drop = _watch(_only("dropout", False), seconds=5.0)
    assert len(no_drop) > len(on)  # nothing dropped
    _, late = _watch(_only("dropout", False))
    _, prompt = _watch(NoiseConfig(on=NoiseSwitches(dropout=False, latency=False)))
    assert prompt[-1][0] > late[-1][0] + 0.09  # frames arrive 0.1 s sooner
    behind = (-3.0, 0.0)  # beyond the omni camera's range, outside the front camera
    assert not _watch(NoiseConfig(), ball=behind)[1]
    assert _watch(_only("field_of_view", False), ball=behind)[1]


def test_ideal_springs_hold_a_fast_ball():
    cfg = PhysicsConfig(capture=CaptureConfig(ideal=True))
    p = Physics(FieldGeometry(), cfg, [("r", (0.0, 0.0, 0.0))], (1.0, 0.0), (-1.5, 0.0))
    for _ in range(200):
        p.step()
    assert p.holder == "r" and [e.kind for e in p.events] == ["captured"]


def test_kalman_uses_its_configured_prior_not_the_frame_noise():
    est = EstimationConfig(method="kalman", kalman_meas_sigma=0.07)
    quiet = Sensor(NoiseConfig(ball_sigma=0.001), est, np.random.default_rng(1))
    loud = Sensor(NoiseConfig(ball_sigma=0.5), est, np.random.default_rng(1))
    for s in (quiet, loud):
        s.sample_ball(TRUTH, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0), 0.5)
        s.sample_ball(TRUTH, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0), 1.0)
        assert s.estimator._kx.r == pytest.approx(0.07**2)
    with pytest.raises(TypeError):  # no back door for the simulator's per-frame sigma
        VelocityEstimator("kalman").add(0.0, 0.0, 0.0, 0.01)


def test_ideal_velocity_estimation_reports_the_true_velocity():
    from runtime.blackboard import Blackboard
    from runtime.field.fieldworld import BallSetup, FieldWorld, RobotSetup

    w = FieldWorld(
        [RobotSetup("r", "blue", "attacker", (0.0, 0.0, 0.0))],
        BallSetup((1.5, 0.0), (-0.7, 0.2)),
        estimation=EstimationConfig(ideal=True),
    )
    bb = Blackboard("r")
    for _ in range(6):
        w.advance(0.1)
        w.observe("r", bb, w.now)
    vx, vy = bb.get("ball.velocity")
    speed = math.hypot(-0.7, 0.2) - 0.3 * w.now  # rolling deceleration
    assert math.hypot(vx, vy) == pytest.approx(speed, abs=0.02)


def test_old_scenarios_mean_the_same_with_the_switches_unset():
    """noise.enabled is a preset: setting every switch to what it presets gives the
    same trace, byte for byte, for noise on and for noise off."""
    import io
    from pathlib import Path

    from relbeh_cli.cmd_run import prepare
    from runtime.field.run import run_scenario
    from runtime.field.scenario import with_overrides
    from runtime.trace import TraceWriter

    scenario, modules = prepare(Path(__file__).resolve().parents[2] / "scenarios/pass.toml")[:2]

    def trace(sets):
        buf = io.StringIO()
        sc = with_overrides(scenario, sets)
        run_scenario(sc, 3, modules=modules, trace=TraceWriter(buf), until=5.0)
        return buf.getvalue()

    for enabled in ("true", "false"):
        preset = [f"noise.enabled={enabled}"]
        explicit = preset + [f"noise.on.{name}={enabled}" for name in SWITCHES]
        assert trace(preset) == trace(explicit)
    assert trace(["noise.enabled=true"]) != trace(["noise.enabled=false"])
