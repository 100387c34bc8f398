"""Radio faults in scenario files: ``[radio.burst]``, ``[[radio.partition]]`` and
``[[radio.crash]]`` are validated with the key named, reach the engine's Radio, and do
to the run what they say (no copy crosses a partition, a crashed robot sends nothing).

Every run is capped: ``until=`` a few simulated seconds, or the scenario's stop rule
under its 20 s duration.
"""

from __future__ import annotations

import io
import json
from collections import namedtuple
from pathlib import Path

import numpy as np
import pytest
from scenario_files import run_cli, scenario_problems, write_scenario

from relbeh_cli.cmd_run import prepare
from runtime.field.run import radio_config, run_scenario
from runtime.field.scenario import load_scenario
from runtime.radio import Radio
from runtime.trace import TraceWriter

ROOT = Path(__file__).resolve().parents[2]
DROPOUT = ROOT / "scenarios" / "pass_dropout.toml"
CAP = 8.0  # simulated seconds for the runs that switch the stop rule off

TWO = """
name = "t"
behaviours = []
[[robots]]
id = "a"
player_role = "attacker"
pose = [0.0, 0.0, "90deg"]
[[robots]]
id = "b"
player_role = "defender"
pose = [1.0, 0.0, "90deg"]
"""

FAULTS = """
[radio.burst]
mean_good = "4s"
mean_bad = "500ms"
loss = 0.8

[[radio.partition]]
from = 1.0
until = "3s"
groups = [["a"], ["b"]]

[[radio.crash]]
robot = "b"
at = 5
kind = "silent"
until = 6

[[radio.crash]]
robot = "a"
at = "7s"
"""


@pytest.fixture(scope="module")
def dropout():
    scenario, modules, _ = prepare(DROPOUT)
    return scenario, modules


def _records(scenario, modules, overrides=(), until=CAP, seed=None):
    recs = []
    res = run_scenario(
        scenario, seed, ["stop.on=[]", *overrides], modules=modules, trace=recs.append, until=until
    )
    assert res.summary.ticks <= round(until * scenario.decision_rate)  # the cap
    return res, recs


# --------------------------------------------------------------------------- parsing


def test_every_fault_key_is_parsed_with_units(tmp_path):
    r = load_scenario(write_scenario(tmp_path, TWO + FAULTS)).radio
    assert (r.burst.mean_good, r.burst.mean_bad, r.burst.loss) == pytest.approx((4.0, 0.5, 0.8))
    (p,) = r.partition
    assert (p.start, p.until, p.groups) == (1.0, 3.0, (("a",), ("b",)))
    silent, crashed = r.crash
    assert (silent.robot, silent.at, silent.kind, silent.until) == ("b", 5.0, "silent", 6.0)
    assert (crashed.robot, crashed.at, crashed.kind, crashed.until) == ("a", 7.0, "crashed", None)


def test_the_faults_reach_the_radio_config(tmp_path):
    cfg = radio_config(load_scenario(write_scenario(tmp_path, TWO + FAULTS)))
    assert (cfg.burst.mean_good, cfg.burst.mean_bad, cfg.burst.loss) == pytest.approx(
        (4.0, 0.5, 0.8)
    )
    (p,) = cfg.partitions
    assert (p.start, p.end, p.groups) == (1.0, 3.0, (("a",), ("b",)))
    silent, crashed = cfg.crashes
    assert silent.robot == "b" and silent.silent and not silent.deaf and silent.until == 6.0
    assert crashed.robot == "a" and crashed.crash and crashed.until is None


def test_a_scenario_without_faults_has_none(tmp_path):
    cfg = radio_config(load_scenario(write_scenario(tmp_path, TWO)))
    assert cfg.burst is None and cfg.partitions == () and cfg.crashes == ()


def test_overrides_set_the_scalar_fault_keys(tmp_path):
    sc = load_scenario(
        write_scenario(tmp_path, TWO + FAULTS),
        [
            "radio.partition.0.until=4.5",
            'radio.partition.0.from="2s"',
            "radio.burst.loss=0.25",
            'radio.crash.0.kind="deaf"',
            "radio.crash.1.until=9",
        ],
    )
    cfg = radio_config(sc)
    assert (cfg.partitions[0].start, cfg.partitions[0].end) == (2.0, 4.5)
    assert cfg.burst.loss == 0.25
    assert cfg.crashes[0].deaf and not cfg.crashes[0].silent
    assert cfg.crashes[1].until == 9.0


