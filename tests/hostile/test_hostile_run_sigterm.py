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


@pytest.mark.slow  # two real sweeps of a few seconds each: a kill needs a run to interrupt
def test_sigterm_flushes_the_buffered_rows_and_resume_runs_only_the_rest(tmp_path: Path):
    path = velocity_experiment(tmp_path, trials=5000, duration=1.0)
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
        time.sleep(1.5)  # let some batches come back (the whole run takes several s)
        os.kill(proc.pid, signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 2 and "terminated (SIGTERM)" in err, err[-2000:]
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
