"""Compositional checking of nested commitments (IR 1.3; docs/verification.md,
"Nested commitments").

An outer commitment whose cells run inner commitments is checked in two parts, each by
the one verifier core unchanged:

* every inner commitment **on its own**, as a bound instance runs it (docs/protocol.md):
  :func:`bound_variant` replaces its setup rules by one free atom, ``cell_entered`` (the
  binding is the setup condition; the robot of the initiator role requests when its
  outer enters the cell, the others accept once they are there too);
* the outer with each nested cell read as the primitive ``C`` whose status the free
  world chooses at every tick (running, success or failure): the IR already says so
  (``TableCell.primitive`` is ``C()``), so the outer's check is the ordinary one.

:func:`outcomes` summarises what the inner check proved the outer may rely on: which
ends are reachable, the shortest time to each, and whether its time is bounded.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterator
from dataclasses import dataclass

from relbeh_dsl import ir
from relbeh_dsl.verify.conditions import inline_definitions
from relbeh_dsl.verify.explore import Graph, explore
from relbeh_dsl.verify.model import CheckOptions
from relbeh_dsl.verify.properties import CheckResult, check_commitment
from relbeh_dsl.verify.team import TeamModel

__all__ = [
    "BOUND_ATOM",
    "Outcomes",
    "bound_variant",
    "bound_variants",
    "check_nested",
    "inner_commitments",
    "outcomes",
]

#: the free atom that stands for "my outer has entered the cell" in a bound variant
BOUND_ATOM = "cell_entered"


def inner_commitments(c: ir.Commitment) -> Iterator[tuple[str, ir.Commitment]]:
    """``(outer name, inner commitment)`` for every commitment ``c``'s cells run, at
    any depth, each inner name once (depth first)."""
    seen: set[str] = set()
    todo = [(c.name, i) for i in reversed(c.inner)]
    while todo:
        outer, inner = todo.pop()
        if inner.name in seen:
            continue
        seen.add(inner.name)
        yield outer, inner
        todo.extend((inner.name, i) for i in reversed(inner.inner))


def bound_variant(inner: ir.Commitment, outer: str) -> ir.Commitment:
    """``inner`` as a nested cell runs it: named ``<outer>/<inner>``, its setup rules
    replaced by the free atom :data:`BOUND_ATOM` (no other change: every switch rule,
    table cell and parameter is the inner commitment's own)."""
    atom = ir.PredicateCall(name=BOUND_ATOM)
    setup = (
        ir.SetupRule(id=f"{inner.name}.request.bound", kind="request", condition=atom),
        ir.SetupRule(id=f"{inner.name}.accept.bound", kind="accept", condition=atom),
    )
    return inner.model_copy(update={"name": f"{outer}/{inner.name}", "setup": setup})


@dataclass(frozen=True)
class Outcomes:
    """What a proved inner commitment offers its outer: the ends some run reaches (all
    robots out with that outcome), the fewest ticks to each (None: unreachable), and
    the most ticks any run takes (None: unbounded, a run may wait on the world)."""

    name: str
    done: int | None
    failed: int | None
    longest: int | None
    states: int
    #: the most ticks one robot's instance runs on after a partner's ended or crashed
    #: (the solitude bound): how far apart in time the cell's outcomes may come
    apart: int = 0

    def to_json(self) -> dict[str, object]:
        return {
            "commitment": self.name,
            "done_after": self.done,
            "failed_after": self.failed,
            "longest": self.longest,
            "apart": self.apart,
            "states": self.states,
        }

    def text(self, tick: float) -> str:
        def t(n: int | None) -> str:
            return "unreachable" if n is None else f"{n} ticks ({n * tick:.1f}s)"

        longest = (
            "unbounded (a run may wait on the world)" if self.longest is None else t(self.longest)
        )
        return (
            f"done at the earliest after {t(self.done)}, failed after {t(self.failed)}, "
            f"longest {longest}; the robots' ends at most {t(self.apart)} apart"
        )


def outcomes(
    bound: ir.Commitment, options: CheckOptions, vocabulary: ir.Vocabulary | None = None
) -> Outcomes:
    """Explore ``bound`` (a :func:`bound_variant`) and measure its outcomes."""
    model = TeamModel(inline_definitions(bound, vocabulary), options)
    g = explore(model, options.max_states)
    return _measure(bound.name, g)


def _measure(name: str, g: Graph) -> Outcomes:
    lay, m = g.layout, g.model
    n = len(g.codes)
    sts = [loc.st for loc in lay.locs]

    def ends(c: int) -> tuple[bool, set[int]]:
        qs: set[int] = set()
        for x in range(m.R):
            st = sts[c >> lay.g_shift[x] & lay.m_loc]
            if st < m.N:
                return False, qs
            qs.add(st)
        return True, qs

    start, succ = g.succ_start, g.succ
    done = failed = None
    final = [False] * n
    for i, c in enumerate(g.codes):
        out, qs = ends(c)
        final[i] = out
        if out and m.Q_DONE in qs and m.Q_FAILED not in qs:
            done = g.depth[i] if done is None else min(done, g.depth[i])
        if out and m.Q_FAILED in qs and m.Q_DONE not in qs:
            failed = g.depth[i] if failed is None else min(failed, g.depth[i])
    return Outcomes(name, done, failed, _longest(n, start, succ, final), n, g.max_alone)


def _longest(n: int, start, succ, final: list[bool]) -> int | None:
    """The longest path from state 0 to a final state over non-final states, or None
    when a cycle among non-final states is reachable (Kahn's order on them)."""
    indeg = [0] * n
    for v in range(n):
        if final[v]:
            continue
        for k in range(start[v], start[v + 1]):
            w = succ[k]
            if w != v:
                indeg[w] += 1
            else:
                return None  # a self-loop: a tick that changes nothing can repeat
    order = deque(v for v in range(n) if indeg[v] == 0)
    best = [-1] * n
    best[0] = 0
    seen = 0
    longest = 0
    while order:
        v = order.popleft()
        seen += 1
        if final[v]:
            longest = max(longest, best[v])
            continue
        for k in range(start[v], start[v + 1]):
            w = succ[k]
            if best[v] >= 0:
                best[w] = max(best[w], best[v] + 1)
            indeg[w] -= 1
            if indeg[w] == 0:
                order.append(w)
    return longest if seen == n else None


def check_nested(
    c: ir.Commitment,
    options: CheckOptions,
    file: str,
    vocabulary: ir.Vocabulary | None = None,
) -> list[tuple[CheckResult, Outcomes]]:
    """Check every inner commitment of ``c`` on its own (its bound variant), with the
    outcomes the outer's proof reads the cell by; empty for a commitment that runs none.
    The outer itself is checked by :func:`~relbeh_dsl.verify.check_commitment` as it
    stands (its nested cells are primitives of a free status there)."""
    out = []
    for bound in bound_variants(c):
        res = check_commitment(bound, options, file, None, vocabulary, setup="bound")
        out.append((res, outcomes(bound, options, vocabulary)))
    return out


def bound_variants(c: ir.Commitment) -> Iterator[ir.Commitment]:
    """The bound variant of every commitment ``c``'s cells run, at any depth: what the
    compositional proof checks on its own (``relbeh check``, and ``--tolerance``)."""
    for outer, inner in inner_commitments(c):
        yield bound_variant(inner, outer)
