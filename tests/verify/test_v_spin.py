"""Cross-check with SPIN: the exported Promela model gives the same verdicts, the same
shortest counterexample lengths (BFS) and the same number of states as the checker.

Per behaviour: one SPIN run per property the checker finds violated (its trail length
must equal ours), and one run with every other asserted property on (no error). gcc at
-O0 keeps the runs short; the state counts are compared on complete searches.
"""

from __future__ import annotations

import shutil
from concurrent.futures import ThreadPoolExecutor

import pytest
from v_helpers import BUG_EXPECT, BUGS, HERE, ROOT, SHIPPED, checked, commitment_of

from relbeh_dsl.export.promela import ASSERTED, to_promela
from relbeh_dsl.verify import CheckOptions, check_commitment
from relbeh_dsl.verify.spin import run_spin

pytestmark = [
    pytest.mark.spin,
    pytest.mark.skipif(
        shutil.which("spin") is None or shutil.which("gcc") is None, reason="spin not on PATH"
    ),
]

CASES = (
    [(f"shipped/{n}", p, CheckOptions(loss=1)) for n, p in sorted(SHIPPED.items())]
    + [
        (f"shipped/{n}+reorder", p, CheckOptions(loss=1, reorder=True))
        for n, p in sorted(SHIPPED.items())
    ]
    + [(f"bug/{n}", BUGS[n], CheckOptions(loss=BUG_EXPECT[n][0])) for n in sorted(BUG_EXPECT)]
)


def _spin(text: str, props: tuple[str, ...]):
    return run_spin(text, props, opt="-O0", hash_bits=20)


@pytest.mark.parametrize("name,path,opts", CASES, ids=[c[0] for c in CASES])
def test_spin_agrees_with_the_checker(name, path, opts):
    res = checked(path, opts)
    text = to_promela(commitment_of(path), opts)
    violated = tuple(p.name for p in res.violated if p.name in ASSERTED)
    proved = tuple(p for p in ASSERTED if p not in violated)
    jobs = [(p,) for p in violated] + ([proved] if proved else [])
    with ThreadPoolExecutor(max_workers=2) as pool:
        runs = list(pool.map(lambda props: _spin(text, props), jobs))
    for props, run in zip(jobs, runs, strict=True):
        if props == proved:
            assert not run.violated, f"SPIN finds a violation among {props}"
            assert run.complete and run.states == res.states  # the same state space
        else:
            (prop,) = props
            assert run.violated, f"SPIN proves {prop}, the checker does not"
            assert run.ticks == res.prop(prop).length, prop
    if name.startswith("bug/"):
        assert BUG_EXPECT[name[4:]][1] in violated


def test_spin_sees_the_same_state_space_with_delay_and_crash():
    path = SHIPPED["pass"]
    opts = CheckOptions(loss=0, dup=True, reorder=True, crash=True)
    res = checked(path, opts)
    run = _spin(
        to_promela(commitment_of(path), opts),
        tuple(p for p in ASSERTED if res.prop(p).status == "proved"),
    )
    assert not run.violated and run.states == res.states


TRIO = {
    "trio": ROOT / "tests" / "runtime" / "trio.rb",
    "trio_tiebreak": HERE / "trio" / "trio_tiebreak.rb",
    "trio_phantom": HERE / "trio" / "trio_phantom.rb",
}
#: SPIN explores the full graph: the checker's symmetry reduction is off to compare counts
#: (tests/verify/test_v_symmetry.py shows the reduced search gives the same verdicts)
TEAM_CASES = [(n, p, CheckOptions(loss=0, symmetry=False)) for n, p in sorted(TRIO.items())] + [
    (
        "trio_tiebreak+crash",
        TRIO["trio_tiebreak"],
        CheckOptions(loss=0, crash=True, symmetry=False),
    ),
    # four robots: an acceptor hears its fellow acceptors in every order, in both (2,952
    # states; before the formation change the export in sender order stored 2,211 of 3,012)
    ("quartet_quick", HERE / "quartet" / "quartet_quick.rb", CheckOptions(loss=0, symmetry=False)),
]


#: role sets (IR 1.3): attack3's receivers[2] with the 'all' barrier over the set and its
#: dual 'any' (promela_phases.partner_part), proved at L = 0; a seeded conflict of the two
#: quantifiers (13 ticks); a variant in which only the kicker ends on 'any', so that a
#: receiver's latch is seen while it stays (the old export, 'any' written as 'all', gave
#: SPIN 8,707 states there for the checker's 3,847); member-local ends (agreement, 14
#: ticks). barrier_alone: a state whose only rule is a barrier, where the export used to
#: drop a latch kept by a lone 'none' reaction (SPIN 145 states for the checker's 190)
ROLE_SETS = {
    "attack3": ROOT / "behaviours" / "attack3.rb",
    "attack3_conflict": HERE / "rolesets" / "attack3_conflict.rb",
    "attack3_kicker_ends": HERE / "rolesets" / "attack3_kicker_ends.rb",
    "attack3_local": HERE / "rolesets" / "attack3_local.rb",
    "barrier_alone": HERE / "phases" / "barrier_alone.rb",
}
TEAM_CASES += [(n, p, CheckOptions(loss=0, symmetry=False)) for n, p in ROLE_SETS.items()]


@pytest.mark.parametrize("name,path,opts", TEAM_CASES, ids=[c[0] for c in TEAM_CASES])
def test_spin_agrees_with_the_checker_on_three_roles_or_more(name, path, opts):
    """The N-robot model: the same verdicts, trail lengths and state counts."""
    test_spin_agrees_with_the_checker(name, path, opts)


def _exported(capsys, path, *args: str) -> str:
    from relbeh_cli import main

    with pytest.raises(SystemExit) as exc:
        main(["compile", str(path), "--format", "promela", *args])
    out, err = capsys.readouterr()
    assert exc.value.code == 0, err
    return out


@pytest.mark.parametrize(
    "path,args,opts",
    [
        (
            SHIPPED["pass"],
            ("--loss", "1", "--dup", "--reorder", "--crash"),
            CheckOptions(loss=1, dup=True, reorder=True, crash=True),
        ),
        (
            TRIO["trio"],
            ("--loss", "0", "--crash"),
            CheckOptions(loss=0, crash=True, symmetry=False),
        ),
    ],
    ids=["pass-L1-dup-reorder-crash", "trio-L0-crash"],
)
def test_compile_promela_options_export_what_check_explores(capsys, path, args, opts):
    """`relbeh compile --format promela` with check's options: SPIN sees the checker's
    state space and finds the checker's violations at the checker's lengths."""
    text = _exported(capsys, path, *args)
    res = check_commitment(commitment_of(path), opts)
    violated = tuple(p.name for p in res.violated if p.name in ASSERTED)
    proved = tuple(p for p in ASSERTED if p not in violated)
    run = _spin(text, proved)
    assert not run.violated and run.complete and run.states == res.states
    for prop in violated:
        run = _spin(text, (prop,))
        assert run.violated and run.ticks == res.prop(prop).length, prop


def test_long_timers_use_wider_counters():
    c = commitment_of(SHIPPED["pass"])
    slow = c.model_copy(update={"params": c.params.model_copy(update={"contact_timeout": 30.0})})
    opts = CheckOptions(loss=0)
    text = to_promela(slow, opts)
    assert "short hd[" in text
    run = _spin(text, ("solitude", "phantom"))
    assert not run.violated and run.states == check_commitment(slow, opts).states
