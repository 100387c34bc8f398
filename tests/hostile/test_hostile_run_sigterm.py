"""SIGTERM during a sweep keeps every trial that reached the parent (issue 10, last
session's left-out): the terminated run writes its buffered rows as a part before it
exits 2, and ``--resume`` runs only the trials that no part holds. What is lost is
only work inside batches a worker had not returned yet."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest
from hostile_run_helpers import CLI, ROOT, children, env, velocity_experiment


def _rows(out: Path) -> list[dict]:
    manifest = json.loads((out / "manifest.json").read_text("utf-8"))
    rows: list[dict] = []
    for part in manifest["parts"]:
        rows += pq.read_table(out / part).to_pylist()
    return rows


def _terminated_sweep(tmp_path: Path, duration: float) -> tuple[list[str], Path, int, str]:
    """Start a sweep of 10,000 trials, SIGTERM it once workers run and some batches are
    back; returns its argv, its --out, its exit code and its stderr."""
    path = velocity_experiment(tmp_path, trials=5000, duration=duration)
    out = tmp_path / "out"
    # no part is due before the end (--flush-every): only the termination writes one
    argv = [*CLI, "experiment", str(path), "--out", str(out), "-j", "2", "--flush-every", "100000"]
    proc = subprocess.Popen(
        argv, cwd=ROOT, env=env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and len(children(proc.pid)) < 2:
            time.sleep(0.05)
        time.sleep(1.5)  # let some batches come back
        os.kill(proc.pid, signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    return argv, out, proc.returncode, err


@pytest.mark.slow  # two real sweeps of a few seconds each: a kill needs a run to interrupt
def test_sigterm_flushes_the_buffered_rows_and_resume_runs_only_the_rest(tmp_path: Path):
    # a quiet machine finishes the 1 s trials before the signal: then the sweep is made
    # longer (a fresh folder each time) until the signal lands inside it
    for attempt, duration in enumerate((1.0, 16.0, 64.0)):
        work = tmp_path / f"try{attempt}"
        work.mkdir()
        argv, out, code, err = _terminated_sweep(work, duration)
        if code == 2 or "10000/10000" not in err:
            break  # the signal landed inside the run (judged below)
    else:  # each run had finished its trials when the signal came (exit 0, or -15 at exit)
        pytest.fail("every sweep finished before SIGTERM reached it")
    assert code == 2 and "terminated (SIGTERM)" in err, err[-2000:]
    kept = _rows(out)
    manifest = json.loads((out / "manifest.json").read_text("utf-8"))
    assert kept, "no buffered row was written on SIGTERM"
    assert manifest["finished_count"] == len(kept) < 10000
    assert all(r["status"] == "ok" for r in kept)
    res = subprocess.run(
        [*argv, "--resume", "--output-format", "json"],
        cwd=ROOT,
        env=env(),
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert res.returncode == 0, res.stderr[-2000:]
    doc = json.loads(res.stdout)
    assert doc["ran"] == 10000 - len(kept)  # nothing kept ran again
    final = _rows(out)
    assert len(final) == 10000
    assert len({(r["point"], r["replicate"]) for r in final}) == 10000