def test_overrides_can_add_or_clear_fault_tables(tmp_path):
    added = load_scenario(
        write_scenario(tmp_path, TWO),
        [
            "radio.burst.mean_bad=2",
            'radio.crash=[{robot="a", at=1.5, kind="deaf"}]',
            'radio.partition=[{from=0, until=1, groups=[["a"]]}]',
        ],
    )
    assert added.radio.burst.mean_bad == 2.0 and added.radio.burst.loss == 1.0  # defaults
    assert added.radio.crash[0].kind == "deaf" and added.radio.partition[0].until == 1.0
    cleared = load_scenario(write_scenario(tmp_path, TWO + FAULTS), ["radio.crash=[]"])
    assert cleared.radio.crash == ()


# --------------------------------------------------------------------------- validation


@pytest.mark.parametrize(
    "extra,key,words",
    [
        # times >= 0, until after from / at
        ("[[radio.partition]]\nfrom = -1\nuntil = 2\ngroups = [['a']]\n", "radio.partition[0].from", "greater than or equal to 0"),
        ("[[radio.partition]]\nfrom = 2\nuntil = 2\ngroups = [['a']]\n", "radio.partition[0].until", "after from"),
        ("[[radio.partition]]\nfrom = 3\nuntil = 1\ngroups = [['a']]\n", "radio.partition[0].until", "after from"),
        ("[[radio.partition]]\nfrom = '1min'\nuntil = 2\ngroups = [['a']]\n", "radio.partition[0].from", "not a time unit"),
        ("[[radio.crash]]\nrobot = 'a'\nat = -0.5\n", "radio.crash[0].at", "greater than or equal to 0"),
        ("[[radio.crash]]\nrobot = 'a'\nat = 2\nuntil = 1\n", "radio.crash[0].until", "after at"),
        # robots must exist; groups well formed
        ("[[radio.partition]]\nfrom = 1\nuntil = 2\ngroups = [['a'], ['zz']]\n", "radio.partition[0].groups[1]", "names no robot: 'zz'"),
        ("[[radio.crash]]\nrobot = 'zz'\nat = 1\n", "radio.crash[0].robot", "names no robot: 'zz'"),
        ("[[radio.partition]]\nfrom = 1\nuntil = 2\ngroups = [['a', 'b']]\n", "radio.partition[0].groups", "splits nobody"),
        ("[[radio.partition]]\nfrom = 1\nuntil = 2\ngroups = [['a'], ['b', 'a']]\n", "radio.partition[0].groups[1]", "one group only: a"),
        ("[[radio.partition]]\nfrom = 1\nuntil = 2\ngroups = []\n", "radio.partition[0].groups", "at least one group"),
        ("[[radio.partition]]\nfrom = 1\nuntil = 2\ngroups = [[]]\n", "radio.partition[0].groups[0]", "at least one robot"),
        ("[[radio.partition]]\nfrom = 1\ngroups = [['a']]\n", "radio.partition[0].until", "Field required"),
        ("[[radio.partition]]\nstart = 1\nuntil = 2\ngroups = [['a']]\n", "radio.partition[0].start", "unknown key"),
        # kinds and probabilities
        ("[[radio.crash]]\nrobot = 'a'\nat = 1\nkind = 'dead'\n", "radio.crash[0].kind", "'crashed', 'silent' or 'deaf'"),
        ("[radio.burst]\nloss = 1.5\n", "radio.burst.loss", "less than or equal to 1"),
        ("[radio.burst]\nloss = -0.1\n", "radio.burst.loss", "greater than or equal to 0"),
        ("[radio.burst]\nmean_bad = 0\n", "radio.burst.mean_bad", "greater than 0"),
        ("[radio.burst]\nmean_good = '-1s'\n", "radio.burst.mean_good", "greater than 0"),
        ("[radio.burst]\nrate = 2\n", "radio.burst.rate", "unknown key"),
    ],
)  # fmt: skip
def test_bad_fault_names_the_key(tmp_path, extra, key, words):
    problems = scenario_problems(tmp_path, TWO + extra)
    assert any(k == key and words in m for k, m in problems), problems


