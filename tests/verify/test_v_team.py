"""The joint model (:mod:`relbeh_dsl.verify.team`): its reductions, the N-ary protocol
rules one by one, and the three-role fixtures' verdicts."""

from __future__ import annotations

from pathlib import Path

import pytest
from v_helpers import commitment_of

from relbeh_dsl.verify import CheckOptions, check_commitment
from relbeh_dsl.verify.explore import Stepper, explore
from relbeh_dsl.verify.model import F_SEND
from relbeh_dsl.verify.team import Local, TeamModel

HERE = Path(__file__).resolve().parent
TRIO = HERE.parent / "runtime" / "trio.rb"
TRIO_FIXED = HERE / "trio" / "trio_tiebreak.rb"
TRIO_PHANTOM = HERE / "trio" / "trio_phantom.rb"


def test_the_reductions_keep_every_verdict():
    c = commitment_of(TRIO)
    for opts in (CheckOptions(loss=0), CheckOptions(loss=0, crash=True)):
        full = explore(TeamModel(c, opts, reduce=False))
        small = explore(TeamModel(c, opts))
        # at L = 0 without a crash nobody sends to a robot that left (a lapsed accept
        # sends nothing), so only the crash gives the reductions something to merge
        assert (
            len(small.codes) < len(full.codes)
            if opts.crash
            else len(small.codes) <= len(full.codes)
        )
        assert {k: full.depth[w.state] for k, w in full.violations.items()} == {
            k: small.depth[w.state] for k, w in small.violations.items()
        }
        assert full.max_alone == small.max_alone


# ----------------------------------------------------------------- protocol rules


def _model(path=TRIO_FIXED, **kw) -> TeamModel:
    return TeamModel(commitment_of(path), CheckOptions(**{"loss": 0, **kw}))


def _requesting(m: TeamModel, bind=(0, -1, -1), kn=None) -> tuple:
    kn = kn or (m.NONE,) * 3
    return Local(m.REQ, 0, kn, (0, 0, 0), 1, 0, 2, bind, (), -1, None, 0)


def test_an_acceptor_takes_the_first_role_the_request_shows_unfilled():
    m = _model()
    pend = (0, 1, -1)  # role a already filled by robot B
    idle = Local(
        m.IDLE,
        -1,
        (m.NONE,) * 3,
        (0, 0, 0),
        0,
        0,
        1,
        (-1,) * 3,
        (),
        -1,
        pend,
        m.timers.min_gap,
    )
    accepted = [o for o in m.robot_options(2, idle, ()) if o[3] & F_SEND]
    (o,) = accepted
    assert o[0][0] == m.ACC and o[0][1] == 2 and o[0][7] == (0, 1, 2)  # role b, roles known
    assert m.msgs[o[1]] == (m.ACC, 2, None)


def test_the_initiator_hears_two_claims_for_one_role_in_either_order():
    m = _model()
    acc = m.msg(m.ACC, 1, None)  # both B and C accept role a in the same tick
    blocks = (((1, acc, 1),), ((2, acc, 1),))
    winners = {o[0][7][1] for o in m.robot_options(0, _requesting(m), blocks)}
    assert winners == {1, 2}


def test_a_superseded_robot_waits_min_time_diff_before_accepting_again():
    m = _model()
    g = m.timers.min_gap
    assert g == 4  # setup.minTimeDiff 0.4 s
    mine = Local(
        m.ACC, 1, (m.REQ, m.NONE, m.NONE), (3, 3, 3), 1, 0, 0, (0, 2, -1), (0,), -1, None, 0
    )
    req = m.msg(m.REQ, 0, (0, 1, -1))  # the initiator names B for role a; I am C
    (o,) = m.robot_options(2, mine, (((0, req, 1),),))
    idle = o[0]
    assert idle[0] == m.IDLE and idle[1] == -1 and idle[11] == 0  # no pending, waiting
    hear = (((0, m.msg(m.REQ, 0, (0, 1, -1)), 1),),)
    loc = idle
    for tick in range(1, g + 1):
        opts = m.robot_options(2, loc, hear)
        accepts = [x for x in opts if x[0][0] == m.ACC]
        assert bool(accepts) == (tick >= g), tick
        loc = next(x for x in opts if x[0][0] == m.IDLE)[0]
    assert accepts[0][0][1] == 2  # the role still unfilled: b


def test_a_request_with_a_to_heuristic_goes_to_the_addressee_alone():
    c = commitment_of(TRIO_FIXED)
    rule = next(s for s in c.setup if s.kind == "request")
    addressed = c.model_copy(
        update={
            "setup": tuple(
                s if s is not rule else s.model_copy(update={"to": "pass_partner"}) for s in c.setup
            )
        }
    )
    m = TeamModel(addressed, CheckOptions(loss=0))
    step = Stepper(m)
    first = {s for s in step.successors(m.initial()) if s[0][0][0] == m.REQ}
    assert len(first) == 2  # to B or to C
    for s in first:
        to = s[0][0][9]
        carrying = {m.channels[i][1] for i, ch in enumerate(s[1]) if ch[0] >= 0}
        assert carrying == {to}
    # only the addressee can ever answer: the other role stays unfilled, nothing runs
    res = check_commitment(addressed, CheckOptions(loss=0))
    assert res.prop("reachability").status == "violated"
    assert "go" in res.prop("reachability").message


