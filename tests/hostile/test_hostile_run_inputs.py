"""``--resume`` refuses when any input file changed, naming it.

Before: a resume after editing the scenario file (or a behaviour's import) ran the
remaining trials on the new inputs and mixed them with the old results, silently."""

from __future__ import annotations

import shutil
from pathlib import Path

from hostile_run_helpers import ROOT, run_json

SCENARIO = ROOT / "scenarios" / "ch8_aimandpass.toml"


def test_resume_refuses_a_changed_scenario_file(tmp_path: Path) -> None:
    shutil.copy(SCENARIO, tmp_path / "aim.toml")
    exp = tmp_path / "exp.toml"
    exp.write_text(
        'name = "aim"\ntitle = "aim"\nkind = "aim_and_pass"\ntrials = 2\n'
        '[params]\nscenario = "aim.toml"\n"set.duration" = 2.0\n'
    )
    out = tmp_path / "out"
    code, payload = run_json("experiment", str(exp), "--out", str(out), "--no-progress")
    assert code in (0, 1) and payload["complete"], payload
    # unchanged: resume is fine (nothing to run)
    code, payload = run_json("experiment", str(exp), "--out", str(out), "--resume", "--no-progress")
    assert code in (0, 1) and payload["ran"] == 0, payload
    scenario = tmp_path / "aim.toml"
    scenario.write_text(scenario.read_text().replace("seed", "# edited\nseed", 1))
    code, payload = run_json("experiment", str(exp), "--out", str(out), "--resume", "--no-progress")
    assert code == 2, payload
    message = payload["error"]["message"]
    assert "input files changed" in message and str(scenario.resolve()) in message


def test_resume_refuses_a_changed_behaviour_import(tmp_path: Path) -> None:
    for name in ("pass.rb", "integrated_pass.rb"):
        shutil.copy(ROOT / "behaviours" / name, tmp_path / name)
    exp = tmp_path / "exp.toml"
    # pass_protocol runs the 'pass' commitment; integrated_pass.rb imports pass.rb
    exp.write_text(
        'name = "imp"\ntitle = "imp"\nkind = "pass_protocol"\ntrials = 4\n'
        '[behaviours]\npass = "integrated_pass.rb"\n'
    )
    out = tmp_path / "out"
    code, payload = run_json("experiment", str(exp), "--out", str(out), "--no-progress")
    assert code in (0, 1) and payload["complete"], payload
    imported = tmp_path / "pass.rb"
    imported.write_text(imported.read_text() + "\n# a comment changes no IR, but the file\n")
    code, payload = run_json("experiment", str(exp), "--out", str(out), "--resume", "--no-progress")
    assert code == 2, payload
    assert "input files changed" in payload["error"]["message"]
    assert "pass.rb" in payload["error"]["message"]
