"""Kill a real run mid-way; --resume ends with exactly the uninterrupted results."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest
from sweep_helpers import CLI, ROOT, cli_env, run_json, write_tiny

from runtime.sweep import build_report


def _finished(out: Path) -> int:
    try:
        return json.loads((out / "manifest.json").read_text())["finished_count"]
    except (OSError, ValueError, KeyError):
        return 0


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGINT], ids=["SIGKILL", "SIGINT"])
def test_resume_after_kill_gives_identical_results(tmp_path: Path, sig: signal.Signals) -> None:
    path = write_tiny(tmp_path, trials=150, extra="")
    path.write_text(path.read_text().replace("duration = 3.0", "duration = 6.0"))
    total = 600
    killed = tmp_path / "killed"
    proc = subprocess.Popen(
        [
            *CLI,
            "experiment",
            str(path),
            "--out",
            str(killed),
            "--workers",
            "2",
            "--flush-every",
            "20",
            "--no-progress",
            "--no-report",
        ],
        cwd=ROOT,
        env=cli_env(),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,  # its own process group: the kill takes the workers too
    )
    deadline = time.monotonic() + 60
    while _finished(killed) < 60 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    os.killpg(proc.pid, sig)
    rc = proc.wait(timeout=60)
    if sig == signal.SIGINT:  # Ctrl-C: finished trials are flushed; an interrupt exits 2
        assert rc == 2
    done_at_kill = _finished(killed)
    assert 0 < done_at_kill < total, "the run must be killed mid-way"
    assert not (killed / "results.parquet").exists()
    # a killed run can be reported on as it stands: what is finished, marked as such
    partial = build_report(killed)
    assert "status: running" in partial.markdown
    assert f"{done_at_kill} recorded" in partial.markdown

    code, payload = run_json(
        "experiment", str(path), "--out", str(killed), "--resume", "--no-progress"
    )
    assert code == 0, payload
    assert payload["skipped"] == done_at_kill and payload["ran"] == total - done_at_kill

    clean = tmp_path / "clean"
    code, payload = run_json("experiment", str(path), "--out", str(clean), "--no-progress")
    assert code == 0 and payload["ran"] == total
    assert (killed / "results.csv").read_bytes() == (clean / "results.csv").read_bytes()
    assert (killed / "results.parquet").read_bytes() == (clean / "results.parquet").read_bytes()