@pytest.mark.parametrize(
    "override,key,words",
    [
        ("radio.partition.0.until=0.5", "radio.partition[0].until", "after from"),
        ("radio.partition.0.from=-2", "radio.partition[0].from", "greater than or equal to 0"),
        ('radio.partition.0.groups=[["a"], ["q"]]', "radio.partition[0].groups[1]", "names no robot"),
        ('radio.crash.0.robot="q"', "radio.crash[0].robot", "names no robot: 'q'"),
        ("radio.crash.0.until=4", "radio.crash[0].until", "after at"),
        ('radio.crash.1.kind="asleep"', "radio.crash[1].kind", "'crashed', 'silent' or 'deaf'"),
        ("radio.burst.loss=2", "radio.burst.loss", "less than or equal to 1"),
        ("radio.burst.mean_good=0", "radio.burst.mean_good", "greater than 0"),
        ("radio.partition.5.until=2", "radio.partition.5", "no such entry (an index from 0 to 0)"),
        ("radio.crash.x.at=2", "radio.crash.x", "no such entry"),
    ],
)  # fmt: skip
def test_overrides_of_fault_keys_are_validated_like_the_file(tmp_path, override, key, words):
    problems = scenario_problems(tmp_path, TWO + FAULTS, [override])
    assert any(k == key and words in m for k, m in problems), problems


def test_cli_bad_fault_exits_2_naming_the_key_without_traceback(tmp_path):
    p = write_scenario(tmp_path, TWO + FAULTS)
    r = run_cli(str(p), "--set", 'radio.crash.0.robot="nobody"')
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "radio.crash[0].robot: names no robot: 'nobody'" in r.stderr
    r = run_cli(str(p), "--set", "radio.partition.0.until=0", "--output-format", "json")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    problems = json.loads(r.stdout)["error"]["problems"]
    assert (
        problems[0]["key"] == "radio.partition[0].until" and "after from" in problems[0]["message"]
    )


# --------------------------------------------------------------------------- behaviour


def test_no_copy_crosses_the_partition_window(dropout):
    scenario, modules = dropout
    (p,) = scenario.radio.partition
    late = scenario.radio.latency[1]  # a copy sent just before the window lands this late
    _, recs = _records(scenario, modules)
    inside = [rec for rec in recs if p.start <= rec.t < p.until]
    assert inside and sum(r.sent for rec in inside for r in rec.robots) > 10
    for rec in inside:
        for r in rec.robots:  # two robots: one copy per transmission, and every one lost
            assert r.lost == r.sent, (rec.t, r)
    for rec in recs:
        if p.start + late <= rec.t < p.until:
            assert all(r.delivered == 0 for r in rec.robots), rec.t
    before = [r for rec in recs if rec.t < p.start for r in rec.robots]
    assert sum(r.delivered for r in before) > 0 and sum(r.lost for r in before) == 0
    after = [r for rec in recs if p.until + late <= rec.t for r in rec.robots]
    assert sum(r.delivered for r in after) > 0 and sum(r.lost for r in after) == 0


def test_partition_groups_split_only_across_groups(tmp_path):
    four = TWO + (
        '[[robots]]\nid = "c"\nplayer_role = "attacker"\npose = [2.0, 0.0, 0.0]\n'
        '[[robots]]\nid = "d"\nplayer_role = "attacker"\npose = [-2.0, 0.0, 0.0]\n'
        '[[radio.partition]]\nfrom = 1.0\nuntil = 2.0\ngroups = [["a", "b"], ["c"]]\n'
    )
    radio = Radio(radio_config(load_scenario(write_scenario(tmp_path, four))), dict.fromkeys("abcd", "blue"), np.random.default_rng(0))  # fmt: skip
    msg = namedtuple("msg", "sender")
    heard: dict[str, set[str]] = {}
    for now in (0.5, 1.5, 2.5):  # before, inside, after the window
        radio.begin_tick(now, 0.1)
        for r in "abcd":
            radio.send(r, None, msg(r), 10)
        radio.flush(now)
        radio.begin_tick(now + 0.3, 0.1)
        heard[str(now)] = {f"{m.sender}>{r}" for r in "abcd" for m in radio.deliver(r, now + 0.3)}
    everyone = {f"{s}>{r}" for s in "abcd" for r in "abcd" if s != r}
    assert heard["0.5"] == everyone and heard["2.5"] == everyone
    assert heard["1.5"] == {"a>b", "b>a"}  # c is in its own group, d in none: both alone


