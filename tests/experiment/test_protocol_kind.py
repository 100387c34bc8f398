"""The pass_protocol trial kind: the compiled simple pass on the engine over the radio."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from sweep_helpers import ROOT, run_cli

from relbeh_dsl.compiler import compile_file
from runtime.sweep.kinds import get_kind

KIND = get_kind("pass_protocol")


@pytest.fixture(scope="module")
def pass_module():
    result = compile_file(ROOT / "behaviours" / "pass.rb")
    assert result.ok
    return result.module


def _run(module, seeds, **over):
    fn = KIND.resolve()
    params = {**KIND.params, "_modules": {"pass": module}, **over}
    return [fn(dict(params), s) for s in seeds]


def test_clean_radio_always_succeeds_and_reacts_within_the_latency(pass_module) -> None:
    rows = _run(pass_module, range(30))
    assert all(r["success"] and r["agreement"] and r["committed"] for r in rows)
    assert all(r["outcome_kicker"] == r["outcome_receiver"] == "done" for r in rows)
    # one-way latency 0.1-0.2 s, decisions every 0.1 s: the partner follows 0.1-0.2 s later
    assert all(0.1 - 1e-9 <= r["reaction_s"] <= 0.2 + 1e-9 for r in rows)
    # the kicker aims 2-3.5 s and the receiver intercepts 1-3 s after the kick
    assert all(3.0 <= r["duration_s"] <= 8.0 for r in rows)
    assert all(r["conflicts"] == 0 for r in rows)
    assert all(r["alone_s"] == 0.0 for r in rows)  # nobody acts on the plan alone


def test_loss_costs_success_and_short_timeouts_cost_more(pass_module) -> None:
    seeds = range(60)
    clean = np.mean([r["success"] for r in _run(pass_module, seeds)])
    lossy = _run(pass_module, seeds, loss=0.5, **{"contact.timeout": 0.75})
    patient = _run(pass_module, seeds, loss=0.5, **{"contact.timeout": 3.0})
    assert clean == 1.0
    assert np.mean([r["success"] for r in lossy]) < np.mean([r["success"] for r in patient])
    assert any(r["lost_contact"] for r in lossy)
    assert any(r["alone_s"] > 0 for r in lossy)


def test_faster_keepalive_means_more_messages(pass_module) -> None:
    fast = _run(pass_module, range(20), **{"contact.repeat": 0.2})
    slow = _run(pass_module, range(20), **{"contact.repeat": 0.8})
    assert np.mean([r["messages_per_s"] for r in fast]) > np.mean(
        [r["messages_per_s"] for r in slow]
    )


def test_same_seed_same_metrics(pass_module) -> None:
    a = _run(pass_module, [5, 6], loss=0.3, duplicate=0.1, reorder=0.1)
    b = _run(pass_module, [5, 6], loss=0.3, duplicate=0.1, reorder=0.1)
    assert a == b


def test_cli_compiles_the_behaviour_and_reports_a_bad_one(tmp_path: Path) -> None:
    exp = tmp_path / "p.toml"
    exp.write_text(
        'name = "p"\ntitle = "p"\nkind = "pass_protocol"\ntrials = 3\n'
        "[vary.params]\nloss = [0.0, 0.3]\n"
    )
    proc = run_cli("experiment", str(exp), "--out", str(tmp_path / "o"), "--no-progress")
    assert proc.returncode == 0, proc.stderr
    bad_rb = tmp_path / "broken.rb"
    bad_rb.write_text("behaviour pass { roles kicker\n")
    exp.write_text(exp.read_text() + '[behaviours]\npass = "broken.rb"\n')
    proc = run_cli("experiment", str(exp), "--out", str(tmp_path / "o2"))
    assert proc.returncode == 2
    assert "behaviours.pass" in proc.stderr and "does not compile" in proc.stderr
    exp.write_text(exp.read_text().replace('pass = "broken.rb"', 'pasz = "broken.rb"'))
    proc = run_cli("experiment", str(exp), "--out", str(tmp_path / "o3"))
    assert proc.returncode == 2 and "behaviours.pasz" in proc.stderr
