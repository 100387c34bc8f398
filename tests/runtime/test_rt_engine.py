"""The engine end to end on the scripted world: the simple pass, records, determinism."""

from __future__ import annotations

import io

import pytest
from rt_fixtures import VOCAB, pass_commitment, pass_sim, pass_world, policy, pred

from runtime.engine import RobotSpec, Simulation
from runtime.radio import RadioConfig
from runtime.trace import TraceWriter, read_trace


def _run_events(sim, ticks):
    out = []
    for _ in range(ticks):
        rec = sim.step()
        for rt in rec.robots:
            out.extend((rec.t, rt.id, e) for e in rt.events)
    return out


def test_simple_pass_runs_to_done_for_both():
    sim, _ = pass_sim()
    events = _run_events(sim, 60)
    ends = [(rid, e) for _, rid, e in events if e.startswith("end:")]
    assert sorted(ends) == [("k", "end:both_ended:done"), ("r", "end:both_ended:done")]
    kinds = [e for _, rid, e in events if rid == "k"]
    assert kinds[0] == "request"
    ids = {r.target: r.id for r in pass_commitment().rules}
    assert f"switch:{ids['preparing']}" in kinds and f"switch:{ids['intercept']}" in kinds
    assert ("r", f"switch:{ids['done']}") in [(rid, e) for _, rid, e in events]
    assert sim.summary.ends[("pass", "done", "both_ended")] == 2


def test_table_selects_primitives_in_loop_phase_only():
    sim, _ = pass_sim()
    seen = set()
    for _ in range(60):
        rec = sim.step()
        for rt in rec.robots:
            seen.add((rt.id, rt.state, rt.primitive))
    assert ("k", "preparing", "aimAndPass") in seen
    assert ("k", "intercept", "standBy") in seen
    assert ("r", "preparing", "standBy") in seen
    assert ("r", "intercept", "intercept") in seen
    # setup and end phases: no commitment primitive (no policy given)
    assert all(p is None for rid, s, p in seen if s in ("request", "accept", "done", "failed"))


def test_policy_runs_outside_loop_phase():
    world = pass_world()
    c = pass_commitment()
    pol = policy("attacker", ("getClose2Ball", pred("ball_visible")), ("wander", None))
    specs = [
        RobotSpec("k", "blue", "", (c,), None, VOCAB),
        RobotSpec("r", "blue", "", (c,), pol, VOCAB),
    ]
    sim = Simulation(world, specs, seed=3)
    rec = sim.step()
    assert rec.robot("r").primitive == "wander"
    world.set("r", "ball.visible", True)
    rec = sim.step()
    assert rec.robot("r").primitive == "getClose2Ball"


def _trace_bytes(seed, radio):
    sim, _ = pass_sim(radio=radio, seed=seed)
    buf = io.StringIO()
    w = TraceWriter(buf, meta={"seed": seed})
    sim.run(30.0, sink=w)
    return buf.getvalue()


@pytest.mark.parametrize("seed", [0, 7])
def test_same_seed_same_trace_bytes(seed):
    radio = RadioConfig(loss=0.3, duplicate=0.2, reorder=0.2)
    a, b = _trace_bytes(seed, radio), _trace_bytes(seed, radio)
    assert a == b
    assert a.count("\n") == 301  # header + 300 ticks


def test_different_seeds_differ_under_faults():
    radio = RadioConfig(loss=0.3, duplicate=0.2, reorder=0.2)
    assert _trace_bytes(1, radio) != _trace_bytes(2, radio)


def test_trace_file_is_written_atomically_and_reads_back(tmp_path):
    sim, _ = pass_sim()
    path = tmp_path / "t.jsonl"
    with TraceWriter.open(path, meta={"scenario": "pass"}) as w:
        sim.run(5.0, sink=w)
        assert not path.exists()  # only the temporary file so far
    header, records = read_trace(path)
    assert header["version"] == 1 and header["meta"] == {"scenario": "pass"}
    recs = list(records)
    assert len(recs) == 50
    assert recs[0]["t"] == 0.0 and recs[-1]["t"] == 4.9
    assert {r["id"] for r in recs[0]["robots"]} == {"k", "r"}


def test_specs_must_match_world_robots():
    world = pass_world()
    c = pass_commitment()
    with pytest.raises(ValueError, match="robot specs"):
        Simulation(world, [RobotSpec("k", "blue", "", (c,), None, VOCAB)])


def test_run_stop_predicate_and_summary():
    sim, _ = pass_sim()
    summary = sim.run(60.0, stop=lambda rec: any(rt.ended for rt in rec.robots))
    assert summary.stopped
    assert summary.t_end < 5.0
    assert summary.radio["k"]["sent"] > 0 and summary.radio["k"]["messages_per_s"] > 0


_SCRIPT = """
import io, sys
sys.path[:0] = [{root!r}, {here!r}]
from rt_fixtures import pass_sim
from runtime.radio import Crash, RadioConfig
from runtime.trace import TraceWriter
radio = RadioConfig(loss=0.3, duplicate=0.2, reorder=0.2, crashes=(Crash("r", 4.0, 6.0),))
sim, _ = pass_sim(radio=radio, seed=42)
buf = io.StringIO()
sim.run(20.0, sink=TraceWriter(buf, meta={{"seed": 42}}))
sys.stdout.write(buf.getvalue())
"""


def test_same_seed_same_bytes_across_processes_and_hash_seeds():
    import os
    import subprocess
    import sys
    from pathlib import Path

    here = Path(__file__).resolve().parent
    code = _SCRIPT.format(root=str(here.parents[1]), here=str(here))
    outs = []
    for hash_seed in ("1", "2"):
        env = {**os.environ, "PYTHONHASHSEED": hash_seed}
        res = subprocess.run(
            [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120
        )
        assert res.returncode == 0, res.stderr
        outs.append(res.stdout)
    assert outs[0] == outs[1] and outs[0].count("\n") == 201


def test_rulebook_shares_compiled_rules_and_stays_bounded():
    from runtime.engine import RuleBook

    book = RuleBook()
    c = pass_commitment()
    p1 = policy("attacker", ("wander", None))
    p2 = policy("attacker", ("wander", None))  # equal value, another object
    assert book.individual((p1,), VOCAB) is book.individual((p2,), VOCAB)
    assert book.commitment(c, VOCAB) is book.commitment(c, VOCAB)
    copies = [c.model_copy() for _ in range(RuleBook.LIMIT + 10)]
    for cc in copies:
        book.commitment(cc, VOCAB)
    assert len(book._cc) <= RuleBook.LIMIT


def test_a_seed_sequence_given_twice_gives_the_same_run():
    import numpy as np
    from rt_fixtures import specs_for

    ss = np.random.SeedSequence(123)
    radio = RadioConfig(loss=0.3, duplicate=0.2, reorder=0.2)
    outs = []
    for _ in range(2):
        world = pass_world()
        sim = Simulation(world, specs_for(world, [pass_commitment()]), radio, seed=ss)
        buf = io.StringIO()
        sim.run(20.0, sink=TraceWriter(buf))
        outs.append(buf.getvalue())
    assert outs[0] == outs[1]
    assert ss.n_children_spawned == 0  # the caller's sequence is not advanced
