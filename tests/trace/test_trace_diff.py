"""``relbeh diff``: the first tick where two traces diverge, what differs, exit 0/1/2."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from relbeh_cli.cmd_run import run_file
from runtime.trace import TraceWriter, read_trace
from runtime.trace_diff import ROBOT_FIELDS, diff_traces, tick_differences

ROOT = Path(__file__).resolve().parents[2]


def _trace(path: Path, seed: int, until: float = 3.0) -> Path:
    with TraceWriter.open(path, {"scenario": "pass", "seed": seed}) as w:
        run_file(ROOT / "scenarios" / "pass.toml", seed, until=until, trace=w)
    return path


@pytest.fixture(scope="module")
def traces(tmp_path_factory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("traces")
    return {
        "a": _trace(d / "a.jsonl", 1),
        "a2": _trace(d / "a2.jsonl", 1),
        "b": _trace(d / "b.jsonl", 2),
    }


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "relbeh_cli", "diff", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
    )


def test_same_seed_gives_traces_that_agree(traces):
    done = _cli(traces["a"], traces["a2"])
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("traces agree: 30 ticks to t = 2.90 s")


def test_another_seed_diverges_and_json_says_where(traces):
    done = _cli(traces["a"], traces["b"], "--output-format", "json")
    assert done.returncode == 1, done.stderr
    out = json.loads(done.stdout)
    assert out["ok"] is False and out["same"] is False
    div = out["divergence"]
    # the reported tick really is the first that differs, and it differs in what is said
    _, ra = read_trace(traces["a"])
    _, rb = read_trace(traces["b"])
    pairs = list(zip(ra, rb, strict=False))
    first = next(i for i, (x, y) in enumerate(pairs) if x != y)
    assert div["tick"] == first and div["t"] == pairs[first][0]["t"]
    assert div["last_same"] == (
        None if first == 0 else {"tick": first - 1, "t": pairs[first - 1][0]["t"]}
    )
    x, y = pairs[first]
    for d in div["differences"]:
        rx = next(r for r in x["robots"] if r["id"] == d["robot"])
        ry = next(r for r in y["robots"] if r["id"] == d["robot"])
        assert rx.get(d["field"]) == d["a"] != d["b"] == ry.get(d["field"])
    assert out["meta"] == [{"robot": None, "field": "seed", "a": 1, "b": 2}]


def test_a_shorter_trace_diverges_where_it_ends(traces, tmp_path):
    lines = traces["a"].read_text(encoding="utf-8").splitlines(keepends=True)
    short = tmp_path / "short.jsonl"
    short.write_text("".join(lines[:11]), encoding="utf-8")  # header + 10 ticks
    done = _cli(traces["a"], short)
    assert done.returncode == 1
    assert (
        "traces differ at tick 10 (t = 1.00 s); the same up to tick 9 (t = 0.90 s)" in done.stdout
    )
    assert "B ends here; the other goes on" in done.stdout
    assert "A: 30 ticks to t = 2.90 s; B: 10 ticks to t = 0.90 s" in done.stdout


def test_ignored_fields_are_not_compared():
    a = {"t": 0.1, "robots": [{"id": "r", "state": "s", "events": ["x"], "sent": 1}]}
    b = {"t": 0.1, "robots": [{"id": "r", "state": "s", "events": [], "sent": 2}]}
    assert [d.field for d in tick_differences(a, b)] == ["events", "sent"]
    assert [d.field for d in tick_differences(a, b, ignore=("events",))] == ["sent"]
    res = diff_traces({}, [a], {}, [b], ignore=("events", "sent"))
    assert res.same and res.ticks_a == 1


def test_robot_sets_and_times_are_compared():
    a = {"t": 0.1, "robots": [{"id": "r"}, {"id": "s"}]}
    b = {"t": 0.2, "robots": [{"id": "r"}]}
    diffs = tick_differences(a, b)
    assert [(d.robot, d.field, d.a, d.b) for d in diffs] == [
        (None, "t", 0.1, 0.2),
        (None, "robots", ["r", "s"], ["r"]),
    ]


_VALUES = st.one_of(st.none(), st.text(max_size=5), st.integers(0, 9), st.booleans())


@settings(max_examples=60, deadline=None)
@given(
    n=st.integers(1, 12),
    where=st.integers(0, 11),
    robot=st.integers(0, 2),
    field=st.sampled_from(ROBOT_FIELDS),
    value=_VALUES,
)
def test_a_changed_field_is_found_at_its_tick(n, where, robot, field, value):
    def rec(k):
        return {
            "t": round(0.1 * k, 3),
            "robots": [{"id": f"r{i}", "state": "s", "sent": k, "up": True} for i in range(3)],
        }

    a = [rec(k) for k in range(n)]
    b = [rec(k) for k in range(n)]
    where = min(where, n - 1)
    before = b[where]["robots"][robot].get(field, [] if field in ("events", "ended") else None)
    b[where]["robots"][robot][field] = value
    res = diff_traces({}, a, {}, b)
    if value == before:
        assert res.same
    else:
        assert (res.tick, res.t) == (where, a[where]["t"])
        assert [(d.robot, d.field, d.b) for d in res.differences] == [(f"r{robot}", field, value)]


BAD = {
    "not-json": "hello\n",
    "no-header": '{"t":0.1,"robots":[]}\n',
    "wrong-version": '{"trace":"relbeh","version":99,"meta":{}}\n',
    "bad-line": '{"trace":"relbeh","version":1,"meta":{}}\n{"t":0.1,"robots":[]}\n{oops\n',
    "bad-record": '{"trace":"relbeh","version":1,"meta":{}}\n{"t":"soon","robots":[]}\n',
    "bad-robot": '{"trace":"relbeh","version":1,"meta":{}}\n{"t":0.1,"robots":[{"id":3}]}\n',
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_exits_2_with_json(traces, tmp_path, case):
    bad = tmp_path / f"{case}.jsonl"
    bad.write_text(BAD[case], encoding="utf-8")
    done = _cli(traces["a"], bad, "--output-format", "json")
    assert done.returncode == 2, done.stdout
    err = json.loads(done.stdout)
    assert err["ok"] is False and str(bad) in err["error"]["message"]


def test_unreadable_paths_and_options_exit_2(traces, tmp_path):
    (tmp_path / "latin1.jsonl").write_bytes(b'{"trace":"relbeh","version":1}\n\xff\xfe\n')
    for other in (tmp_path, tmp_path / "missing.jsonl", tmp_path / "latin1.jsonl"):
        done = _cli(traces["a"], other)
        assert done.returncode == 2 and done.stderr.startswith("relbeh: error:"), done
    done = _cli(traces["a"], traces["b"], "--ignore", "colour")
    assert done.returncode == 2 and "no field 'colour'" in done.stderr
