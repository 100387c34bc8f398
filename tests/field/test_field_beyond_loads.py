"""The field provides everything the shipped behaviours beyond the thesis name (issue
16's softPass, receive and pass_target_direct): the load-time needs check of a field
scenario (issue 14) accepts them, so ``relbeh run`` can play them."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("behaviour", ["pass_beyond", "integrated_pass_beyond"])
def test_the_field_runs_the_behaviours_beyond_the_thesis(behaviour):
    files = json.dumps([f"../behaviours/{behaviour}.rb", "../behaviours/soccer_policies.rb"])
    scenario = "integrated_pass" if behaviour.startswith("integrated") else "pass"
    cli = [sys.executable, "-c", "from relbeh_cli import main; main()"]
    args = ["run", f"scenarios/{scenario}.toml", "--set", f"behaviours={files}", "--until", "1"]
    res = subprocess.run(
        [*cli, *args, "--output-format", "json"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
    )
    assert res.returncode == 0, res.stdout + res.stderr
    assert json.loads(res.stdout)["ok"] is True
