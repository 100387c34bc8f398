"""The field trial kinds measure what the thesis' tables count (small, capped runs).

Every run here is one scenario to its stop rule (the scenarios cap their duration at
8.4-30 s of simulated time), a few milliseconds of wall time each.
"""

from __future__ import annotations

import math

import pytest
from sweep_helpers import ROOT

from relbeh_dsl.compiler import compile_file
from runtime.sweep.kinds import get_kind
from runtime.sweep.kinds.field import overrides


def _runner(kind_name: str):
    kind = get_kind(kind_name)
    fn = kind.resolve()
    modules = {a: compile_file(ROOT / p).module for a, p in kind.behaviours.items()}

    def run(seeds, **over):
        params = {**kind.params, **over}
        if modules:
            params["_modules"] = modules
        return [fn(dict(params), s) for s in seeds]

    return run


def test_overrides_are_scenario_set_strings() -> None:
    got = overrides({"set.noise.enabled": False, "set.radio.loss": 0.2, "x": 1, "set.a.b": "NA"})
    assert got == ['a.b="NA"', "noise.enabled=false", "radio.loss=0.2"]


def test_aim_and_pass_error_sign_and_ground_truth_determinism() -> None:
    run = _runner("aim_and_pass")
    rows = run(range(6))
    for r in rows:
        assert r["kicked"] != r["failed"]
        if r["kicked"]:
            assert r["over_turned"] == (r["error_cm"] > 0)
            assert r["under_turned"] == (r["error_cm"] < 0)
            assert r["abs_error_cm"] == pytest.approx(abs(r["error_cm"]))
            assert 1.0 < r["time_s"] < 10.0
    # without sensing noise every seed turns the same way: the run is the physics alone
    truth = run(range(3), **{"set.noise.enabled": False})
    assert truth[0] == truth[1] == truth[2]
    assert len({r["error_cm"] for r in rows}) > 1  # with noise, trials differ


def test_intercept_classes_are_exclusive_and_consistent() -> None:
    run = _runner("intercept")
    rows = run(range(12))
    for r in rows:
        assert r["bump"] + r["miss"] + r["ok"] == 1
        assert r["success"] != r["failed"]
        assert r["clean_success"] == (r["success"] and r["ok"])
        assert r["failed_bump"] == (r["failed"] and r["bump"])
        assert math.isnan(r["time_s"]) != r["success"]
    assert any(r["success"] for r in rows)


def test_stationary_ball_getclose2ball_without_noise_is_clean() -> None:
    run = _runner("intercept")
    rows = run(
        range(2),
        scenario="scenarios/ch8_stationary.toml",
        primitive="getClose2Ball",
        **{"set.noise.enabled": False},
    )
    assert all(r["clean_success"] for r in rows)


def test_still_ball_velocity_is_zero_only_without_noise() -> None:
    run = _runner("still_ball_velocity")
    truth = run(range(2), **{"set.noise.enabled": False})
    assert all(r["max_speed"] < 1e-9 and r["moving_fraction"] == 0.0 for r in truth)
    noisy = run(range(3))
    assert all(r["mean_speed"] > 0.05 for r in noisy)
    assert all(r["samples"] > 50 for r in noisy)


def test_full_pass_succeeds_once_the_bottlenecks_are_removed() -> None:
    run = _runner("field_pass")
    ideal = run(range(2), **{"set.physics.kicker.controlled": True, "set.noise.enabled": False})
    assert all(r["success"] and r["done"] and r["received"] and r["agreement"] for r in ideal)
    assert all(r["messages_per_s"] > 0 for r in ideal)


def test_firsthome_round_completes() -> None:
    rows = _runner("firsthome")(range(2))
    assert all(r["success"] and r["agreement"] and r["time_s"] > 0 for r in rows)


