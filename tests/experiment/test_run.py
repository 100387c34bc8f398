"""A tiny experiment end to end under each executor; error rows; reports from disk."""

from __future__ import annotations

import json
from pathlib import Path

import pyarrow.parquet as pq
import pytest
from sweep_helpers import run_cli, run_json, write_tiny

from runtime.sweep import build_report, load_spec, run_experiment
from runtime.sweep.kinds import get_kind


def test_same_results_under_serial_pool_and_dask(tmp_path: Path) -> None:
    spec = load_spec(write_tiny(tmp_path, trials=5))
    tables = {}
    for name in ("serial", "pool", "dask"):
        out = run_experiment(spec, tmp_path / name, executor=name, workers=2, batch_size=3)
        assert (out.planned, out.ran, out.skipped, out.errors) == (20, 20, 0, 0)
        tables[name] = pq.read_table(tmp_path / name / "results.parquet")
    assert tables["serial"].equals(tables["pool"])
    assert tables["serial"].equals(tables["dask"])
    assert (tmp_path / "serial" / "results.csv").read_bytes() == (
        tmp_path / "dask" / "results.csv"
    ).read_bytes()
    t = tables["serial"]
    assert t.num_rows == 20 and set(t.column("status").to_pylist()) == {"ok"}
    # the metrics are the trial function's, for the recorded seed and params
    fn = get_kind("ball_velocity").resolve()
    row = t.slice(7, 1).to_pylist()[0]
    params = {**get_kind("ball_velocity").params, "duration": 3.0}
    params.update(estimator=row["param.estimator"], robot_speed=row["param.robot_speed"])
    assert fn(params, row["seed"])["mean_speed"] == row["mean_speed"]


def test_cli_end_to_end_json_and_manifest(tmp_path: Path, tiny: Path) -> None:
    out = tmp_path / "run"
    code, payload = run_json("experiment", str(tiny), "--out", str(out), "--workers", "2")
    assert code == 0 and payload["ok"] and payload["ran"] == 24
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "complete" and manifest["root_seed"] == 11
    assert manifest["finished"] == {str(p): [[0, 5]] for p in range(4)}
    assert {"relbeh", "python", "numpy", "pyarrow"} <= set(manifest["versions"])
    assert manifest["spec"]["kind"] == "ball_velocity" and len(manifest["points"]) == 4
    for part in manifest["parts"]:  # streamed parts, each as Parquet and as CSV
        assert (out / part).exists() and (out / part.replace(".parquet", ".csv")).exists()
    assert (out / "report.md").exists() and payload["summary"]
    # a second run into the same directory without --resume is refused
    code, payload = run_json("experiment", str(tiny), "--out", str(out))
    assert code == 2 and "--resume" in payload["error"]["message"]
    # --resume of a finished run runs nothing and keeps the results
    before = (out / "results.csv").read_bytes()
    code, payload = run_json("experiment", str(tiny), "--out", str(out), "--resume")
    assert code == 0 and payload["skipped"] == 24 and payload["ran"] == 0
    assert (out / "results.csv").read_bytes() == before
    # --resume with another trial count is a different experiment: refused
    code, payload = run_json("experiment", str(tiny), "--out", str(out), "--resume", "-n", "7")
    assert code == 2 and "differs" in payload["error"]["message"]


def test_trial_errors_become_rows_with_their_seed(tmp_path: Path) -> None:
    # a 60-sample window over 3 s of 20 Hz frames (some dropped) has too few frames:
    # those trials raise, the others run (a window below 2 is refused before any trial)
    path = write_tiny(tmp_path, trials=4)
    text = path.read_text().replace("robot_speed = [0.0, 0.5]", "window = [60, 4]")
    text = text.replace('x = "robot_speed"', 'x = "window"')
    path.write_text(text)
    proc = run_cli("experiment", str(path), "--out", str(tmp_path / "o"), "--serial")
    assert proc.returncode == 1, proc.stderr
    assert "raised" in proc.stderr
    rows = pq.read_table(tmp_path / "o" / "results.parquet").to_pylist()
    bad = [r for r in rows if r["status"] == "error"]
    good = [r for r in rows if r["status"] == "ok"]
    assert len(bad) == 8 and len(good) == 8
    assert all(r["param.window"] == 60 and "too few frames" in r["error"] for r in bad)
    assert all(r["mean_speed"] is None for r in bad) and all(r["mean_speed"] > 0 for r in good)
    # the recorded seed reproduces the failure
    fn = get_kind("ball_velocity").resolve()
    params = {**get_kind("ball_velocity").params, "window": 60, "duration": 3.0}
    with pytest.raises(ValueError, match="too few frames"):
        fn(params, bad[0]["seed"])
    assert "## Errors" in (tmp_path / "o" / "report.md").read_text()


def test_report_regenerates_from_disk_without_rerunning(tmp_path: Path, tiny: Path) -> None:
    out = tmp_path / "o"
    run_experiment(load_spec(tiny), out, executor="serial")
    first = build_report(out)
    md = first.markdown
    assert "| Measure | Thesis |" in md and "visibly non-zero" in md
    assert "[" in md and "(n=6)" in md  # intervals with their sample size
    pngs = [p for p in first.files if p.suffix == ".png"]
    assert len(pngs) == 1 and pngs[0].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for p in first.files:
        p.unlink()
    # remove the trial kind's ability to run: the report must not need it
    (out / "parts").rename(tmp_path / "parts-moved")
    proc = run_cli("report", str(out))
    assert proc.returncode == 0, proc.stderr
    assert (out / "report.md").read_text() == md
    assert pngs[0].exists()
    proc = run_cli("report", str(tmp_path / "nothing-here"))
    assert proc.returncode == 2 and "manifest.json" in proc.stderr
    code, payload = run_json("report", str(out), "--dest", str(tmp_path / "docs"))
    assert code == 0 and Path(payload["report"]).read_text() == md


def test_progress_reports_every_trial_once(tmp_path: Path, tiny: Path) -> None:
    seen: list[tuple[int, int]] = []
    run_experiment(
        load_spec(tiny),
        tmp_path / "o",
        executor="serial",
        batch_size=5,
        progress=lambda done, total: seen.append((done, total)),
    )
    assert seen[0] == (0, 24) and seen[-1] == (24, 24)
    assert [d for d, _ in seen] == sorted(d for d, _ in seen)


def test_thesis_intervals_and_presentation_edits_without_rerun(tmp_path: Path, tiny: Path) -> None:
    out = tmp_path / "o"
    run_experiment(load_spec(tiny), out, executor="serial")
    # the thesis reported 3 of 10: its own Wilson interval, and whether ours is inside
    edited = (
        tiny.read_text()
        .replace(
            'thesis = "visibly non-zero"',
            'thesis = "visibly non-zero"\nthesis_samples = [0.2, 0.4, 0.3]',
        )
        .replace('title = "Tiny velocity experiment"', 'title = "Renamed"')
    )
    tiny.write_text(edited)
    proc = run_cli("report", str(out), "--experiment", str(tiny))
    assert proc.returncode == 0, proc.stderr
    md = (out / "report.md").read_text()
    assert md.startswith("# Renamed")
    assert "visibly non-zero [0.052, 0.548]" in md  # t interval of the thesis' 3 values
    assert " ✓" in md or " ✗" in md
    assert json.loads((out / "manifest.json").read_text())["spec"]["title"] == "Renamed"
    # a change to what the trials are is not a presentation edit
    tiny.write_text(edited.replace("seed = 11", "seed = 12"))
    proc = run_cli("report", str(out), "--experiment", str(tiny))
    assert proc.returncode == 2 and "other trials" in proc.stderr
