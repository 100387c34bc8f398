"""Symmetry reduction: the search that keeps one state per renaming of the acceptors
gives the same verdicts and shortest counterexample lengths as the full search, its
traces are real runs, and the renaming it relies on is a symmetry of the model."""

from __future__ import annotations

import pytest
from v_helpers import HERE, ROOT, commitment_of

from relbeh_dsl.verify import CheckOptions, check_commitment
from relbeh_dsl.verify.explore import choices_of, explore, successor_code
from relbeh_dsl.verify.paths import concrete_path
from relbeh_dsl.verify.team import TeamModel

TRIO = {
    "trio": ROOT / "tests" / "runtime" / "trio.rb",
    **{p.stem: p for p in sorted((HERE / "trio").glob("*.rb"))},
}
QUARTET = HERE / "quartet" / "quartet.rb"
CASES = [(n, p, CheckOptions(loss=0)) for n, p in TRIO.items()] + [
    ("trio+crash", TRIO["trio"], CheckOptions(loss=0, crash=True)),
    ("quartet", QUARTET, CheckOptions(loss=0)),
]


def _verdicts(res) -> dict:
    return {p.name: (p.status, p.length) for p in res.properties}


@pytest.mark.parametrize("name,path,opts", CASES, ids=[c[0] for c in CASES])
def test_the_reduced_search_gives_the_full_searchs_verdicts(name, path, opts) -> None:
    c = commitment_of(path)
    full = check_commitment(c, CheckOptions(**{**opts.__dict__, "symmetry": False}))
    reduced = check_commitment(c, opts)
    assert _verdicts(reduced) == _verdicts(full)
    # an orbit has at most (N-1)! states, and some have more than one
    n = len(c.roles)
    assert full.states / (2 if n == 3 else 6) <= reduced.states < full.states
    for p in reduced.properties:
        if p.trace is not None:  # a trace is a run: each tick starts where the last ended
            for a, b in zip(p.trace, p.trace[1:], strict=False):
                assert {k: r["after"] for k, r in a["robots"].items()} == {
                    k: r["before"] for k, r in b["robots"].items()
                }


def test_two_roles_have_no_symmetry_and_the_same_graph() -> None:
    c = commitment_of(ROOT / "behaviours" / "pass.rb")
    assert TeamModel(c, CheckOptions()).symmetries() == ()
    on = check_commitment(c, CheckOptions(loss=1))
    off = check_commitment(c, CheckOptions(loss=1, symmetry=False))
    assert (on.states, on.transitions) == (off.states, off.transitions)


def test_the_renaming_commutes_with_every_tick() -> None:
    """For a state s of every orbit (crash on, so a crashed robot is renamed too): the
    successors of the renamed s are the renamed successors of s."""
    c = commitment_of(TRIO["trio_phantom"])
    g = explore(TeamModel(c, CheckOptions(loss=0, crash=True)), 4000)
    lay = g.layout
    assert lay.perms == ((0, 2, 1),)
    renamed = 0
    for i in range(0, len(g.codes), 5):
        code = g.codes[i]
        twin = lay.image(code, 0)
        renamed += twin != code
        assert lay.image(twin, 0) == code  # an involution
        after = {lay.image(successor_code(g, code, ch), 0) for ch in choices_of(g, code)}
        assert after == {successor_code(g, twin, ch) for ch in choices_of(g, twin)}
    assert renamed > 100


def test_every_renaming_of_four_robots_commutes_with_every_tick() -> None:
    """Four robots: every permutation of the three acceptors (an acceptor hears its two
    fellows in either order, so their names decide nothing)."""
    g = explore(TeamModel(commitment_of(QUARTET), CheckOptions(loss=0)), 1500)
    lay = g.layout
    assert len(lay.perms) == 5
    for i in range(0, len(g.codes), 11):
        code = g.codes[i]
        after = {successor_code(g, code, ch) for ch in choices_of(g, code)}
        for k in range(5):
            twin = lay.image(code, k)
            want = {lay.image(a, k) for a in after}
            assert want == {successor_code(g, twin, ch) for ch in choices_of(g, twin)}


def test_a_reduced_path_ends_in_the_stored_state() -> None:
    c = commitment_of(TRIO["trio_phantom"])
    g = explore(TeamModel(c, CheckOptions(loss=0)))
    for j in range(0, len(g.codes), 37):
        steps = concrete_path(g, j)
        assert len(steps) == g.depth[j]
        codes = [code for code, _ in steps]
        nexts = [successor_code(g, code, ch) for code, ch in steps]
        assert codes[1:] == nexts[:-1]
        if steps:
            assert nexts[-1] == g.codes[j] and codes[0] == g.codes[0]
