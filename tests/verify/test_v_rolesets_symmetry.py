"""A role set under the acceptors' symmetry reduction (verify11's TeamModel.symmetries,
docs/verification.md, "Symmetry" and "Role sets"): the reduced search gives the same
verdict and the same shortest counterexample length as the full one on the role-set
examples and their seeded bugs, with fewer states (relbeh_dsl/verify/layout.py,
issue 11).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from relbeh_dsl.compiler import compile_file
from relbeh_dsl.verify import CheckOptions, check_commitment
from relbeh_dsl.verify.rolesets import fixed_sizes

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).with_name("rolesets")
CASES = [
    (ROOT / "behaviours" / "attack3.rb", "attack3"),
    (HERE / "attack3_conflict.rb", "attack3_conflict"),
    (HERE / "attack3_local.rb", "attack3_local"),
    (HERE / "squad.rb", "squad"),
]


@pytest.mark.parametrize(("path", "name"), CASES, ids=[n for _, n in CASES])
def test_reduced_and_full_checks_agree_on_verdicts_and_shortest_lengths(path, name):
    res = compile_file(path)
    assert res.ok
    for c in fixed_sizes(res.module.commitment(name)):
        got = {}
        for sym in (True, False):
            r = check_commitment(
                c, CheckOptions(loss=0, symmetry=sym), str(path), vocabulary=res.module.vocabulary
            )
            assert r.complete
            got[sym] = (r.states, [(p.name, p.status, p.length) for p in r.properties])
        assert got[True][1] == got[False][1], c.name
        if len(c.roles) == 3:  # two acceptors: one renaming, about half the states
            assert got[True][0] < 0.6 * got[False][0], (c.name, got[True][0], got[False][0])
