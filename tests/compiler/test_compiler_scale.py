"""No shape of input makes the compiler superlinear: for long conditions, long state
chains, many roles, many rules and many behaviours, compiling 4x the input costs well
under 16x (quadratic) — measured against a bare Lark parse of the same text, so a
loaded machine slows both sides alike. Found by this test and fixed: list membership
in role, column and end-state bookkeeping, per-state graph searches, per-lookup scans
of the table, and model equality over every atom of a condition."""

from __future__ import annotations

import time

import pytest
from comp_helpers import MINIMAL
from lark import Lark

from relbeh_dsl.compiler import compile_source
from relbeh_dsl.grammar import grammar_text


def _with_rules(rules: str) -> str:
    return MINIMAL.replace("    failed from *", rules + "\n    failed from *")


def chain(n: int) -> str:
    decls = "go after accept\n" + "\n".join(
        f"    s{i} after {'go' if i == 0 else f's{i - 1}'}" for i in range(n)
    )
    rules = "\n".join(f"    s{i} when me == kicker and has_ball" for i in range(n))
    text = _with_rules(rules).replace("go after accept", decls)
    cols = ", ".join(["go", *(f"s{i}" for i in range(n))])
    return (
        text.replace("states:   go", f"states:   {cols}")
        .replace("kicker:   standBy", "kicker:   " + ", ".join(["standBy"] * (n + 1)))
        .replace("receiver: intercept", "receiver: " + ", ".join(["intercept"] * (n + 1)))
    )


def phased(n: int) -> str:
    """A chain whose every state repeats (``again``), with barriers and priorities."""
    text = chain(n)
    again = "\n".join(f"    s{i} again after s{i}" for i in range(n))
    rules = "\n".join(
        f"    s{i} from s{i} priority {i % 7} when all[receiver] ball_visible" for i in range(n)
    )
    text = text.replace("    s0 after go", f"    s0 after go\n{again}")
    return text.replace("    failed from *", rules + "\n    failed from *")


def disjunction(n: int) -> str:
    terms = " or ".join(f"ball_distance < {i}m" for i in range(n))
    return MINIMAL.replace("request when has_ball", f"request when {terms}")


def conjunction(n: int) -> str:
    terms = " and ".join(f"near(point({i}, 0), 1m)" for i in range(n))
    return MINIMAL.replace("request when has_ball", f"request when {terms}")


def roles(n: int) -> str:
    extra = ", ".join(f"r{i}" for i in range(n))
    return MINIMAL.replace("roles kicker, receiver", f"roles kicker, receiver, {extra}")


def rules(n: int) -> str:
    return _with_rules("\n".join(["    done when me == receiver and has_ball"] * n))


def behaviours(n: int) -> str:
    return "\n".join(MINIMAL.replace("behaviour b {", f"behaviour b{i} {{") for i in range(n))


SHAPES = {
    "chain": (chain, 150),
    "phased": (phased, 100),
    "disjunction": (disjunction, 250),
    "conjunction": (conjunction, 150),
    "roles": (roles, 1000),
    "rules": (rules, 250),
    "behaviours": (behaviours, 25),
}


def _best(fn, repeat: int = 3) -> float:
    """Least CPU time of a few runs (other processes on the machine do not count)."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.process_time()
        fn()
        best = min(best, time.process_time() - t0)
    return best


@pytest.fixture(scope="module")
def bare() -> Lark:
    return Lark(grammar_text(), parser="lalr")


@pytest.mark.parametrize("shape", sorted(SHAPES))
def test_compile_cost_grows_linearly(shape, bare):
    make, n = SHAPES[shape]
    small, large = make(n), make(4 * n)
    assert compile_source(small, "s.rb", pause_gc=True).module is not None  # warm caches, sanity
    relative = []
    for text in (small, large):
        t_compile = _best(lambda text=text: compile_source(text, "s.rb", pause_gc=True))
        t_parse = _best(lambda text=text: bare.parse(text))
        relative.append(t_compile / t_parse)
    # linear: the compile/parse ratio stays put; quadratic would multiply it by ~4
    assert relative[1] < 2.5 * relative[0] + 1, relative