def test_follow_takes_the_furthest_ahead_and_breaks_ties_by_the_partner_heard_first():
    m = _model()
    go, done, failed = m.index["go"], m.index["done"], m.index["failed"]
    assert m.rank[done] == m.rank[failed]
    for order, want in (((0, 2), done), ((2, 0), failed)):
        kn = (done, m.NONE, failed)
        loc = Local(go, 1, kn, (1, 1, 1), 1, 0, 0, (0, 1, 2), order, -1, None, 0)
        (o,) = m.robot_options(1, loc, ())
        assert o[0][0] == want


# ----------------------------------------------------------------- the fixtures


def test_the_three_role_fixture_ends_done_and_failed_with_no_loss():
    res = check_commitment(commitment_of(TRIO), CheckOptions(loss=0), str(TRIO))
    # 1,443 without symmetry (2,913 before the late-joiner fix); B and C swapped are one;
    # 765 before a lapsed accept went silent (docs/protocol.md, step 3.2)
    assert res.complete and res.states == 764
    p = res.prop("agreement")
    assert p.status == "violated" and p.length == 10
    ends = {r["after"]["state"] for r in p.trace[-1]["robots"].values()}
    assert ends == {"left(done)", "left(failed)"}
    assert set(p.rules) == {"trio.done.1", "trio.failed.1"}
    assert not any(ch.get("lost") for t in p.trace for ch in t["channels"].values())
    assert [q.name for q in res.violated] == ["agreement"]
    (d,) = [d for d in res.diagnostics if d.code == "RB605"]
    assert "tiebreak" in " ".join(d.notes)


def test_the_tiebreak_fixes_it():
    res = check_commitment(commitment_of(TRIO_FIXED), CheckOptions(loss=0))
    assert res.ok, [p.message for p in res.violated]
    assert res.prop("solitude").bound_s == pytest.approx(1.2)


def test_a_crashed_robot_leaves_the_others_unable_to_tiebreak():
    """Three roles only: with the initiator crashed nobody is known ended by all, so
    the survivors quit on lost contact, each keeping its own end state."""
    res = check_commitment(commitment_of(TRIO_FIXED), CheckOptions(loss=0, crash=True))
    p = res.prop("agreement")
    assert p.status == "violated" and p.length == 23
    last = p.trace[-1]["robots"]
    crashed = [r for r in last.values() if r["after"].get("crashed")]
    assert len(crashed) == 1
    assert {r["after"]["state"] for r in last.values() if not r["after"].get("crashed")} == {
        "left(done)",
        "left(failed)",
    }
    sol = res.prop("solitude")
    assert sol.status == "proved" and sol.bound_s == pytest.approx(1.6)  # timeout + a tick


def test_a_seeded_three_role_bug_is_found_with_the_shortest_trace():
    res = check_commitment(commitment_of(TRIO_PHANTOM), CheckOptions(loss=0), str(TRIO_PHANTOM))
    p = res.prop("phantom")
    assert p.status == "violated" and p.length == 14
    assert [t["tick"] for t in p.trace] == list(range(1, 15))
    last = p.trace[-1]["robots"]
    assert last["A"]["after"]["state"] == "left(none)"  # the initiator never committed
    assert {last["B"]["after"]["state"], last["C"]["after"]["state"]} == {"go"}
    (d,) = [d for d in res.diagnostics if d.code == "RB607"]
    line = Path(d.file).read_text(encoding="utf-8").splitlines()[d.location.line - 1]
    assert d.file == str(TRIO_PHANTOM) and "go when a.state == accept" in line
    # a crash makes it shorter: the initiator stops before it has heard every accept
    assert (
        check_commitment(commitment_of(TRIO_PHANTOM), CheckOptions(loss=0, crash=True))
        .prop("phantom")
        .length
        == 7
    )


def test_three_role_results_are_deterministic_to_the_byte():
    import json

    c = commitment_of(TRIO)
    a = check_commitment(c, CheckOptions(loss=0, crash=True)).to_json()
    b = check_commitment(c, CheckOptions(loss=0, crash=True)).to_json()
    a.pop("seconds"), b.pop("seconds")
    assert json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)


def test_more_faults_mean_more_states_and_the_budget_still_holds():
    c = commitment_of(TRIO)
    sizes = [
        check_commitment(c, o).states
        for o in (CheckOptions(loss=0), CheckOptions(loss=0, crash=True))
    ]
    assert sizes[0] < sizes[1]
    res = check_commitment(c, CheckOptions(loss=1, max_states=5000))
    assert not res.complete and res.states == 5000 and not res.ok
    assert any(d.code == "RB609" for d in res.diagnostics)
