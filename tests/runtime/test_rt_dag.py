"""The commitment DAG indices on random DAGs: ahead/behind are each other's mirror,
never both ways, and the rank used for "furthest ahead" grows along every edge."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st
from rt_fixtures import VOCAB

from relbeh_dsl import ir
from runtime.commitment import CompiledCommitment
from runtime.conditions import ConditionCompiler


@st.composite
def dags(draw):
    n = draw(st.integers(1, 7))
    names = [f"s{i}" for i in range(n)]
    states = [
        ir.CommitmentState(name="request", phase=ir.Phase.SETUP),
        ir.CommitmentState(name="accept", phase=ir.Phase.SETUP, predecessors=("request",)),
    ]
    for i, name in enumerate(names):
        earlier = ["accept", *names[:i]]
        preds = draw(st.lists(st.sampled_from(earlier), min_size=1, max_size=3, unique=True))
        states.append(ir.CommitmentState(name=name, phase=ir.Phase.LOOP, predecessors=tuple(preds)))
    ends = []
    for end in ("done", "failed"):
        srcs = draw(st.lists(st.sampled_from(names), min_size=1, max_size=n, unique=True))
        states.append(ir.CommitmentState(name=end, phase=ir.Phase.END, predecessors=tuple(srcs)))
        ends.append(
            ir.SwitchRule(
                id=f"c.{end}", target=end, sources=tuple(srcs), condition=ir.BoolConst(value=True)
            )
        )
    return ir.Commitment(
        name="c",
        roles=("a", "b"),
        initiator="a",
        states=tuple(states),
        setup=(),
        rules=tuple(ends),
        table=(),
    )


@settings(max_examples=200, deadline=None)
@given(dags())
def test_ahead_and_behind_mirror_each_other_and_rank_grows(c):
    cc = CompiledCommitment(c, ConditionCompiler(VOCAB))
    names = [s.name for s in c.states]
    for x in names:
        assert x not in cc.ahead[x] and x not in cc.behind[x]
        for y in names:
            assert (x in cc.ahead[y]) == (y in cc.behind[x])
            assert not (x in cc.ahead[y] and y in cc.ahead[x])
    for a, outs in cc.edges.items():
        for b in outs:
            assert b in cc.ahead[a] and cc.rank[b] > cc.rank[a]
    assert cc.ahead["request"] >= set(names) - {"request"}
