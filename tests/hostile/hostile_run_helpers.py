"""Helpers for the runtime/experiment hostile-input tests: the CLI in a fresh process,
small experiment files, and trial kinds that misbehave (test-only: they live here, are
reachable only through a registry a test builds, and ship nowhere)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
CLI = [sys.executable, "-c", "from relbeh_cli import main; main()"]

VELOCITY = """
name = "hostile"
title = "hostile input"
kind = "ball_velocity"
trials = {trials}
seed = 5
[params]
duration = {duration}
[vary]
mode = "grid"
[vary.params]
estimator = ["NA", "WA"]
"""


def env() -> dict[str, str]:
    e = dict(os.environ)
    e["PYTHONPATH"] = str(ROOT) + os.pathsep + e.get("PYTHONPATH", "")
    e.setdefault("COLUMNS", "120")
    return e


def run(*args: str, cwd: Path = ROOT, timeout: float = 180.0) -> subprocess.CompletedProcess:
    """``relbeh ARGS`` in a fresh interpreter."""
    return subprocess.run(
        [*CLI, *args], capture_output=True, text=True, env=env(), cwd=cwd, timeout=timeout
    )


def run_json(*args: str, cwd: Path = ROOT) -> tuple[int, dict[str, Any]]:
    proc = run(*args, "--output-format", "json", cwd=cwd)
    return proc.returncode, json.loads(proc.stdout)


def velocity_experiment(dirpath: Path, trials: int = 20, duration: float = 1.0) -> Path:
    path = dirpath / "hostile.toml"
    path.write_text(VELOCITY.format(trials=trials, duration=duration), encoding="utf-8")
    return path


def experiment(dirpath: Path, text: str, name: str = "exp.toml") -> Path:
    path = dirpath / name
    path.write_text(text, encoding="utf-8")
    return path


def children(pid: int) -> set[int]:
    """Pids of the live processes whose parent is ``pid`` (from /proc)."""
    out = set()
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        fields = stat.rsplit(")", 1)[1].split()
        if int(fields[1]) == pid and fields[0] != "Z":
            out.add(int(entry.name))
    return out


def alive(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


def deadly_trial(params: dict[str, Any], seed: int, context: object = None) -> dict[str, Any]:
    """A trial that kills its own process for the point with ``die`` true (as a crash in
    C code would: no exception, no cleanup); otherwise an ordinary trial."""
    if params["die"]:
        if params["how"] == "exit":
            os._exit(7)
        os.kill(os.getpid(), signal.SIGSEGV)
    return {"value": float(seed % 1000)}


def run_here(capsys: Any, *args: str) -> tuple[int, dict[str, Any]]:
    """``relbeh ARGS --output-format json`` in this process (for cases that end before
    any trial or physics step runs: no interpreter start per case)."""
    from relbeh_cli import main

    capsys.readouterr()
    try:
        main([*args, "--output-format", "json"])
        code = 0
    except SystemExit as exc:
        code = int(exc.code or 0)
    return code, json.loads(capsys.readouterr().out)


def part_eating_trial(params: dict[str, Any], seed: int, context: object = None) -> dict[str, Any]:
    """A trial that deletes the first results part of ``params["out"]`` once (as another
    process or a user cleaning up might), then behaves."""
    parts = sorted(Path(params["out"], "parts").glob("part-*.parquet"))
    marker = Path(params["out"], "eaten")
    if parts and not marker.exists():
        parts[0].unlink()
        marker.write_text("1")
    return {"value": float(seed % 1000)}
