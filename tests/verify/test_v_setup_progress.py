"""Symmetric requests and the progress property (docs/verification.md, "progress"):
every robot whose request rule holds requests, and while the setup conditions keep
holding a commitment must form. The runtime is run on the same stable worlds."""

from __future__ import annotations

from pathlib import Path

import pytest
from v_helpers import ROOT

from relbeh_dsl.compiler import compile_file
from relbeh_dsl.verify import CheckOptions, check_commitment
from relbeh_dsl.verify.progress import check_progress, exclusive_predicates

HERE = Path(__file__).resolve().parent
BOTH = HERE / "progress" / "both_request.rb"
FIRSTHOME = ROOT / "behaviours" / "firsthome.rb"
SHIPPED = sorted(
    p
    for p in (ROOT / "behaviours").glob("*.rb")
    if (m := compile_file(p).module) is not None and m.commitments
)


def _module(path: Path):
    res = compile_file(path)
    assert res.module is not None
    return res.module


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_every_shipped_behaviour_makes_progress(path):
    m = _module(path)
    for c in m.commitments:
        v = check_progress(c, 0.1, exclusive_predicates(m.vocabulary))
        assert v.status == "proved", (c.name, v.message)
        assert 0 < v.bound_ticks <= 20  # a commitment forms within 2 s


def test_the_seeded_livelock_is_found_and_points_at_the_request_rule():
    m = _module(BOTH)
    (c,) = m.commitments
    res = check_commitment(c, CheckOptions(loss=0), str(BOTH), vocabulary=m.vocabulary)
    p = res.prop("progress")
    assert p.status == "violated" and p.trace is not None
    first = p.trace[0]["robots"]
    assert {r["after"]["state"] for r in first.values()} == {"request"}  # both, tick 1
    assert any("request expired" in e for r in p.trace[12]["robots"].values() for e in r["events"])
    last = p.trace[-1]["robots"]
    assert {r["after"]["state"] for r in last.values()} == {"request"}  # and again
    # every other property holds: the main model (robot 0 requests) cannot see it
    assert [q.name for q in res.violated] == ["progress"]
    (d,) = [d for d in res.diagnostics if d.code == "RB612"]
    line = BOTH.read_text(encoding="utf-8").splitlines()[d.location.line - 1]
    assert "request when ball_visible" in line


def test_firsthome_makes_progress_only_because_has_ball_is_exclusive():
    (c,) = _module(FIRSTHOME).commitments
    assert check_progress(c, 0.1, frozenset()).status == "violated"
    assert check_progress(c, 0.1, frozenset({"has_ball"})).status == "proved"


def test_a_bound_instance_is_not_judged():
    m = _module(FIRSTHOME)
    (c,) = m.commitments
    res = check_commitment(c, CheckOptions(loss=0), vocabulary=m.vocabulary, setup="bound")
    assert "progress" not in {p.name for p in res.properties} and res.ok


def _runtime_commits(path: Path, values: dict[str, dict[str, object]], seconds: float) -> bool:
    """Run the real relational layers on a constant world, no loss, every message read
    at the next tick; True when some robot commits."""
    from runtime.blackboard import Blackboard
    from runtime.commitment import CompiledCommitment, Relational
    from runtime.conditions import ConditionCompiler, Ctx

    m = _module(path)
    (c,) = m.commitments
    rels = {}
    for robot, vals in values.items():
        bb = Blackboard(robot)
        for k, v in vals.items():
            if k != "player_role":
                bb.set(k, v, 0.0)
        ctx = Ctx(robot, bb, None)
        ctx.player_role = vals.get("player_role", "attacker")
        cc = CompiledCommitment(c, ConditionCompiler(m.vocabulary))
        rels[robot] = Relational(robot, (cc,), ctx, lambda name: None)
    air: list = []
    for k in range(round(seconds / 0.1)):
        t = round(k * 0.1, 6)
        for msg in air:
            for robot, rel in rels.items():
                if robot != msg.sender and msg.to in (None, robot):
                    rel.receive(msg, t)
        air = [o for rel in rels.values() if (o := rel.decide(t)) is not None]
        if any(rel.committed and rel.ctx.role == c.initiator for rel in rels.values()):
            return True
    return False


def test_the_runtime_livelocks_where_the_check_says_so():
    both = {"ball.visible": True, "ball.controlled": False}
    assert not _runtime_commits(BOTH, {"a": both, "b": both}, 30.0)
    # one robot sees the ball: it requests, the other accepts at once
    assert _runtime_commits(BOTH, {"a": both, "b": {**both, "ball.visible": False}}, 2.0)


def test_the_runtime_commits_where_has_ball_is_exclusive():
    for who in ("a", "b"):
        vals = {r: {"ball.controlled": r == who} for r in "ab"}
        assert _runtime_commits(FIRSTHOME, vals, 2.0)


def test_the_livelock_trace_replays_in_the_runtime(capsys, tmp_path):
    """`--save-trace` then `relbeh run --from-trace`: the runtime takes the same 17
    ticks, both robots requesting again after their requests expired."""
    from relbeh_cli import main
    from relbeh_cli.replay import run_from_trace

    path = tmp_path / "livelock.json"
    with pytest.raises(SystemExit):
        main(["check", str(BOTH), "--loss", "0", "--save-trace", str(path)])
    capsys.readouterr()
    res = run_from_trace(path)
    assert res.reproduced and len(res.ticks) == 17
    assert res.ticks[-1].runtime == {"A": "request", "B": "request"}
