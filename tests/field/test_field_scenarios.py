"""Every shipped scenario runs to its stop rule, deterministically (issue 4 §7)."""

from __future__ import annotations

import io
import tomllib
from pathlib import Path

import pytest

from relbeh_cli.cmd_run import prepare
from runtime.field.run import run_scenario
from runtime.trace import TraceWriter

ROOT = Path(__file__).resolve().parents[2]
# the field's scenarios (scripted and plug-in worlds' ones: tests/worlds)
SCENARIOS = sorted(
    p
    for p in (ROOT / "scenarios").glob("*.toml")
    if tomllib.loads(p.read_text(encoding="utf-8")).get("world", "field") == "field"
)
# scenarios whose stop rule must fire (eight.toml runs for its duration by design)
STOPPING = [p for p in SCENARIOS if p.stem != "eight"]


@pytest.fixture(scope="module")
def prepared():
    return {p.stem: prepare(p)[:2] for p in SCENARIOS}


def _trace(scenario, modules, seed, until=None):
    buf = io.StringIO()
    res = run_scenario(scenario, seed, modules=modules, trace=TraceWriter(buf), until=until)
    return res, buf.getvalue()


def test_the_thesis_scenarios_are_shipped():
    names = {p.stem for p in SCENARIOS}
    assert {
        "pass",
        "integrated_pass",
        "firsthome",
        "ch8_aimandpass",
        "ch8_intercept",
        "ch8_stationary",
        "eight",
    } <= names


@pytest.mark.parametrize("path", STOPPING, ids=lambda p: p.stem)
def test_scenario_runs_to_its_stop_rule_under_a_tick_cap(prepared, path):
    scenario, modules = prepared[path.stem]
    stopped = []
    for seed in range(3):
        res = run_scenario(scenario, seed, modules=modules)
        assert res.summary.ticks <= round(scenario.duration * scenario.decision_rate)  # the cap
        assert res.stopped_by in (*scenario.stop.on, "duration")
        stopped.append(res.stopped_by)
    assert any(s in scenario.stop.on for s in stopped)  # the rule fires, not just the cap


def test_a_run_without_a_stop_rule_ends_at_its_duration(prepared):
    scenario, modules = prepared["eight"]
    res = run_scenario(scenario, modules=modules, until=2.0)
    assert res.stopped_by == "until" and res.t_end == pytest.approx(2.0)


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_same_seed_same_trace_bytes(prepared, path):
    scenario, modules = prepared[path.stem]
    a, ta = _trace(scenario, modules, 7, until=6.0)
    b, tb = _trace(scenario, modules, 7, until=6.0)
    assert ta == tb and len(ta.splitlines()) > 1
    assert a.events == b.events and a.outcome == b.outcome


def test_different_seeds_give_different_noisy_runs(prepared):
    scenario, modules = prepared["ch8_aimandpass"]
    kicks = {run_scenario(scenario, s, modules=modules).events[0]["error"] for s in range(4)}
    assert len(kicks) > 1


def test_commitment_scenarios_end_their_commitment(prepared):
    for name in ("pass", "integrated_pass", "firsthome"):
        scenario, modules = prepared[name]
        res = run_scenario(scenario, modules=modules)
        j = res.to_json()
        assert j["commitments"], name
        assert j["commitments"][0]["outcome"] in ("done", "failed")


def test_integrated_pass_kicker_requests_the_partner_nearest_the_goal(prepared):
    scenario, modules = prepared["integrated_pass"]
    res = run_scenario(scenario, modules=modules)
    c = res.to_json()["commitments"][0]
    assert set(c["robots"]) == {"d1", "a2"}  # a2 stands nearest the opponent goal
    assert c["robots"]["d1"]["role"] == "kicker"


def test_firsthome_reaches_done_with_both_robots(prepared):
    scenario, modules = prepared["firsthome"]
    res = run_scenario(scenario, modules=modules)
    c = res.to_json()["commitments"][0]
    assert c["outcome"] == "done" and len(c["robots"]) == 2


def test_overrides_reach_the_run(prepared):
    scenario, modules = prepared["ch8_stationary"]
    res = run_scenario(
        scenario,
        3,
        ["robots.receiver.primitive.name=getClose2Ball", "noise.enabled=false"],
        modules=modules,
    )
    assert [c[3] for c in res.changes["receiver"]][:1] == ["getClose2Ball"]
    assert res.outcome["first_capture"]["robot"] == "receiver"


def test_recorded_run_keeps_paths_and_frames(prepared):
    scenario, modules = prepared["ch8_intercept"]
    res = run_scenario(scenario, modules=modules, record=True)
    assert res.world is not None and len(res.frames) == res.summary.ticks
    assert len(res.world.paths["receiver"]) == res.summary.ticks + 1
    assert res.world.intercepts


def test_behaviour_files_with_different_vocabularies_share_one_merged_vocabulary(prepared):
    from runtime.engine import RuleBook
    from runtime.field.run import build_specs, merged_vocabulary

    scenario, modules = prepared["firsthome"]
    reordered = list(reversed(modules))  # soccer policies first, firsthome's vocabulary second
    book = RuleBook()
    v = merged_vocabulary([m.vocabulary for m in reordered], book)
    assert v.predicate("game_started") is not None and v.predicate("has_ball") is not None
    # kept by the RuleBook: one entry per set of vocabularies, so conditions compile once
    assert merged_vocabulary([m.vocabulary for m in reordered], book) is v
    assert merged_vocabulary([m.vocabulary for m in reordered], RuleBook()) is not v
    specs = build_specs(scenario, reordered, book)
    assert all(s.vocabulary is v for s in specs)
    res = run_scenario(scenario, modules=reordered)
    assert res.to_json()["commitments"][0]["outcome"] == "done"
