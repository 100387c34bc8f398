"""`relbeh team --transport sim`: the deployment's code (nodes, wire, the world process's
pipeline) on the simulated radio in one process, on simulated time (issue 14 §3:
"the simulated radio in-process" behind the transport interface)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from relbeh_cli.cmd_team import _team, _team_sim
from relbeh_cli.common import OutputFormat
from runtime.trace import read_trace

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
PASS = ROOT / "scenarios" / "pass.toml"
FAST = HERE / "firsthome_fast.toml"
TIMEOUT, PERIOD = 1.5, 0.1  # firsthome.rb's contact.timeout, the decision period


def sim(
    capsys, scenario: Path, *overrides: str, trace: Path | None = None, mcap: Path | None = None
) -> tuple[int, dict]:
    code = _team_sim(scenario, trace, mcap, None, tuple(overrides), None, OutputFormat.json)
    return code, json.loads(capsys.readouterr().out)


def test_the_pass_on_the_simulated_radio_succeeds_and_repeats_byte_for_byte(capsys, tmp_path):
    a, b = tmp_path / "a.jsonl", tmp_path / "b.jsonl"
    code, j = sim(capsys, PASS, "noise.enabled=false", trace=a)
    assert code == 0 and j["transport"] == "sim"
    [c] = j["commitments"]
    assert {r: v["outcome"] for r, v in c["robots"].items()} == {
        "defender": "done",
        "attacker": "done",
    }
    assert j["world"]["first_capture"]["robot"] == "attacker"
    assert j["radio"]["defender"]["sent"] > 0
    sim(capsys, PASS, "noise.enabled=false", trace=b)
    assert a.read_bytes() == b.read_bytes()
    header, _ = read_trace(a)
    assert header["meta"]["transport"] == "sim"


def test_a_crash_on_the_simulated_radio_ends_the_partner_within_timeout_plus_a_period(capsys):
    code, j = sim(capsys, FAST, 'radio.crash=[{robot="agent2", at=0.7}]')
    assert code == 0
    [c] = [c for c in j["commitments"] if c["outcome"] != "none"]
    a1 = c["robots"]["agent1"]
    assert (a1["outcome"], a1["reason"]) == ("failed", "lost_contact")
    assert a1["t"] - 0.7 <= TIMEOUT + PERIOD + 1e-9  # simulated time: no slack


def test_burst_loss_runs_on_the_simulated_radio_and_is_refused_across_processes(capsys):
    burst = "radio.burst={mean_good=1.0, mean_bad=0.5}"
    code, j = sim(capsys, FAST, burst)
    assert code == 0
    assert sum(r["lost"] for r in j["radio"].values()) > 0
    code = _team(FAST, None, None, None, (burst,), None, OutputFormat.json)
    err = json.loads(capsys.readouterr().out)
    assert code == 2 and "burst loss" in json.dumps(err)


@pytest.mark.parametrize("name", ["udp", "x" * 500, "zenoh\n"])
def test_an_unknown_transport_is_a_usage_error(name, capsys):
    from relbeh_cli import main

    with pytest.raises(SystemExit) as exit_:
        main(["team", str(FAST), "--transport", name, "--output-format", "json"])
    out = capsys.readouterr().out
    assert exit_.value.code == 2
    j = json.loads(out)
    assert j["ok"] is False and "not a transport" in json.dumps(j)
    assert len(out) < 400  # the name is cut, never echoed whole


def test_team_mcap_converts_back_to_the_merged_trace_and_holds_both_halves(capsys, tmp_path):
    from mcap.reader import make_reader

    trace, log, back = tmp_path / "t.jsonl", tmp_path / "t.mcap", tmp_path / "back.jsonl"
    code, j = sim(capsys, PASS, "noise.enabled=false", trace=trace, mcap=log)
    assert code == 0 and j["mcap"] == str(log)
    # a robot stops before the other: the merged trace has ticks with one robot's row
    lens = {len(json.loads(line)["robots"]) for line in trace.read_text().splitlines()[1:]}
    assert lens == {1, 2}
    from relbeh_cli.cmd_trace import TraceFormat, _convert

    assert _convert(log, back, TraceFormat.jsonl, OutputFormat.json) == 0
    capsys.readouterr()
    assert back.read_bytes() == trace.read_bytes()
    with open(log, "rb") as fh:
        bbs = [
            json.loads(m.data)
            for _s, c, m in make_reader(fh).iter_messages(topics=["/robots/attacker/blackboard"])
        ]
    # the world's entries (sensing) and the robot's own (its commitment), in one message
    assert any(
        b["entries"].get("current.commitment", [None])[0] == "pass"
        and "self.position" in b["entries"]
        for b in bbs
    )


@pytest.mark.parametrize("where", ["scenario", "directory"])
def test_team_refuses_to_write_its_log_over_its_scenario_or_a_directory(where, capsys, tmp_path):
    from relbeh_cli import main

    scenario = tmp_path / "s.toml"
    scenario.write_bytes(
        FAST.read_bytes().replace(b"../../behaviours", str(ROOT / "behaviours").encode())
    )
    target = scenario if where == "scenario" else tmp_path
    before = scenario.read_bytes()
    for flag in ("--mcap", "--trace"):
        with pytest.raises(SystemExit) as exit_:
            main(["team", str(scenario), "--transport", "sim", flag, str(target),
                  "--output-format", "json"])  # fmt: skip
        j = json.loads(capsys.readouterr().out)
        assert exit_.value.code == 2 and j["ok"] is False and "cannot write" in json.dumps(j)
    assert scenario.read_bytes() == before
