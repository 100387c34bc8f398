"""Dask paths: a running scheduler by address (tcp://), and a clear message without dask."""

from __future__ import annotations

import sys
from pathlib import Path

import pyarrow.parquet as pq
import pytest
from sweep_helpers import run_json, write_tiny

from runtime.sweep import load_spec, run_experiment
from runtime.sweep.executors import ExecutorError, make_executor


def test_cli_on_a_running_scheduler_by_address(tmp_path: Path) -> None:
    distributed = pytest.importorskip("dask.distributed")
    spec_path = write_tiny(tmp_path, trials=3)
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        address = cluster.scheduler_address
        assert address.startswith("tcp://")
        code, payload = run_json(
            "experiment",
            str(spec_path),
            "--out",
            str(tmp_path / "d"),
            "--dask",
            address,
            "--no-progress",
        )
    assert code == 0, payload
    assert payload["executor"] == "dask" and payload["workers"] == 2 and payload["ran"] == 12
    serial = run_experiment(load_spec(spec_path), tmp_path / "s", executor="serial")
    assert pq.read_table(tmp_path / "d" / "results.parquet").equals(serial.table)


def test_unreachable_scheduler_is_a_usage_error(tmp_path: Path) -> None:
    pytest.importorskip("dask.distributed")
    code, payload = run_json(
        "experiment",
        str(write_tiny(tmp_path)),
        "--out",
        str(tmp_path / "x"),
        "--dask",
        "tcp://127.0.0.1:9",
        "--no-progress",
    )
    assert code == 2 and "Dask scheduler" in payload["error"]["message"]


def test_missing_dask_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "dask", None)
    monkeypatch.setitem(sys.modules, "dask.distributed", None)
    with pytest.raises(ExecutorError, match=r"relbeh\[dask\]"):
        make_executor("pool", dask="local")


def _worker_settings() -> tuple[bool, str]:
    import dask

    return (
        dask.config.get("distributed.worker.profile.enabled"),
        str(dask.config.get("distributed.admin.tick.interval")),
    )


def test_local_cluster_workers_run_quiet_and_the_callers_config_is_untouched() -> None:
    dask = pytest.importorskip("dask")
    pytest.importorskip("dask.distributed")
    before = dask.config.get("distributed.worker.profile.enabled")
    ex = make_executor("dask", workers=1, dask="local")
    try:
        settings = ex._client.run(_worker_settings)
    finally:
        ex.close()
    assert list(settings.values()) == [(False, "1s")]  # the sampling profiler is off
    # the settings reached the workers only: no global state left in this process
    assert dask.config.get("distributed.worker.profile.enabled") == before
