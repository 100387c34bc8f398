"""Every number finite and bounded, every experiment checked before its first trial.

Before: ``--set physics.ball.mass=inf`` aborted the process in Chipmunk's C code (exit
134, no message); the same in a sweep was ``BrokenProcessPool`` and exit 3 on every
resume; inverted or NaN ``vary`` bounds and a mixed-type grid were exit 3; a bad
parameter became one error row per trial."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from hostile_run_helpers import ROOT, experiment, run, run_here

PASS = str(ROOT / "scenarios" / "pass.toml")


@pytest.mark.parametrize(
    ("args", "key"),
    [
        (["--set", "physics.ball.mass=inf"], "physics.ball.mass"),
        (["--set", "physics.ball.mass=nan"], "physics.ball.mass"),
        (["--set", "physics.ball.mass=1e300"], "physics.ball.mass"),
        (["--set", 'physics.robot.radius="1e9m"'], "physics.robot.radius"),
        (["--set", "robots.0.pose=[1e400, 0, 0]"], "robots[0].pose[0]"),
        (["--set", "radio.latency=[0.1, inf]"], "radio.latency[1]"),
        (["--set", "duration=1e308"], "duration"),
        (["--until", "1e308"], "--until"),
    ],
)
def test_run_refuses_non_finite_and_huge_numbers_naming_the_key(capsys, args, key) -> None:
    code, payload = run_here(capsys, "run", PASS, *args)
    assert code == 2, payload
    assert payload["ok"] is False
    text = json.dumps(payload)
    assert key in text, text


def test_the_process_survives_an_infinite_ball_mass() -> None:
    # in a fresh process: before, Chipmunk's C code aborted it (exit 134, no message)
    proc = run("run", PASS, "--set", "physics.ball.mass=inf")
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    assert "physics.ball.mass: Input should be a finite number" in proc.stderr


def test_ir_json_with_a_non_finite_number_is_refused(capsys, tmp_path: Path) -> None:
    code, payload = run_here(
        capsys, "compile", str(ROOT / "behaviours" / "pass.rb"), "-o", str(tmp_path / "pass.json")
    )
    assert code == 0, payload
    ir = json.loads((tmp_path / "pass.json").read_text())
    ir["commitments"][0]["params"]["contact_timeout"] = "__NAN__"
    (tmp_path / "pass.json").write_text(json.dumps(ir).replace('"__NAN__"', "NaN"))
    text = Path(PASS).read_text()
    scenario = tmp_path / "s.toml"
    lines = [ln for ln in text.splitlines() if not ln.startswith("behaviours")]
    scenario.write_text(
        'behaviours = ["pass.json", "'
        + str(ROOT / "behaviours" / "soccer_policies.rb")
        + '"]\n'
        + "\n".join(lines)
        + "\n"
    )
    code, payload = run_here(capsys, "run", str(scenario))
    assert code == 2, payload
    assert "contact_timeout" in json.dumps(payload) and "finite" in json.dumps(payload)


def test_more_robots_than_the_cap_is_refused(capsys, tmp_path: Path) -> None:
    robots = "".join(
        f'[[robots]]\nid = "r{i}"\nplayer_role = "attacker"\npose = [{-4 + (i % 80) * 0.1:.1f}, {-2 + (i // 80) * 0.5:.1f}, 0]\n'
        for i in range(65)
    )
    scenario = tmp_path / "many.toml"
    scenario.write_text('name = "many"\nduration = 1.0\n' + robots)
    code, payload = run_here(capsys, "run", str(scenario))
    assert code == 2, payload
    assert "robots" in json.dumps(payload) and "64" in json.dumps(payload)


HEAD = 'name = "bad"\ntitle = "bad"\nkind = "{kind}"\ntrials = {trials}\n'


@pytest.mark.parametrize(
    ("kind", "body", "needle"),
    [
        ("ball_velocity", "[params]\nduration = inf\n", "params.duration: must be a finite number"),
        ("ball_velocity", "[params]\nduration = 1e300\n", "params.duration: must lie within"),
        (
            "ball_velocity",
            '[vary]\nmode = "random"\nsamples = 3\n[vary.params]\nrobot_speed = {uniform = [1.0, 0.0]}\n',
            "vary.params.robot_speed.uniform: uniform bounds are inverted",
        ),
        (
            "ball_velocity",
            '[vary]\nmode = "random"\nsamples = 3\n[vary.params]\nrobot_speed = {uniform = [nan, 1.0]}\n',
            "vary.params.robot_speed.uniform.0: must be a finite number",
        ),
        (
            "ball_velocity",
            '[vary]\nmode = "random"\nsamples = 3\n[vary.params]\nwindow = {randint = [9, 2]}\n',
            "randint bounds are inverted",
        ),
        ("ball_velocity", '[vary.params]\nwindow = [3, "a"]\n', "mixes a number and a string"),
        (
            "ball_velocity",
            "[vary.params]\n"
            + "".join(f"p{i} = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]\n" for i in range(6)),
            "the grid has 1,000,000 points, more than the cap of 100,000",
        ),
        # semantic checks before the first trial: not one error row per trial
        ("ball_velocity", "[params]\nwindow = 1\n", "point 0: window: must be a whole number"),
        ("ball_velocity", '[params]\nwindow = "five"\n', "window: 'ball_velocity' takes a number"),
        ("pass_protocol", "[params]\nloss = 5.0\n", "loss: a probability must lie in [0, 1]"),
        (
            "pass_protocol",
            "[params]\nlatency_min = 0.5\nlatency_max = 0.1\n",
            "latency_min/latency_max",
        ),
        (
            "field_pass",
            '[vary.params]\n"set.physics.ball.mass" = [0.43, inf]\n',
            "must be a finite number",
        ),
        (
            "field_pass",
            '[vary.params]\n"set.physics.ball.mass" = [0.43, 1e9]\n',
            "point 1 (set.physics.ball.mass=1000000000.0): set.physics.ball.mass:",
        ),
        ("field_pass", '[params]\n"set.robots.nobody.player_role" = "attacker"\n', "no such robot"),
        ("field_pass", '[params]\nscenario = "nowhere.toml"\n', "scenario: no such file"),
    ],
)
def test_bad_experiments_exit_2_before_the_first_trial(
    capsys, tmp_path: Path, kind, body, needle
) -> None:
    path = experiment(tmp_path, HEAD.format(kind=kind, trials=1000) + body)
    out = tmp_path / "out"
    code, payload = run_here(capsys, "experiment", str(path), "--out", str(out), "--no-progress")
    assert code == 2, payload
    assert payload["ok"] is False
    assert any(needle in m for m in payload["error"]["messages"]), payload
    assert not (out / "manifest.json").exists(), "no trial may run"


def test_trials_times_points_is_capped(capsys, tmp_path: Path) -> None:
    path = experiment(
        tmp_path, HEAD.format(kind="ball_velocity", trials=10) + "[vary.params]\nwindow = [3, 4]\n"
    )
    code, payload = run_here(
        capsys, "experiment", str(path), "--trials", "9000000", "--no-progress"
    )
    assert code == 2, payload
    assert "more than the cap of 10,000,000" in json.dumps(payload)


@pytest.mark.parametrize("address", ["tcp://127.0.0.1:1", "tcp://[::1"])
def test_bad_dask_addresses_exit_2(capsys, tmp_path: Path, address: str) -> None:
    path = experiment(tmp_path, HEAD.format(kind="ball_velocity", trials=2))
    code, payload = run_here(
        capsys,
        "experiment",
        str(path),
        "--out",
        str(tmp_path / "o"),
        "--dask",
        address,
        "--no-progress",
    )
    assert code == 2, payload
    assert payload["ok"] is False and "Dask" in payload["error"]["message"]
    assert not (tmp_path / "o").exists(), "a run that never started leaves no folder"
