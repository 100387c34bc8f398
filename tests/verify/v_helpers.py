"""Shared helpers of the verifier tests: paths, compiling, a cached checker."""

from __future__ import annotations

from functools import cache
from pathlib import Path

from relbeh_dsl import ir
from relbeh_dsl.compiler import compile_file
from relbeh_dsl.verify import CheckOptions, CheckResult, check_commitment

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent


def _declares_a_commitment(path: Path) -> bool:
    res = compile_file(path)
    return res.module is not None and bool(res.module.commitments)


def _extended(path: Path) -> bool:
    """Repeatable phases or barriers (IR 1.2): test_v_phases checks these files, SPIN's
    cross-check included (their proofs have their own budget)."""
    c = compile_file(path).module.commitments[0]
    return bool(c.back_edges() or c.barriers())


#: every shipped file that declares a commitment (policies and organisation have none)
SHIPPED = {
    p.stem: p
    for p in sorted((ROOT / "behaviours").glob("*.rb"))
    if _declares_a_commitment(p) and not _extended(p)
}
BUGS = {p.stem: p for p in sorted((HERE / "bugs").glob("*.rb"))}
#: seeded bugs for the graph properties (not SPIN assertions)
GRAPH_BUGS = {"trap": ("trap", "reachability")}

#: seeded bug -> (loss budget, the property it breaks, shortest counterexample in ticks)
BUG_EXPECT = {
    "missing_reaction": (0, "completeness", 5),
    "no_tiebreak": (0, "agreement", 7),
    "repeat_max_low": (2, "inform", 6),
    "timeout_short": (1, "spurious", 9),
    "phantom": (1, "phantom", 3),
    "thesis_pass": (0, "agreement", 7),
}


@cache
def commitment_of(path: Path) -> ir.Commitment:
    res = compile_file(path)
    assert res.module is not None, [d.message for d in res.diagnostics]
    (c,) = res.module.commitments
    return c


@cache
def checked(path: Path, options: CheckOptions = CheckOptions(loss=1)) -> CheckResult:
    """check's verdicts with the module's vocabulary (its exclusive predicates)."""
    res = compile_file(path)
    assert res.module is not None
    return check_commitment(
        commitment_of(path), options, str(path), vocabulary=res.module.vocabulary
    )
