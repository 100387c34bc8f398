"""The field's fast paths compute exactly what the plain code they replace computes.

Issue 17 made the per-tick code cheaper without changing a simulated bit
(``bench/identity.py`` compares whole traces); these tests pin each shortcut to the
straightforward version it stands for, bit for bit, on generated input.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from runtime.field.config import FieldGeometry, PhysicsConfig
from runtime.field.estimation import VelocityEstimator, velocity_na
from runtime.field.physics import Physics
from runtime.field.sensing import NoiseStream

ROOT = Path(__file__).resolve().parents[2]

_coord = st.floats(-5.0, 5.0, allow_nan=False)
#: time steps between samples, zero included (two frames with one stamp: no pair)
_step = st.sampled_from([0.0, 0.05, 0.05, 0.05, 0.1, 0.0375])


@settings(max_examples=200, deadline=None)
@given(
    st.lists(st.tuples(_step, _coord, _coord), min_size=0, max_size=30),
    st.integers(2, 8),
    st.integers(-1, 29),
)
def test_na_from_kept_pairs_is_velocity_na_of_the_window(steps, window, clear_at):
    est = VelocityEstimator("NA", window)
    t = 0.0
    for i, (dt, x, y) in enumerate(steps):
        if i == clear_at:  # a caller emptying the window from outside (as tests do)
            est.samples.clear()
        t += dt
        est.add(t, x, y)
        est._cache = None
        assert est.velocity() == velocity_na(list(est.samples))


def test_noise_stream_draws_what_drawing_on_demand_draws():
    """Batches of 256, the first of each kind at construction, the next one when the
    last is used up: the Generator is consumed in the same order as before."""
    ours = NoiseStream(np.random.default_rng(5))
    ref = np.random.default_rng(5)
    normals, uniforms = [ref.standard_normal(256).tolist()], [ref.random(256).tolist()]
    ni = ui = 0
    pattern = np.random.default_rng(9).random(1500) < 0.7  # normals and uniforms interleaved
    for want_normal in pattern:
        if want_normal:
            if ni == 256:
                normals.append(ref.standard_normal(256).tolist())
                ni = 0
            expect, ni = normals[-1][ni], ni + 1
            assert ours.normal() == expect
        else:
            if ui == 256:
                uniforms.append(ref.random(256).tolist())
                ui = 0
            expect, ui = uniforms[-1][ui], ui + 1
            assert ours.uniform() == expect


def test_read_all_is_read_body_of_every_robot_then_the_ball():
    phys = Physics(
        FieldGeometry(),
        PhysicsConfig(),
        [("a", (0.0, 0.0, 0.3)), ("b", (1.0, -0.5, 2.0))],
        (0.5, 0.2),
        (0.4, -0.1),
    )
    phys.command("a", 0.5, 0.8)
    phys.advance(7)
    bodies = [r.body for r in phys.robots.values()] + [phys.ball]
    assert phys.read_all() == [phys.read_body(b) for b in bodies]


def test_the_scripted_world_loads_only_when_used():
    from runtime.field.kind import SCRIPTED, standard_registry
    from runtime.scripted_run import SCRIPTED as REAL

    assert standard_registry().world("scripted") is SCRIPTED
    assert SCRIPTED.doc == REAL.doc
    data = {"name": "s", "duration": 0.3, "robots": [{"id": "a"}]}
    assert SCRIPTED.load(data, (), base_dir=ROOT) == REAL.load(data, (), base_dir=ROOT)
    code = (
        "import sys; sys.argv = ['relbeh', 'run', 'scenarios/pass.toml', '--until', '0.3']\n"
        "from relbeh_cli import main\n"
        "try:\n    main()\nexcept SystemExit:\n    pass\n"
        "sys.stderr.write(repr(sorted(m for m in sys.modules if 'scripted' in m)))"
    )
    res = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=60
    )
    assert res.returncode == 0, res.stderr
    assert res.stderr.strip().endswith("[]"), res.stderr  # a field run never loads it


def test_an_observed_key_declared_global_still_goes_on_the_air():
    from runtime.blackboard import Blackboard
    from runtime.field.fieldworld import FieldWorld, RobotSetup

    world = FieldWorld([RobotSetup("a", "blue", "defender", (0.0, 0.0, 0.0))])
    plain, shared = Blackboard("a"), Blackboard("a")
    shared.declare_global("self.heading")
    world.observe("a", plain, 0.0)
    world2 = FieldWorld([RobotSetup("a", "blue", "defender", (0.0, 0.0, 0.0))])
    world2.observe("a", shared, 0.0)
    assert plain.snapshot() == shared.snapshot()
    assert [k for k, _, _ in shared.drain_outbox()] == ["self.heading"]
    assert plain.drain_outbox() == []
