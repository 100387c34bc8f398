"""Bad scenario files and overrides: a clear message naming the key, exit 2, no traceback."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from scenario_files import run_cli, scenario_problems, write_scenario

from runtime.field.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]
GOOD = """
name = "t"
behaviours = []
[[robots]]
id = "r"
player_role = "attacker"
pose = [0.0, 0.0, "90deg"]
"""


def test_good_scenario_loads_with_units(tmp_path):
    sc = load_scenario(write_scenario(tmp_path, GOOD + '\n[noise]\npose_sigma = "5cm"\n'))
    assert sc.robots[0].pose[2] == pytest.approx(1.5708, abs=1e-4)
    assert sc.noise.pose_sigma == pytest.approx(0.05)


@pytest.mark.parametrize(
    "extra,key,words",
    [
        ('colour = "red"\n', "colour", "unknown key"),
        ('duration = "long"\n', "duration", "time"),
        ('duration = "3m"\n', "duration", "not a time unit"),
        ("[radio]\nloss = 1.5\n", "radio.loss", "less than or equal"),
        ('[noise]\nvelocity_method = "NA"\n', "noise.velocity_method", "unknown key"),
        ('[estimation]\nmethod = "median"\n', "estimation.method", "NA"),
    ],
)
def test_bad_value_names_the_key(tmp_path, extra, key, words):
    problems = scenario_problems(tmp_path, extra + GOOD)
    assert any(k == key and words in m for k, m in problems), problems


def test_robot_off_the_field_is_named(tmp_path):
    problems = scenario_problems(tmp_path, GOOD.replace("[0.0, 0.0,", "[7.0, 0.0,"))
    assert any("off the field" in m and "(r)" in m for _, m in problems)


def test_missing_behaviour_file_is_named(tmp_path):
    problems = scenario_problems(
        tmp_path, GOOD.replace("behaviours = []", 'behaviours = ["nope.rb"]')
    )
    assert problems[0][0] == "behaviours[0]" and "not found" in problems[0][1]


def test_overrides_are_validated_like_the_file(tmp_path):
    assert scenario_problems(tmp_path, GOOD, ["radio.loss=2"])[0][0] == "radio.loss"
    assert scenario_problems(tmp_path, GOOD, ["robots.r.pose=[9, 0, 0]"])
    assert scenario_problems(tmp_path, GOOD, ["robots.zz.pose=[0, 0, 0]"])[0][0] == "robots.zz"
    assert scenario_problems(tmp_path, GOOD, ["noiseenabled"])[0][0] == "--set"
    sc = load_scenario(write_scenario(tmp_path, GOOD), ["radio.loss=0.3", "robots.r.team=red"])
    assert sc.radio.loss == 0.3 and sc.robots[0].team == "red"


def test_not_toml(tmp_path):
    problems = scenario_problems(tmp_path, "name = \n")
    assert "TOML" in problems[0][1]


def test_cli_bad_scenario_exits_2_without_traceback(tmp_path):
    p = write_scenario(tmp_path, "colour = 1\n" + GOOD)
    r = run_cli(str(p))
    assert r.returncode == 2
    assert "colour: unknown key" in r.stderr and "Traceback" not in r.stderr
    r = run_cli(str(p), "--output-format", "json")
    assert r.returncode == 2
    doc = json.loads(r.stdout)
    assert doc["ok"] is False and doc["error"]["problems"][0]["key"] == "colour"


def test_cli_missing_file_exits_2(tmp_path):
    r = run_cli(str(tmp_path / "absent.toml"))
    assert r.returncode == 2 and "cannot read scenario" in r.stderr


def test_cli_behaviour_with_errors_exits_1(tmp_path):
    (tmp_path / "bad.rb").write_text("behaviour broken {\n  roles a\n", encoding="utf-8")
    p = write_scenario(tmp_path, GOOD.replace("behaviours = []", 'behaviours = ["bad.rb"]'))
    r = run_cli(str(p))
    assert r.returncode == 1 and "error[" in r.stderr


def test_cli_run_writes_outputs_and_json_summary(tmp_path):
    out = {k: tmp_path / f"run.{k}" for k in ("png", "html", "jsonl")}
    r = run_cli(
        "scenarios/ch8_intercept.toml",
        "--seed",
        "2",
        "--plot",
        str(out["png"]),
        "--replay",
        str(out["html"]),
        "--trace",
        str(out["jsonl"]),
        "--output-format",
        "json",
    )
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["ok"] and doc["seed"] == 2 and doc["stopped_by"] in ("primitive_end", "out")
    assert out["png"].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    page = out["html"].read_text(encoding="utf-8")
    assert "<canvas" in page and "http" not in page.split("<script>")[1]  # self-contained
    lines = out["jsonl"].read_text(encoding="utf-8").splitlines()
    assert json.loads(lines[0])["trace"] == "relbeh" and len(lines) == doc["ticks"] + 1


def test_cli_text_summary_lists_commitments_changes_radio_and_ball(tmp_path):
    r = run_cli("scenarios/pass.toml", "--until", "8")
    assert r.returncode == 0, r.stderr
    for words in ("commitment pass", "state changes:", "radio:", "ball events:", "kicked"):
        assert words in r.stdout


def test_same_seed_same_trace_across_processes_and_hash_seeds(tmp_path):
    code = "from relbeh_cli import main; main()"
    outs = []
    for h in ("1", "2"):
        trace = tmp_path / f"t{h}.jsonl"
        env = {**__import__("os").environ, "PYTHONHASHSEED": h}
        r = subprocess.run(
            [
                sys.executable,
                "-c",
                code,
                "run",
                "scenarios/integrated_pass.toml",
                "--seed",
                "5",
                "--until",
                "3",
                "--trace",
                str(trace),
            ],
            capture_output=True,
            text=True,
            cwd=ROOT,
            timeout=120,
            env=env,
        )
        assert r.returncode == 0, r.stderr
        outs.append(trace.read_bytes())
    assert outs[0] == outs[1]
