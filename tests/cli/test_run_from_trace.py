"""`relbeh run --from-trace`: a verifier counterexample replayed in the real runtime."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BUG = ROOT / "tests" / "verify" / "bugs" / "no_tiebreak.rb"


def relbeh(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "relbeh_cli", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=120,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
    )


@pytest.mark.skipif(not BUG.exists(), reason="the seeded-bug behaviour is part of tests/verify")
def test_counterexample_replays_tick_for_tick(tmp_path: Path) -> None:
    cex = tmp_path / "cex.json"
    checked = relbeh("check", str(BUG), "--save-trace", str(cex), cwd=tmp_path)
    assert checked.returncode == 1, checked.stderr
    assert cex.exists()

    replayed = relbeh(
        "run",
        "--from-trace",
        str(cex),
        "--trace",
        str(tmp_path / "t.jsonl"),
        "--output-format",
        "json",
        cwd=tmp_path,
    )
    assert replayed.returncode == 0, replayed.stderr
    out = json.loads(replayed.stdout)
    assert out["reproduced"] is True
    saved = json.loads(cex.read_text())
    assert len(out["ticks"]) == len(saved["ticks"])
    # the runtime ends as the counterexample does: one robot done, the other failed
    assert {t for t in out["ticks"][-1]["runtime"].values()} == {"left(done)", "left(failed)"}
    lines = (tmp_path / "t.jsonl").read_text().splitlines()
    assert json.loads(lines[0])["trace"] == "relbeh"
    assert len(lines) == 1 + len(saved["ticks"])


def test_from_trace_and_scenario_together_is_a_usage_error(tmp_path: Path) -> None:
    r = relbeh("run", "scenarios/pass.toml", "--from-trace", "x.json", cwd=ROOT)
    assert r.returncode == 2
    assert "not both" in r.stderr


def test_unreadable_trace_is_a_usage_error_in_json(tmp_path: Path) -> None:
    r = relbeh(
        "run",
        "--from-trace",
        str(tmp_path / "missing.json"),
        "--output-format",
        "json",
        cwd=tmp_path,
    )
    assert r.returncode == 2
    assert json.loads(r.stdout)["ok"] is False