def test_a_crashed_robot_sends_nothing_after_at(dropout):
    scenario, modules = dropout
    at = 1.6
    crash = [f'radio.crash=[{{robot="attacker", at={at}}}]', "radio.partition=[]"]
    _, recs = _records(scenario, modules, crash)
    attacker = [(rec.t, rec.robot("attacker")) for rec in recs]
    assert sum(r.sent for t, r in attacker if t < at) > 0 and all(
        r.up for t, r in attacker if t < at
    )
    down = [r for t, r in attacker if t >= at - 1e-9]
    assert down and all(r.sent == 0 and r.delivered == 0 and not r.up for r in down)
    defender = [r for rec in recs if rec.t >= at for r in [rec.robot("defender")]]
    assert sum(r.lost for r in defender) > 0  # its copies to the crashed robot are lost


def test_a_crash_with_until_recovers(dropout):
    scenario, modules = dropout
    crash = ['radio.crash=[{robot="attacker", at=1.0, until=2.0}]', "radio.partition=[]"]
    _, recs = _records(scenario, modules, crash, until=5.0)
    state = {round(rec.t, 1): rec.robot("attacker") for rec in recs}
    assert not state[1.0].up and not state[1.9].up and state[2.0].up
    assert sum(state[t].sent for t in state if t >= 2.0) > 0


def test_a_silent_robot_is_heard_by_nobody_but_still_hears(dropout):
    scenario, modules = dropout
    at, late = 1.6, scenario.radio.latency[1]
    silent = [f'radio.crash=[{{robot="attacker", at={at}, kind="silent"}}]', "radio.partition=[]"]
    _, recs = _records(scenario, modules, silent)
    after = [rec for rec in recs if rec.t >= at]
    assert all(rec.robot("attacker").up for rec in after)  # it goes on deciding
    assert all(rec.robot("attacker").lost == rec.robot("attacker").sent for rec in after)
    assert sum(rec.robot("attacker").sent for rec in after) > 0
    assert all(rec.robot("defender").delivered == 0 for rec in after if rec.t >= at + late)
    assert sum(rec.robot("attacker").delivered for rec in after) > 0


def test_a_deaf_robot_hears_nothing_but_is_heard(dropout):
    scenario, modules = dropout
    at = 1.6
    deaf = [f'radio.crash=[{{robot="attacker", at={at}, kind="deaf"}}]', "radio.partition=[]"]
    _, recs = _records(scenario, modules, deaf)
    after = [rec for rec in recs if rec.t >= at]
    assert all(rec.robot("attacker").delivered == 0 for rec in after)
    assert sum(rec.robot("defender").lost for rec in after) > 0  # its copies to the deaf one
    assert sum(rec.robot("defender").delivered for rec in after) > 0  # the deaf one is heard


def test_burst_loss_reaches_the_radio(dropout):
    scenario, modules = dropout
    # bad from the first tick on (dt / mean_good = 1) and staying bad for ~1000 s
    always_bad = ["radio.partition=[]", "radio.burst.mean_good=0.1", "radio.burst.mean_bad=1000"]
    _, lossy = _records(scenario, modules, [*always_bad, "radio.burst.loss=1.0"], until=3.0)
    rows = [r for rec in lossy for r in rec.robots]
    assert sum(r.sent for r in rows) > 10
    assert sum(r.delivered for r in rows) == 0 and sum(r.lost for r in rows) == sum(r.sent for r in rows)  # fmt: skip
    _, harmless = _records(scenario, modules, [*always_bad, "radio.burst.loss=0.0"], until=3.0)
    rows = [r for rec in harmless for r in rec.robots]
    assert sum(r.lost for r in rows) == 0 and sum(r.delivered for r in rows) > 10


