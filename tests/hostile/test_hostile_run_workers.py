"""A worker that dies is one error row, not a broken sweep; killing the experiment
leaves no worker behind."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path

import pytest
from hostile_run_helpers import CLI, ROOT, alive, children, env, velocity_experiment

from runtime.sweep import default_kinds, parse_spec, run_experiment
from runtime.sweep.kinds import TrialKind

DEADLY = TrialKind(
    name="deadly",
    target="hostile_run_helpers:deadly_trial",
    metrics={"value": "float"},
    params={"die": False, "how": "exit"},
)


@pytest.mark.parametrize("how", ["exit", "segv"])
def test_a_trial_that_kills_its_worker_becomes_an_error_row(tmp_path: Path, how: str) -> None:
    spec = parse_spec(
        {
            "name": "deadly",
            "title": "a trial that kills its worker",
            "kind": "deadly",
            "trials": 12,
            "params": {"how": how},
            "vary": {"params": {"die": [False, True, False]}},
        }
    )
    res = run_experiment(
        spec,
        tmp_path / "out",
        executor="pool",
        workers=2,
        kinds=default_kinds().with_kind(DEADLY),
        batch_size=6,
    )
    rows = res.table.to_pylist()
    assert res.complete and len(rows) == 36
    dead = [r for r in rows if r["param.die"]]
    assert all(r["status"] == "error" and "WorkerDied" in r["error"] for r in dead)
    assert ("SIGSEGV" if how == "segv" else "code 7") in dead[0]["error"]
    ok = [r for r in rows if not r["param.die"]]
    assert all(r["status"] == "ok" for r in ok) and len(ok) == 24
    # the same trials on a serial run (no death possible there for the good ones)
    assert [r["value"] for r in ok] == [float(r["seed"] % 1000) for r in ok]


def _start(tmp_path: Path) -> subprocess.Popen:
    path = velocity_experiment(tmp_path, trials=4000, duration=4.0)
    out = tmp_path / "out"
    return subprocess.Popen(
        [*CLI, "experiment", str(path), "--out", str(out), "-j", "2", "--no-progress"],
        cwd=ROOT,
        env=env(),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM], ids=["SIGKILL", "SIGTERM"])
def test_killing_the_experiment_leaves_no_orphaned_workers(tmp_path: Path, sig) -> None:
    proc = _start(tmp_path)
    try:
        deadline = time.monotonic() + 60
        workers: set[int] = set()
        while time.monotonic() < deadline and len(workers) < 2:
            workers = children(proc.pid)
            time.sleep(0.1)
        assert len(workers) >= 2, "the pool never started"
        os.kill(proc.pid, sig)  # the parent only, not its process group
        proc.wait(timeout=30)
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline and any(alive(w) for w in workers):
            time.sleep(0.1)
        assert not [w for w in workers if alive(w)], "workers outlived the experiment"
    finally:
        if proc.poll() is None:
            proc.kill()
