"""Scripted scenarios in TOML: any vocabulary runs with `relbeh run`, and a world that
lacks what a behaviour needs refuses it at load time (exit 2, listing the names)."""

from __future__ import annotations

import json
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from runtime.scenario import ScenarioError
from runtime.trace import read_trace

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent

LIFT = f"""
name = "lift"
world = "scripted"
behaviours = ["{HERE / "lift.rb"}"]
duration = 10.0
seed = 3

[stop]
after = 0.5

[plans.idle]
[plans.hold]

[[robots]]
id = "a"
player_role = "porter"
sensed = {{ "box.seen" = false }}
[[robots.at]]
t = 0.5
set = {{ "box.seen" = true }}
[robots.plans.lift]
duration = {{ uniform = [1.0, 2.0] }}
on_success = {{ "self.holding" = true }}

[[robots]]
id = "b"
player_role = "porter"
[robots.plans.lift]
duration = 1.5
on_success = {{ "self.holding" = true }}
"""


def relbeh(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", "from relbeh_cli import main; main()", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=120,
    )


class _Done:
    def __init__(self, returncode: int, stdout: str, stderr: str) -> None:
        self.returncode, self.stdout, self.stderr = returncode, stdout, stderr


def cli(capsys, *args: str) -> _Done:
    """``relbeh ARGS`` in this process (no interpreter start-up): exit code and output."""
    from relbeh_cli import main

    capsys.readouterr()
    with pytest.raises(SystemExit) as exc:
        main(list(args))
    out = capsys.readouterr()
    return _Done(exc.value.code, out.out, out.err)


def write(tmp_path: Path, text: str, name: str = "s.toml") -> Path:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def run_json(path: Path, *extra: str) -> dict:
    from relbeh_cli.cmd_run import run_file

    return run_file(path, None, tuple(extra)).to_json()


def test_a_behaviour_in_its_own_vocabulary_runs_to_done(tmp_path):
    j = run_json(write(tmp_path, LIFT))
    assert j["world"] == "scripted"
    [c] = j["commitments"]
    assert c["outcome"] == "done"
    assert {r["reason"] for r in c["robots"].values()} == {"both_ended"}
    # the plan's effect reached the sensed values the done rule reads
    assert j["outcome"]["sensed"]["a"]["self.holding"] is True


def test_a_plan_that_fails_ends_the_commitment_failed(tmp_path):
    text = LIFT.replace("duration = 1.5\n", "duration = 0.2\nsuccess = 0.0\n")
    [c] = run_json(write(tmp_path, text))["commitments"]
    assert c["outcome"] == "failed"


def test_an_event_changes_what_another_robot_senses(tmp_path):
    # b never sees the box itself; a's successful lift makes b sense `holding` 0.3 s on
    text = LIFT.replace(
        '[[robots]]\nid = "b"\nplayer_role = "porter"\n',
        '[[robots]]\nid = "b"\nplayer_role = "porter"\n',
    ).replace(
        'on_success = { "self.holding" = true }\n\n[[robots]]',
        'on_success = {}\n[[robots.on]]\nevent = "success:lift"\nafter = 0.3\n'
        'set = { "self.holding" = true }\n\n[[robots]]',
    )
    j = run_json(write(tmp_path, text))
    assert j["commitments"][0]["outcome"] == "done"


def test_the_radio_section_and_its_faults_apply(tmp_path):
    text = LIFT + '\n[[radio.crash]]\nrobot = "b"\nat = 1.0\n'
    [c] = run_json(write(tmp_path, text))["commitments"]
    assert c["robots"]["a"]["reason"] == "lost_contact"


def test_same_seed_same_trace_bytes_and_a_different_seed_differs(tmp_path):
    p = write(tmp_path, LIFT)
    outs = []
    for seed in ("3", "3", "4"):
        t = tmp_path / f"t{len(outs)}.jsonl"
        r = relbeh("run", str(p), "--seed", seed, "--trace", str(t))
        assert r.returncode == 0, r.stderr
        outs.append(t.read_bytes())
    assert outs[0] == outs[1] != outs[2]
    header, records = read_trace(tmp_path / "t0.jsonl")
    assert header["meta"]["world"] == "scripted"
    assert any(r["robots"][0]["primitive"] == "lift" for r in records)


def test_run_writes_the_timeline_png_and_the_replay_page(tmp_path, capsys):
    p = write(tmp_path, LIFT.replace('id = "b"', 'id = "b<i>"'))
    png, page = tmp_path / "t.png", tmp_path / "r.html"
    r = relbeh("run", str(p), "--plot", str(png), "--replay", str(page), "--output-format", "json")
    assert r.returncode == 0, r.stderr
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    html = page.read_text()
    assert "b&lt;i&gt;" in html and "<i>" not in html.split("<script>")[0].replace("<input", "")
    assert json.loads(r.stdout)["files"]["plot"] == str(png)