# --------------------------------------------------------------------------- the scenario


def test_dropout_scenario_loses_contact_and_fails_the_pass(dropout):
    scenario, modules = dropout
    for seed in (0, 1, 3):
        res = run_scenario(scenario, seed, modules=modules)
        assert res.summary.ticks <= round(scenario.duration * scenario.decision_rate)
        (c,) = res.to_json()["commitments"]
        assert c["outcome"] == "failed"
        assert {r["reason"] for r in c["robots"].values()} == {"lost_contact"}, seed
        assert res.to_json()["radio_faults"] == [
            {"kind": "partition", "from": 1.0, "until": 3.5, "groups": [["defender"], ["attacker"]]}
        ]


def test_a_short_dropout_keeps_contact(dropout):
    scenario, modules = dropout
    for seed in (0, 1, 3):  # 0.5 s dropout < contact.timeout 1.5 s
        res = run_scenario(scenario, seed, ["radio.partition.0.until=1.5"], modules=modules)
        reasons = {e["reason"] for e in res.ends}
        assert reasons and "lost_contact" not in reasons, (seed, reasons)


def test_dropout_scenario_same_seed_same_trace_bytes(dropout):
    scenario, modules = dropout

    def run(seed):
        buf = io.StringIO()
        res = run_scenario(scenario, seed, modules=modules, trace=TraceWriter(buf))
        return buf.getvalue(), res.events

    (trace_a, events_a), (trace_b, events_b) = run(4), run(4)
    assert trace_a == trace_b and len(trace_a.splitlines()) > 20 and events_a == events_b
    assert run(5)[1] != events_a  # another seed, another (noisy) kick


def test_cli_summary_names_the_fault_and_the_lost_contact():
    r = run_cli("scenarios/pass_dropout.toml")
    assert r.returncode == 0, r.stderr
    out = r.stdout
    assert "radio faults:" in out and "partition    1.0-3.5 s  defender | attacker" in out
    assert "lost_contact" in out and "commitment pass [defender#1]: failed" in out
    crashed = run_cli(
        "scenarios/pass_dropout.toml", "--set", 'radio.crash=[{robot="attacker", at=1.6}]'
    )
    assert crashed.returncode == 0 and "crashed      attacker from 1.6 s for good" in crashed.stdout


# --------------------------------------------------------------------------- experiments


EXPERIMENT = """
name = "dropout_window"
title = "The simple pass against the length of a radio dropout"
kind = "field_pass"
trials = 2
seed = 5

[params]
scenario = "scenarios/pass_dropout.toml"

[vary]
mode = "grid"
[vary.params]
"set.radio.partition.0.until" = [1.5, 3.5]
"""


def test_experiments_vary_the_partition_window_with_set_keys(tmp_path):
    import tomllib

    from relbeh_dsl.compiler import compile_file
    from runtime.sweep.kinds import get_kind
    from runtime.sweep.runner import run_experiment
    from runtime.sweep.spec import SpecError, parse_spec

    spec = parse_spec(tomllib.loads(EXPERIMENT))
    kind = get_kind(spec.kind)
    modules = {a: compile_file(ROOT / p).module for a, p in kind.behaviours.items()}
    res = run_experiment(spec, tmp_path / "out", executor="serial", modules=modules)
    assert res.errors == 0 and res.ran == 4
    rows = res.table.to_pylist()
    lost = {u: [r["lost_contact"] for r in rows if r["param.set.radio.partition.0.until"] == u] for u in (1.5, 3.5)}  # fmt: skip
    assert lost == {1.5: [False, False], 3.5: [True, True]}  # 0.5 s vs 2.5 s, timeout 1.5 s
    # a whole list of tables is not a scalar: experiments cannot add a partition
    table = {"from": 1.0, "until": 2.0, "groups": [["defender"], ["attacker"]]}
    with pytest.raises(SpecError):
        parse_spec(tomllib.loads(EXPERIMENT) | {"params": {"set.radio.partition": [table]}})
