"""Every benchmark of the deployment and the editor tools runs, at a tiny size.

Not the figures (they need a quiet machine and full size): that each script still
starts, drives what it measures and prints its result, so a refactoring cannot break a
benchmark unnoticed (bench/mcap_cost.py once called a function with the wrong
arguments for a whole session). Exit 1 is a missed target, which a loaded CI machine
may give; anything else is a broken script."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def bench(*args: str, timeout: float = 120) -> str:
    r = subprocess.run(
        [sys.executable, str(ROOT / "bench" / args[0]), *args[1:]],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=timeout,
    )
    assert r.returncode in (0, 1), r.stdout[-2000:] + r.stderr[-3000:]
    return r.stdout


def test_mcap_cost_runs():
    out = bench("mcap_cost.py", "--repeat", "1", "--seconds", "0.5")
    assert "mcap / trace =" in out and "sizes:" in out


@pytest.mark.skipif(importlib.util.find_spec("zenoh") is None, reason="eclipse-zenoh missing")
def test_deploy_figures_run():
    out = bench("deploy.py", "--only", "sixteen", "--seconds", "1", "--pairs", "1")
    [line] = [x for x in out.splitlines() if x.startswith("sixteen: ")]
    j = json.loads(line.split(": ", 1)[1])
    assert j["robots"] == 2 and j["worst_p99_lateness_ms"] >= 0
    out = bench("deploy.py", "--only", "cpu", "--seconds", "1")
    j = json.loads(out.split("cpu: ", 1)[1])
    assert set(j["cpu_percent_of_a_core"]) == {"agent1", "agent2"}


def test_lsp_latency_runs():
    out = bench("lsp_latency.py", "--edits", "2")
    assert "edit -> diagnostics: median" in out


def test_live_view_runs():
    pytest.importorskip("playwright")
    if not Path("/usr/bin/chromium").exists():
        pytest.skip("Debian's chromium is not installed")
    out = bench("live_view.py", "--repeat", "1", "--seconds", "3")
    assert "page drew" in out and "slow-down under the live view" in out
