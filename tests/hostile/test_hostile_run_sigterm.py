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


def _sweep(
    work: Path, duration: float, kill_after: float | None
) -> tuple[list[str], Path, int, str, float]:
    """A sweep of 10,000 trials in ``work``; with ``kill_after``, SIGTERM that many seconds
    after its two workers run. Returns its argv, --out, exit code, stderr and the seconds
    from the workers' start to its end."""
    path = velocity_experiment(work, trials=5000, duration=duration)
    out = work / "out"
    # no part is due before the end (--flush-every): only the termination writes one
    argv = [*CLI, "experiment", str(path), "--out", str(out), "-j", "2", "--flush-every", "100000"]
    proc = subprocess.Popen(
        argv, cwd=ROOT, env=env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and len(children(proc.pid)) < 2:
            time.sleep(0.02)
        started = time.monotonic()
        if kill_after is not None:
            time.sleep(kill_after)
            os.kill(proc.pid, signal.SIGTERM)
        _, err = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            proc.kill()
    return argv, out, proc.returncode, err, time.monotonic() - started


@pytest.mark.slow  # real sweeps of a few seconds each: a kill needs a run to interrupt
def test_sigterm_flushes_the_buffered_rows_and_resume_runs_only_the_rest(tmp_path: Path):
    # the signal must land inside the run with some batches back, on a quiet machine or a
    # loaded one: time one whole sweep here first (longer trials until it takes >= 3 s),
    # then terminate a second one halfway through its time
    for duration in (1.0, 4.0, 16.0, 64.0):
        work = tmp_path / f"whole{duration:g}"
        work.mkdir()
        *_, code, err, took = _sweep(work, duration, None)
        assert code == 0, err[-2000:]
        if took >= 3.0:
            break
    work = tmp_path / "terminated"
    work.mkdir()
    argv, out, code, err, _ = _sweep(work, duration, took / 2)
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
