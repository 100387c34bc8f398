"""One run per results folder, and a resume that trusts the parts, not the manifest.

Before: two runs into one ``--out`` both exited 0 while overwriting each other's parts,
so the manifest counted trials no part held and a later ``--resume`` never ran them."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from hostile_run_helpers import CLI, ROOT, env, run, run_json, velocity_experiment

from runtime.sweep import load_spec
from runtime.sweep.kinds import get_kind
from runtime.sweep.store import ResultStore, StoreError


def _finished(out: Path) -> int:
    try:
        return json.loads((out / "manifest.json").read_text())["finished_count"]
    except (OSError, ValueError, KeyError):
        return 0


HOLD = """
import sys
from pathlib import Path
from runtime.sweep import load_spec
from runtime.sweep.kinds import get_kind
from runtime.sweep.store import ResultStore
spec = load_spec(sys.argv[1])
store = ResultStore(Path(sys.argv[2]), spec, get_kind(spec.kind), spec.points(), resume=True)
print("locked", flush=True)
sys.stdin.readline()
store.close()
print("released", flush=True)
sys.stdin.readline()
"""


def test_a_second_store_on_the_same_folder_is_refused(tmp_path: Path) -> None:
    path = velocity_experiment(tmp_path)
    spec = load_spec(path)
    kind = get_kind(spec.kind)
    out = tmp_path / "out"
    holder = subprocess.Popen(
        [sys.executable, "-c", HOLD, str(path), str(out)],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
        env=env(),
        cwd=ROOT,
    )
    try:
        assert holder.stdout.readline().strip() == "locked"
        with pytest.raises(
            StoreError, match=rf"in use by another relbeh experiment \(pid {holder.pid}\)"
        ):
            ResultStore(out, spec, kind, spec.points(), resume=True)
        holder.stdin.write("\n")
        holder.stdin.flush()
        assert holder.stdout.readline().strip() == "released"
        # released (the holder still runs): the folder can be used again
        ResultStore(out, spec, kind, spec.points(), resume=True).close()
    finally:
        holder.kill()
        holder.wait()


def test_a_second_run_exits_2_and_a_killed_run_leaves_no_stale_lock(tmp_path: Path) -> None:
    path = velocity_experiment(tmp_path, trials=1500, duration=2.0)
    out = tmp_path / "out"
    args = ["experiment", str(path), "--out", str(out), "-j", "1", "--no-progress"]
    first = subprocess.Popen(
        [*CLI, *args, "--flush-every", "20", "--no-report"],
        cwd=ROOT,
        env=env(),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 60
        while _finished(out) < 20 and time.monotonic() < deadline:
            time.sleep(0.05)
        # stopped, not finished: on a loaded machine the rest of its trials could
        # otherwise end while the second run starts, and that run would rightly pass
        os.killpg(first.pid, signal.SIGSTOP)
        assert first.poll() is None and _finished(out) >= 20
        code, payload = run_json(*args, "--resume")
        assert code == 2 and payload["ok"] is False
        assert "in use by another relbeh experiment" in payload["error"]["message"]
        os.killpg(first.pid, signal.SIGKILL)
        first.wait(timeout=30)
    finally:
        if first.poll() is None:
            os.killpg(first.pid, signal.SIGKILL)
    code, payload = run_json(*args, "--resume")  # the kernel dropped the dead run's lock
    assert code == 0 and payload["ok"] is True and payload["complete"] is True
    assert payload["recorded"] == payload["planned"] == 3000


def _complete_run(tmp_path: Path, name: str) -> tuple[Path, Path]:
    path = velocity_experiment(tmp_path, trials=60)
    out = tmp_path / name
    proc = run("experiment", str(path), "--out", str(out), "--flush-every", "20", "--no-progress")
    assert proc.returncode == 0, proc.stderr
    return path, out


def _parts(out: Path) -> list[str]:
    return json.loads((out / "manifest.json").read_text())["parts"]


def _break(out: Path, how: str) -> None:
    parts = _parts(out)
    victim = out / parts[1]
    if how == "missing":
        victim.unlink()
    elif how == "corrupt":
        victim.write_bytes(b"PAR1 this is not parquet")
    elif how == "wrong_schema":
        pq.write_table(pa.table({"point": [0], "replicate": [0], "x": ["y"]}), victim)
    elif how == "overwritten":  # another run's rows under this part's name
        table = pq.read_table(out / parts[0])
        pq.write_table(table, victim)
    elif how == "manifest_overcounts":  # counted finished, in no part
        m = json.loads((out / "manifest.json").read_text())
        m["parts"] = parts[:-1]
        (out / "manifest.json").write_text(json.dumps(m))


@pytest.mark.parametrize(
    "how", ["missing", "corrupt", "wrong_schema", "overwritten", "manifest_overcounts"]
)
def test_resume_reruns_what_no_readable_part_holds(tmp_path: Path, how: str) -> None:
    path, out = _complete_run(tmp_path, "broken")
    clean = (out / "results.parquet").read_bytes()
    _break(out, how)
    (out / "results.parquet").unlink()
    code, payload = run_json(
        "experiment", str(path), "--out", str(out), "--resume", "--no-progress"
    )
    assert code == 0, payload
    assert payload["ok"] is True and payload["complete"] is True
    assert payload["ran"] > 0 and payload["recorded"] == payload["planned"] == 120
    note = {"missing": "missing", "corrupt": "unreadable", "wrong_schema": "other columns"}
    if how in note:
        assert any(note[how] in d for d in payload["dropped_parts"]), payload
    else:  # the manifest counted trials that no part holds
        assert payload["recovered"] > 0 and not payload["dropped_parts"]
    # the same results as the uninterrupted run, byte for byte
    assert (out / "results.parquet").read_bytes() == clean


def test_report_on_a_folder_with_a_corrupt_part_exits_2(tmp_path: Path) -> None:
    _path, out = _complete_run(tmp_path, "report")
    _break(out, "corrupt")
    (out / "results.parquet").unlink()
    m = json.loads((out / "manifest.json").read_text())
    m["status"] = "running"
    (out / "manifest.json").write_text(json.dumps(m))
    proc = run("report", str(out))
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    assert "unreadable results part" in proc.stderr


@pytest.mark.parametrize("text", ["[]", '{"format": "relbeh-sweep/1", "finished": 3}', "{"])
def test_a_damaged_manifest_exits_2(tmp_path: Path, text: str) -> None:
    path, out = _complete_run(tmp_path, "manifest")
    (out / "manifest.json").write_text(text)
    code, payload = run_json(
        "experiment", str(path), "--out", str(out), "--resume", "--no-progress"
    )
    assert code == 2 and payload["ok"] is False, payload


def test_a_part_lost_during_the_run_is_never_a_clean_result(tmp_path: Path) -> None:
    from runtime.sweep import default_kinds, parse_spec, run_experiment
    from runtime.sweep.kinds import TrialKind

    out = tmp_path / "out"
    eater = TrialKind(
        "eater", "hostile_run_helpers:part_eating_trial", {"value": "float"}, {"out": ""}
    )
    kinds = default_kinds().with_kind(eater)
    spec = parse_spec(
        {"name": "eater", "title": "t", "kind": "eater", "trials": 40, "params": {"out": str(out)}}
    )
    with pytest.raises(StoreError, match="unreadable results part"):
        run_experiment(spec, out, executor="serial", flush_rows=10, kinds=kinds, batch_size=10)
    assert json.loads((out / "manifest.json").read_text())["status"] == "running"
    assert not (out / "results.parquet").exists()
    res = run_experiment(spec, out, executor="serial", flush_rows=10, kinds=kinds, resume=True)
    assert res.complete and res.recorded == 40 and res.dropped and res.ran == 10