def test_the_shipped_firsthome_scripted_scenario_completes():
    j = run_json(ROOT / "scenarios" / "firsthome_scripted.toml")
    [c] = j["commitments"]
    assert c["commitment"] == "firsthome" and c["outcome"] == "done"


SHIPPED = sorted(
    p
    for p in (ROOT / "scenarios").glob("*.toml")
    if tomllib.loads(p.read_text(encoding="utf-8")).get("world", "field") != "field"
)


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_every_shipped_scenario_without_a_field_stops_by_its_rule_deterministically(path):
    from relbeh_cli.cmd_run import prepare_any

    kind, sc, modules, _ = prepare_any(path)
    a, b = (kind.run(sc, 5, modules=modules).to_json() for _ in range(2))
    assert a == b
    assert a["stopped_by"] in sc.stop.on and a["ticks"] <= round(sc.duration * sc.decision_rate)


@pytest.mark.parametrize(
    ("edit", "expect"),
    [
        (lambda t: t.replace("[plans.hold]\n", ""), "provides no primitives: hold"),
        (lambda t: t.replace('"box.seen" = false', '"box.sen" = false'), "did you mean 'box.seen'"),
        (lambda t: t.replace("[plans.idle]", "[plans.idel]"), "no primitive 'idel'"),
        (lambda t: t.replace("duration = 1.5", 'duration = "nan s"'), "duration"),
        (lambda t: t.replace("duration = 1.5", "duration = 1e99"), "duration"),
        (lambda t: t.replace('world = "scripted"', 'world = "scriptd"'), "did you mean 'scripted'"),
        (lambda t: t.replace("[plans.idle]", '[plans.idle]\nprimitive = "nope"'), "nope"),
        (lambda t: t.replace("t = 0.5", "t = -1"), "robots[0].at[0].t"),
    ],
)
def test_bad_scripted_scenarios_are_refused_with_exit_2(tmp_path, capsys, edit, expect):
    r = cli(capsys, "run", str(write(tmp_path, edit(LIFT))))
    assert r.returncode == 2, r.stdout + r.stderr
    assert expect in r.stderr
    assert "Traceback" not in r.stderr


def test_the_field_refuses_a_behaviour_it_cannot_run_listing_what_it_lacks(tmp_path, capsys):
    field = f"""
name = "lift_on_field"
behaviours = ["{HERE / "lift.rb"}"]
[[robots]]
id = "a"
player_role = "porter"
pose = [0, 0, 0]
[[robots]]
id = "b"
player_role = "porter"
pose = [1, 0, 0]
"""
    r = cli(capsys, "run", str(write(tmp_path, field)), "--output-format", "json")
    assert r.returncode == 2
    problems = [p["message"] for p in json.loads(r.stdout)["error"]["problems"]]
    text = " ".join(problems)
    assert "the field world provides no primitives: lift (in commitment lift_box), hold" in text
    assert "idle (in policy porter)" in text
    assert "sensed keys: box.seen" in text and "self.holding" in text


def test_prepare_raises_for_the_field_refusal(tmp_path):
    from relbeh_cli.cmd_run import prepare

    with pytest.raises(ScenarioError):
        prepare(
            write(
                tmp_path,
                f'name = "x"\nbehaviours = ["{HERE / "lift.rb"}"]\n'
                '[[robots]]\nid = "a"\nplayer_role = "porter"\npose = [0, 0, 0]\n',
            )
        )


def test_relbeh_experiment_runs_a_scripted_scenario_as_a_trial_kind(tmp_path, capsys):
    out = tmp_path / "out"
    r = cli(
        capsys,
        "experiment",
        str(ROOT / "experiments" / "firsthome_scripted.toml"),
        "-n",
        "4",
        "--serial",
        "--no-progress",
        "--no-report",
        "-o",
        str(out),
        "--output-format",
        "json",
    )
    assert r.returncode == 0, r.stderr
    import csv

    rows = list(csv.DictReader((out / "results.csv").open()))
    assert len(rows) == 8 and all(row["status"] == "ok" for row in rows)
    lossless = [row for row in rows if float(row["param.set.radio.loss"]) == 0.0]
    assert len(lossless) == 4 and all(row["success"] == "true" for row in lossless)


def test_the_scripted_trial_kind_refuses_a_field_scenario():
    from runtime.sweep.kinds.scripted import trial

    with pytest.raises(ValueError, match="field scenario"):
        trial({"scenario": "scenarios/pass.toml"}, 0)
