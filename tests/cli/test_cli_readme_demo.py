"""The README's demo tells the truth: the first Quick-start command's pass ends
``failed`` for seeds 1 to 10, and the command it shows for a complete pass ends
``done`` (issue 10 §4)."""

from __future__ import annotations

import re
from pathlib import Path

from relbeh_cli.cmd_run import prepare
from runtime.field.run import run_scenario

ROOT = Path(__file__).resolve().parents[2]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def _outcomes(seeds):
    scenario, modules, _ = prepare(ROOT / "scenarios" / "pass.toml")
    out = {}
    for seed in seeds:
        result = run_scenario(scenario, seed, modules=modules)  # the scenario caps the time
        out[seed] = [c["outcome"] for c in result.to_json()["commitments"]]
    return out


def test_the_quick_start_pass_fails_for_seeds_1_to_10_as_the_readme_says():
    assert "with every seed from 1 to 10" in README
    assert _outcomes(range(1, 11)) == {seed: ["failed"] for seed in range(1, 11)}


def test_the_readme_command_for_a_complete_pass_ends_done():
    (seed,) = re.findall(r"relbeh run scenarios/pass\.toml --seed (\d+) --plot pass\.png", README)
    assert _outcomes([int(seed)]) == {int(seed): ["done"]}
