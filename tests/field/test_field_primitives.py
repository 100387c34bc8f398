"""Each primitive alone on the field with the noise off (issue 4 §7)."""

from __future__ import annotations

import math

import pytest
from field_drive import run_primitives

from relbeh_dsl.ir import PointLiteral, PrimitiveCall
from runtime.field.config import CaptureConfig, NoiseConfig, PhysicsConfig
from runtime.field.fieldworld import BallSetup, FieldWorld, RobotSetup
from runtime.world import Status

QUIET = NoiseConfig(enabled=False)


def _one(pose, ball=BallSetup((3.0, 1.5)), **kw):
    kw.setdefault("noise", QUIET)
    return FieldWorld(
        [RobotSetup("r", "blue", "attacker", pose, home=kw.pop("home", None))], ball, **kw
    )


def _call(name, *args):
    return PrimitiveCall(name=name, args=tuple(PointLiteral(x=a[0], y=a[1]) for a in args))


def test_intercept_catches_a_1_2_m_s_ball_crossing_in_front():
    """Table 8.4 set-up: a ball at 1.2 m/s passing diagonally in front of the robot."""
    a = math.radians(28.6)
    w = _one(
        (1.0, 0.0, math.pi / 2), BallSetup((-1.0, -1.5), (1.2 * math.cos(a), 1.2 * math.sin(a)))
    )
    status, _ = run_primitives(w, {"r": _call("intercept")}, until=10.0, stop_on_end="r")
    assert status["r"] is Status.SUCCESS
    assert w.physics.holder == "r"
    assert w.now < 5.0
    kinds = {p.kind for p in w.intercepts}
    assert "intercept" in kinds  # eq. 7.5 had a root while the ball rolled


GRIP = PhysicsConfig(capture=CaptureConfig(slip_per_radian=0.0))  # springs that never slip


def test_aim_and_pass_hits_a_target_4_5_m_away_133_degrees_behind():
    """Table 8.2 set-up: target 4.5 m away, 133 degrees behind; kick when aligned."""
    w = _one((0.0, 0.0, math.radians(47)), BallSetup(held_by="r"), physics=GRIP)
    status, _ = run_primitives(
        w, {"r": _call("aimAndPass", (-4.5, 0.0))}, until=10.0, stop_on_end="r"
    )
    assert status["r"] is Status.SUCCESS
    kick = next(e for e in w.events if e.kind == "kicked")
    assert kick.data["target_distance"] == pytest.approx(4.5, abs=0.6)
    assert kick.data["turn_angle_deg"] == pytest.approx(133, abs=2)
    assert abs(kick.data["error"]) < 0.15  # metres at the target
    assert 2.0 < kick.t < 4.5  # thesis mean 3.28 s


def test_aim_and_pass_fails_without_the_ball():
    w = _one((0.0, 0.0, 0.0), BallSetup((3.0, 1.5)))
    status, _ = run_primitives(
        w, {"r": _call("aimAndPass", (-4.5, 0.0))}, until=3.0, stop_on_end="r"
    )
    assert status["r"] is Status.FAILURE


def test_get_close_to_ball_reaches_a_still_ball_behind_slowly_enough_to_hold_it():
    w = _one((0.0, 0.0, 0.0), BallSetup((-2.25, 0.0)))
    status, _ = run_primitives(w, {"r": _call("getClose2Ball")}, until=10.0, stop_on_end="r")
    assert status["r"] is Status.SUCCESS
    assert [e.kind for e in w.events] == ["captured"]


def test_get_close_to_ball_fails_when_the_ball_is_out_of_sight():
    w = _one(
        (-4.0, 0.0, 0.0), BallSetup((4.0, 2.0)), noise=NoiseConfig(enabled=False, vision_range=2.0)
    )
    status, _ = run_primitives(w, {"r": _call("getClose2Ball")}, until=5.0, stop_on_end="r")
    assert status["r"] is Status.FAILURE


def test_go_to_reaches_the_point_around_a_team_mate_in_the_way():
    robots = [
        RobotSetup("r", "blue", "attacker", (-3.0, 0.0, 0.0)),
        RobotSetup("m", "blue", "defender", (0.0, 0.0, 0.0)),
    ]
    w = FieldWorld(
        robots, BallSetup((3.0, 2.0)), noise=NoiseConfig(enabled=False, teammate_via="world")
    )
    status, _ = run_primitives(w, {"r": _call("goTo", (3.0, 0.0))}, until=20.0, stop_on_end="r")
    assert status["r"] is Status.SUCCESS
    x, y = w.physics.robots["r"].body.position
    assert math.hypot(x - 3.0, y) < 0.2
    assert not any(e.kind == "bumped" for e in w.events)


def test_go_home_succeeds_at_home():
    w = _one((2.0, 1.0, math.pi), home=(-2.0, -1.0))
    status, bbs = run_primitives(w, {"r": _call("goHome")}, until=20.0, stop_on_end="r")
    assert status["r"] is Status.SUCCESS
    assert bbs["r"].get("self.at_home")


