"""Scenario files for the validation tests: write one, collect its problems, run the CLI."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from runtime.field.scenario import ScenarioError, load_scenario

ROOT = Path(__file__).resolve().parents[2]


def write_scenario(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "s.toml"
    p.write_text(text, encoding="utf-8")
    return p


def scenario_problems(tmp_path: Path, text: str, overrides=()) -> list[tuple[str, str]]:
    """The ``(key, message)`` problems of a scenario text that must not load."""
    with pytest.raises(ScenarioError) as exc:
        load_scenario(write_scenario(tmp_path, text), overrides)
    return exc.value.problems


def run_cli(*args: str) -> subprocess.CompletedProcess:
    """``relbeh run ARGS`` in a fresh interpreter, from the repository root."""
    code = "from relbeh_cli import main; main()"
    return subprocess.run(
        [sys.executable, "-c", code, "run", *args],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
    )
