"""The Chapter 8 set-ups are the thesis' (issue 16): checked on the physics itself."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from runtime.field.physics import Physics
from runtime.field.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]


def test_table_8_4_ball_passes_diagonally_in_front_at_1_2_m_s():
    """§8.3: "a controlled situation where the ball passes diagonally in front of the
    robot", rolling at 1.2 m/s. Held still, the robot sees the ball pass in front of it
    (not behind), still rolling, without touching it; at the start the ball is in view
    of the front camera and its path crosses the robot's heading at an angle."""
    sc = load_scenario(ROOT / "scenarios/ch8_intercept.toml", check_files=False)
    (robot,) = sc.robots
    x, y, heading = robot.pose
    bvx, bvy = sc.ball.velocity
    assert math.hypot(bvx, bvy) == pytest.approx(1.2, abs=0.01)
    # the path is diagonal to the heading: neither along it nor square across it
    cross_angle = abs(math.degrees(math.atan2(bvy, bvx) - heading)) % 180
    assert 20 < min(cross_angle, 180 - cross_angle) < 70
    # in view of the front camera at the start
    bx, by = sc.ball.position
    bearing = math.atan2(by - y, bx - x) - heading
    assert abs(math.degrees(bearing)) < math.degrees(sc.noise.front_fov)
    phys = Physics(sc.field, sc.physics, [(robot.id, (x, y, heading))], (bx, by), (bvx, bvy))
    best = (math.inf, 0.0, 0.0, 0.0)
    for _ in range(600):
        phys.step()
        px, py = phys.ball.position
        d = math.hypot(px - x, py - y)
        if d < best[0]:
            ahead = (px - x) * math.cos(heading) + (py - y) * math.sin(heading)
            best = (d, ahead, abs(phys.ball.velocity), phys.t)
    closest, ahead, speed, _ = best
    assert not phys.events  # no contact: held still, the robot would miss it
    assert ahead > 0.2  # it passes in front of the robot, not behind it
    assert closest < 0.8  # near enough to be intercepted with a step or two
    assert speed > 0.55  # still rolling faster than the springs hold