def test_stand_by_turns_to_face_the_ball_without_moving():
    w = _one((0.0, 0.0, 0.0), BallSetup((0.0, 2.0)))
    status, _ = run_primitives(w, {"r": _call("standBy")}, until=3.0)
    body = w.physics.robots["r"].body
    assert status["r"] is Status.RUNNING
    assert body.angle == pytest.approx(math.pi / 2, abs=0.05)
    assert abs(body.position) < 0.05


def test_wander_keeps_moving_and_stays_on_the_field():
    w = _one((0.0, 0.0, 0.0))
    run_primitives(w, {"r": _call("wander")}, until=20.0)
    x, y = w.physics.robots["r"].body.position
    assert abs(x) < 4.6 and abs(y) < 2.4
    assert abs(x) + abs(y) > 0.3


def test_dribble_carries_the_ball_to_the_target():
    w = _one((-2.0, 0.0, 0.0), BallSetup(held_by="r"), physics=GRIP)
    status, _ = run_primitives(w, {"r": _call("dribble", (0.0, 1.0))}, until=20.0, stop_on_end="r")
    assert status["r"] is Status.SUCCESS
    assert w.physics.holder == "r"


def test_a_controlled_kicker_sizes_the_kick_to_arrive_slowly_at_the_target():
    """§9.2.1's bottleneck removed: with speed control the ball arrives at ~arrival_speed."""
    from runtime.field.config import KickerConfig, PhysicsConfig

    phys = PhysicsConfig(kicker=KickerConfig(controlled=True, arrival_speed=0.6))
    w = _one((0.0, 0.0, math.pi), BallSetup(held_by="r"), physics=phys)
    status, _ = run_primitives(
        w, {"r": _call("aimAndPass", (-3.0, 0.0))}, until=3.0, stop_on_end="r"
    )
    assert status["r"] is Status.SUCCESS
    kick = next(e for e in w.events if e.kind == "kicked")
    assert kick.data["speed"] == pytest.approx(
        math.sqrt(0.6**2 + 2 * 0.3 * kick.data["target_distance"]), rel=1e-3
    )
    for _ in range(60):  # let it roll to the target
        if w.physics.ball.position.x <= -3.0:
            break
        w.advance(0.1)
    assert abs(w.physics.ball.velocity) == pytest.approx(0.6, abs=0.15)


def test_kalman_estimation_runs_the_intercept_too():
    from runtime.field.config import EstimationConfig

    a = math.radians(28.6)
    w = _one(
        (1.0, 0.0, math.pi / 2),
        BallSetup((-1.0, -1.5), (1.2 * math.cos(a), 1.2 * math.sin(a))),
        estimation=EstimationConfig(method="kalman"),
    )
    status, _ = run_primitives(w, {"r": _call("intercept")}, until=10.0, stop_on_end="r")
    assert status["r"] is Status.SUCCESS


def test_chasing_ends_in_failure_once_the_ball_leaves_the_field():
    """§7.3.2: the robot keeps chasing until the ball is outside the field."""
    w = _one((3.0, 0.0, 0.0), BallSetup((3.8, 0.0), (0.0, 2.2)))
    status, bbs = run_primitives(w, {"r": _call("intercept")}, until=6.0, stop_on_end="r")
    assert status["r"] is Status.FAILURE
    assert bbs["r"].get("ball.out") is True
    assert [e.kind for e in w.events][-1] == "out"


def test_the_springs_sometimes_let_a_turning_ball_roll_out():
    """§9.2.2: with slip, some aimAndPass turns lose the ball (failure, no kick)."""
    slippy = PhysicsConfig(capture=CaptureConfig(slip_per_radian=0.5))
    lost = 0
    for seed in range(12):
        w = _one((0.0, 0.0, math.radians(47)), BallSetup(held_by="r"), physics=slippy, seed=seed)
        status, _ = run_primitives(
            w, {"r": _call("aimAndPass", (-4.5, 0.0))}, until=8.0, stop_on_end="r"
        )
        if status["r"] is Status.FAILURE:
            lost += 1
            assert "lost" in [e.kind for e in w.events] and "kicked" not in [
                e.kind for e in w.events
            ]
    assert 2 <= lost <= 11  # 1 - exp(-0.5 * 2.3) = 68 % expected


def test_go_to_a_pose_ends_facing_its_heading():
    from runtime.blackboard import Blackboard
    from runtime.field.primitives import GoTo

    w = _one((-2.0, -1.0, 0.0))
    bb = Blackboard("r")
    w.observe("r", bb, w.now)
    prim = GoTo(w.handles["r"], bb, ((1.0, 1.0, math.pi / 2),))  # a resolved pose argument
    prim.initialise()
    status = Status.RUNNING
    for _ in range(200):  # tick cap: 20 s
        w.observe("r", bb, w.now)
        status = prim.update(w.now)
        if status is not Status.RUNNING:
            break
        w.advance(0.1)
    assert status is Status.SUCCESS
    body = w.physics.robots["r"].body
    assert math.hypot(body.position.x - 1.0, body.position.y - 1.0) < 0.2
    assert abs((body.angle - math.pi / 2 + math.pi) % (2 * math.pi) - math.pi) < math.radians(8)
