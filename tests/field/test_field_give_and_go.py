"""The give-and-go (issue 13) on the field: ``relbeh run`` plays the one-two of
scenarios/give_and_go.toml, both inner passes and the outer attack ending done (seed 1),
and its variant with the software beyond the thesis (pass_beyond.rb's pass)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
CLI = [sys.executable, "-c", "from relbeh_cli import main; main()"]


@pytest.mark.parametrize("name", ["give_and_go", "give_and_go_beyond"])
def test_relbeh_run_plays_the_one_two_with_both_passes(name):
    res = subprocess.run(
        [*CLI, "run", f"scenarios/{name}.toml", "--set", "seed=1", "--output-format", "json"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
    )
    assert res.returncode == 0, res.stdout + res.stderr
    doc = json.loads(res.stdout)
    assert doc["ok"] is True and doc["stopped_by"] == "commitment_end"
    by = {(c["commitment"], c["instance"]): c for c in doc["commitments"]}
    outer = by[(name, "defender#1")]
    assert outer["outcome"] == "done"
    out, back = by[("pass", "defender#1/out@0")], by[("pass", "defender#1/back@0")]
    assert out["robots"]["defender"]["role"] == "kicker" and out["outcome"] == "done"
    assert back["robots"]["attacker"]["role"] == "kicker" and back["outcome"] == "done"
    # the ball went out and came back: kicked by each robot, captured by each
    kinds = [(e["kind"], e.get("robot")) for e in doc["events"]]
    assert ("kicked", "defender") in kinds and ("kicked", "attacker") in kinds
    assert ("captured", "attacker") in kinds and ("captured", "defender") in kinds
