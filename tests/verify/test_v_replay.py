"""``run_from_trace``: a checker counterexample replayed in the real runtime, tick by tick."""

from __future__ import annotations

import json

import pytest
from v_helpers import BUG_EXPECT, BUGS

from relbeh_cli import main
from relbeh_cli.replay import ReplayError, render_replay, run_from_trace


def _save(capsys, tmp_path, bug: str, *extra: str):
    path = tmp_path / f"{bug}.json"
    loss = BUG_EXPECT[bug][0]
    with pytest.raises(SystemExit):
        main(["check", str(BUGS[bug]), "--loss", str(loss), "--save-trace", str(path), *extra])
    capsys.readouterr()
    return path


@pytest.mark.parametrize("bug", sorted(BUG_EXPECT))
def test_seeded_bug_counterexamples_happen_in_the_runtime(capsys, tmp_path, bug):
    path = _save(capsys, tmp_path, bug)
    doc = json.loads(path.read_text())
    res = run_from_trace(path)
    assert res.problems == []
    assert res.reproduced, render_replay(res)
    assert (
        len(res.ticks) == len(res.records) == len(doc["ticks"]) and res.property == doc["property"]
    )


def test_the_done_failed_split_ends_so_in_the_runtime(capsys, tmp_path):
    res = run_from_trace(_save(capsys, tmp_path, "no_tiebreak"))
    last = res.ticks[-1].runtime
    assert sorted(last.values()) == ["left(done)", "left(failed)"]
    ends = [e for rec in res.records for row in rec.robots for e in row.ended]
    assert {e.outcome for e in ends} == {"done", "failed"}
    assert "reproduced" in render_replay(res)


def test_a_prefix_of_a_trace_replays(capsys, tmp_path):
    path = tmp_path / "prefix.json"
    doc = json.loads(_save(capsys, tmp_path, "no_tiebreak").read_text())
    doc["ticks"] = doc["ticks"][:3]
    path.write_text(json.dumps(doc))
    assert run_from_trace(path).reproduced


def test_a_tampered_trace_is_reported_as_diverging(capsys, tmp_path):
    path = _save(capsys, tmp_path, "no_tiebreak")
    doc = json.loads(path.read_text())
    doc["ticks"][3]["robots"]["kicker"]["after"]["state"] = "done"
    path.write_text(json.dumps(doc))
    res = run_from_trace(path)
    assert not res.reproduced and res.diverged_at == 4
    assert res.to_json()["diverged_at"] == 4


def test_bad_traces_are_errors(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("{}")
    with pytest.raises(ReplayError):
        run_from_trace(bad)
    with pytest.raises(ReplayError):
        run_from_trace(tmp_path / "missing.json")
    doc = {
        "relbeh_trace": 1,
        "file": str(tmp_path / "nope.rb"),
        "commitment": "x",
        "ticks": [],
        "options": {"tick": 0.1},
    }
    bad.write_text(json.dumps(doc))
    with pytest.raises(ReplayError):
        run_from_trace(bad)
