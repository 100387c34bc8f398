"""Helpers of the CLI's hostile-input tests: a copy of the shipped files to attack, and
``relbeh`` run as a real process (the interpreter of the test run, never a bare
``python3``)."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]


def project(tmp_path: Path) -> Path:
    """A project tree in ``tmp_path``: ``scenarios/pass.toml`` and ``behaviours/``
    copied from the repository, and a ``relbeh.toml`` marking the tree's root."""
    for folder in ("behaviours", "scenarios"):
        shutil.copytree(ROOT / folder, tmp_path / folder)
    (tmp_path / "relbeh.toml").write_text("", encoding="utf-8")
    return tmp_path


def relbeh(*args: str, cwd: Path, timeout: float = 120, **kwargs: Any):
    """``relbeh ARGS`` in a fresh interpreter; the completed process (text mode)."""
    return subprocess.run(
        [sys.executable, "-m", "relbeh_cli", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=timeout,
        **kwargs,
    )


def strict_json(text: str) -> Any:
    """``text`` parsed as one JSON document that holds no NaN or Infinity."""

    def refuse(name: str) -> Any:
        raise AssertionError(f"{name} in JSON output")

    return json.loads(text, parse_constant=refuse)


def no_crash(res: subprocess.CompletedProcess) -> None:
    """The process ended by itself, with a documented status and no traceback."""
    assert res.returncode in (0, 1, 2), (res.returncode, res.stderr[-2000:])
    for bad in ("Traceback", "internal error", "Segmentation", 'extern "Python"'):
        assert bad not in res.stderr, res.stderr[-2000:]
