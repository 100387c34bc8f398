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
from v_helpers import BUG_EXPECT, BUGS, SHIPPED, checked, commitment_of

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


def test_long_timers_use_wider_counters():
    c = commitment_of(SHIPPED["pass"])
    slow = c.model_copy(update={"params": c.params.model_copy(update={"contact_timeout": 30.0})})
    opts = CheckOptions(loss=0)
    text = to_promela(slow, opts)
    assert "short hA, tA;" in text
    run = _spin(text, ("solitude", "phantom"))
    assert not run.violated and run.states == check_commitment(slow, opts).states
