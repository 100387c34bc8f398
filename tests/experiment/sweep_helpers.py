"""Helpers for the experiment tests: tiny experiment files and a CLI runner."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

TINY = """
name = "tiny"
title = "Tiny velocity experiment"
kind = "ball_velocity"
trials = {trials}
seed = 11
thesis = "Fig 9.2"

[params]
duration = 3.0

[vary]
mode = "grid"
[vary.params]
estimator = ["NA", "kalman"]
robot_speed = [0.0, 0.5]

[[report.rows]]
label = "Mean observed speed"
metric = "mean_speed"
stat = "mean"
unit = "m/s"
thesis = "visibly non-zero"

[[report.rows]]
label = "Reads as moving most of the time"
metric = "mostly_moving"
stat = "proportion"

[[report.plots]]
kind = "line"
metric = "mean_speed"
x = "robot_speed"
group = "estimator"
"""


def write_tiny(dirpath: Path, trials: int = 6, extra: str = "") -> Path:
    """A small experiment file (2 x 2 points)."""
    text = TINY.format(trials=trials).replace(
        'metric = "mostly_moving"\nstat = "proportion"',
        'metric = "mean_speed"\nstat = "mean"',
    )
    path = dirpath / "tiny.toml"
    path.write_text(text + extra, encoding="utf-8")
    return path


def cli_env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    env.setdefault("COLUMNS", "120")
    return env


CLI = [sys.executable, "-c", "from relbeh_cli import main; main()"]


def run_cli(*args: str, timeout: float = 120.0) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [*CLI, *args],
        capture_output=True,
        text=True,
        env=cli_env(),
        cwd=ROOT,
        timeout=timeout,
    )


def run_json(*args: str) -> tuple[int, dict]:
    proc = run_cli(*args, "--output-format", "json")
    return proc.returncode, json.loads(proc.stdout)