def test_field_kinds_take_the_communication_parameters() -> None:
    run = _runner("firsthome")
    # a contact timeout shorter than the keep-alive period loses contact on a clean radio
    short = run(range(2), **{"contact.timeout": 0.3})
    assert all(r["lost_contact"] and not r["success"] for r in short)
    assert all(r["success"] for r in run(range(2)))  # -1: the behaviour file's 1.5 s


def test_a_shared_context_gives_each_trial_what_a_fresh_one_would() -> None:
    """A worker's TrialContext keeps each run's seed-independent part (the RunSetup):
    which trials share it, and in what order they run, must not change any of them."""
    from runtime.sweep.context import TrialContext

    kind = get_kind("field_pass")
    fn = kind.resolve()
    modules = {a: compile_file(ROOT / p).module for a, p in kind.behaviours.items()}
    params = {**kind.params, "_modules": modules, "set.radio.loss": 0.1}
    shared = TrialContext()
    together = [fn(dict(params), s, shared) for s in (3, 4, 3)]
    alone = [fn(dict(params), s, TrialContext()) for s in (3, 4, 3)]
    assert repr(together) == repr(alone)  # repr: a NaN time compares equal to itself
    assert repr(together[0]) == repr(together[2])
    setups = [k for k in shared._memo if k[0] == "field.setup"]
    assert len(setups) == 1  # prepared once, run three times


def test_a_pass_succeeds_only_when_the_receiver_holds_the_ball_for_a_second() -> None:
    # issue 16: with perfect sensing but the fixed 2.2 m/s kick the receiver catches the
    # ball and loses it at once -- received, but transient, not a success
    run = _runner("field_pass")
    fast = run(range(2), **{"set.noise.enabled": False})
    assert all(r["done"] and r["received"] and r["transient"] for r in fast)
    assert not any(r["success"] or r["held"] for r in fast)


def test_held_for_stops_at_a_loss_or_kick_by_the_holder() -> None:
    from runtime.sweep.kinds.field import held_for

    cap = {"t": 2.0, "kind": "captured", "robot": "a"}
    events = [
        {"t": 1.0, "kind": "kicked", "robot": "k"},
        cap,
        {"t": 2.5, "kind": "lost", "robot": "k"},
        {"t": 2.8, "kind": "lost", "robot": "a"},
    ]
    assert held_for(events, cap, 9.0) == pytest.approx(0.8)
    assert held_for(events[:3], cap, 9.0) == pytest.approx(7.0)


def test_the_software_beyond_the_thesis_passes_on_the_thesis_hardware() -> None:
    # issue 16: the fixed 2.2 m/s kick, passive springs, the thesis' noise; software only
    kind = get_kind("field_pass")
    fn = kind.resolve()
    modules = {
        "pass": compile_file(ROOT / "behaviours/pass_beyond.rb").module,
        "policies": compile_file(ROOT / "behaviours/soccer_policies.rb").module,
    }
    rows = [fn({**kind.params, "_modules": modules}, s) for s in range(4)]
    assert sum(r["success"] for r in rows) >= 3
    thesis = [fn({**kind.params, "_modules": {**modules, "pass": _PASS}}, s) for s in range(4)]
    assert sum(r["success"] for r in thesis) <= 1


_PASS = compile_file(ROOT / "behaviours/pass.rb").module


def test_a_robot_superseded_in_a_race_for_a_role_is_not_an_outcome_of_the_pass() -> None:
    """Two attackers answer the plain pass's request (scenarios/attack3.toml): the one
    that loses the race is superseded and never a partner, so its end (outcome none) is
    neither the commitment's end nor its outcome."""
    kind = get_kind("field_pass")
    fn = kind.resolve()
    modules = {
        "pass": compile_file(ROOT / "behaviours" / "pass_beyond.rb").module,
        "policies": compile_file(ROOT / "behaviours" / "soccer_policies.rb").module,
    }
    params = {**kind.params, "scenario": "scenarios/attack3.toml", "_modules": modules}
    rows = [fn(dict(params), s) for s in range(4)]
    assert any(r["done"] and r["success"] for r in rows), rows
