"""What the relational layer precomputes once per IR commitment (docs/protocol.md).

:class:`CompiledCommitment` holds the state DAG as *ahead*/*behind* reachability sets, a
rank for "furthest ahead", the back edges of repeatable phases, the barriers' latch bits,
switch rules indexed by source state (highest priority first), setup rules, the role
table and the comm parameters as plain floats. No pydantic object is touched on the hot
path; :class:`runtime.commitment.Relational` only reads these indices.
"""

from __future__ import annotations

from collections import deque
from typing import TYPE_CHECKING

from relbeh_dsl.ir_common import ACCEPT, DONE, END_STATES, FAILED, REQUEST
from runtime.conditions import Barriers, Cond, ConditionCompiler

if TYPE_CHECKING:
    from relbeh_dsl import ir

_EPS = 1e-9


class CompiledCommitment:
    """Indices built once from an IR commitment (read-only afterwards)."""

    def __init__(self, c: ir.Commitment, comp: ConditionCompiler) -> None:
        self.ir = c
        self.name = c.name
        self.roles = tuple(c.roles)
        self.role_index = {r: i for i, r in enumerate(self.roles)}
        self.initiator = c.initiator
        #: role sets (IR 1.3): the optional members, absent unless bound by the time
        #: the required roles are (docs/protocol.md, "Role sets")
        self.optional = frozenset(m for rs in c.role_sets for m in rs.members[rs.low :])
        self.required_idx = tuple(i for i, r in enumerate(self.roles) if r not in self.optional)
        p = c.params
        self.contact_repeat = float(p.contact_repeat)
        self.contact_timeout = float(p.contact_timeout)
        self.repeat_max = int(p.repeat_max)
        self.request_timeout = float(p.request_timeout)
        self.min_time_diff = float(p.setup_min_time_diff)
        self.timeout_eps = self.contact_timeout + _EPS  # "more than contact.timeout"
        self.repeat_eps = self.contact_repeat - _EPS  # "at least contact.repeat"
        self.tiebreak = c.tiebreak
        self.states = tuple(s.name for s in c.states)
        self.phase = {s.name: s.phase.value for s in c.states}
        self.loop_states = frozenset(c.loop_states)
        self.end_states = frozenset(END_STATES)

        #: back edges ('X again after Y'): taking one starts a new phase
        self.back = c.back_edges()
        self.phased = bool(self.back)
        edges: dict[str, set[str]] = {s: set() for s in self.states}
        for s in (REQUEST, ACCEPT, DONE, FAILED):
            edges.setdefault(s, set())
        edges[REQUEST].add(ACCEPT)
        for st in c.states:
            for pred in st.predecessors:
                edges.setdefault(pred, set()).add(st.name)
        for r in c.rules:
            for src in r.sources:
                if (src, r.target) not in self.back:
                    edges.setdefault(src, set()).add(r.target)
        self.edges = {k: frozenset(v) for k, v in edges.items()}
        self.ahead = {s: _reachable(self.edges, s) for s in self.edges}
        self.behind = {
            s: frozenset(x for x in self.edges if s in self.ahead[x]) for s in self.edges
        }
        self.rank = _ranks(self.edges)
        if self.phased:  # an end state is ahead of a loop state it is reachable from
            moves = {k: set(v) for k, v in self.edges.items()}
            for src, dst in self.back:
                moves[src].add(dst)
            frozen = {k: frozenset(v) for k, v in moves.items()}
            self.end_ahead = {
                s: frozenset(_reachable(frozen, s) & self.end_states) for s in self.edges
            }

        self.barriers = c.barriers()
        self.nbar = len(self.barriers)
        bits: Barriers = {
            b: (1 << i, b.roles or self.roles, b.quantifier) for i, b in enumerate(self.barriers)
        }
        by_src: dict[str, list[tuple[str, str, Cond, int, bool]]] = {}
        latch: dict[str, dict[int, Cond]] = {}
        for r in c.rules:
            f = comp.condition(r.condition, bits)
            for src in r.sources:
                by_src.setdefault(src, []).append(
                    (r.id, r.target, f, r.priority, (src, r.target) in self.back)
                )
            for b in _rule_barriers(r.condition):
                for src in r.sources:
                    latch.setdefault(src, {}).setdefault(bits[b][0], comp.condition(b.condition))
        # highest priority first; a stable sort keeps the written order within one
        self.rules_from = {k: tuple(sorted(v, key=lambda x: -x[3])) for k, v in by_src.items()}
        #: per state, the barriers to latch there: (bit, condition)
        self.latch_from = {k: tuple(v.items()) for k, v in latch.items()}
        self.request_rules = tuple(
            (s.id, comp.condition(s.condition), s.to) for s in c.setup if s.kind == "request"
        )
        self.accept_rules = tuple(
            (s.id, comp.condition(s.condition)) for s in c.setup if s.kind == "accept"
        )
        self.cells = {(t.role, t.state): t.primitive for t in c.table if t.commit is None}
        #: cells that run a commitment (IR 1.3): (role, state) -> NestedCommit; the
        #: relational layer's stack (runtime/stack.py) runs them, never the Runner
        self.nested = {(t.role, t.state): t.commit for t in c.table if t.commit is not None}
        #: per state, what one committed tick needs: (is end state, ahead, behind, rules)
        self.info = {
            st: (
                st in self.end_states,
                self.ahead[st],
                self.behind[st],
                self.rules_from.get(st, ()),
            )
            for st in self.edges
        }
        #: states whose every switch rule is false while the selected behaviour runs
        #: (each needs a ``succeeded``/``failed``) and that latch no barrier: there, a
        #: level whose cell's commitment runs can decide nothing until a message, a
        #: keep-alive or lost contact is due (runtime/stack.py skips it meanwhile)
        self.quiet_while_running = frozenset(
            st
            for st in self.edges
            if st not in self.end_states
            and st not in self.latch_from
            and all(_false_while_running(r.condition) for r in c.rules if st in r.sources)
        )

    def is_ahead(self, other: str, mine: str) -> bool:
        """``other`` is ahead of ``mine``: reachable from it in the DAG, and not equal."""
        return other in self.ahead.get(mine, ())

    def position_ahead(self, s: str, p: int, x: str, m: int) -> bool:
        """Position ``(p, s)`` is ahead of ``(m, x)`` (docs/protocol.md, "Repeatable
        phases"); for a commitment without back edges, every phase is 0 and this is
        :meth:`is_ahead`."""
        if s in self.end_states:
            return s in self.end_ahead[x] if self.phased else s in self.ahead[x]
        if x in self.end_states:
            return False
        if p != m:
            return p > m
        return s in self.ahead[x]


def _false_while_running(cond: ir.Condition) -> bool:
    """``cond`` cannot hold while the behaviour's status is ``running``: an and with a
    ``succeeded``/``failed`` term, or an or of such (conservative: anything else may)."""
    match cond.kind:  # the tag, not the class: the IR may be pydantic or plain
        case "behaviour_ended":
            return True
        case "and":
            return any(_false_while_running(a) for a in cond.args)
        case "or":
            return bool(cond.args) and all(_false_while_running(a) for a in cond.args)
    return False


def _rule_barriers(cond: ir.Condition) -> list[ir.Barrier]:
    if cond.kind == "barrier":
        return [cond]
    if cond.kind in ("and", "or"):
        return [b for a in cond.args for b in _rule_barriers(a)]
    if cond.kind == "not":
        return _rule_barriers(cond.arg)
    return []


def _reachable(edges: dict[str, frozenset[str]], start: str) -> frozenset[str]:
    seen: set[str] = set()
    todo = deque(edges.get(start, ()))
    while todo:
        s = todo.popleft()
        if s in seen:
            continue
        seen.add(s)
        todo.extend(edges.get(s, ()))
    seen.discard(start)
    return frozenset(seen)


def _ranks(edges: dict[str, frozenset[str]]) -> dict[str, int]:
    """Longest-path depth from ``request`` (breaks "furthest ahead" ties by depth)."""
    rank = dict.fromkeys(edges, 0)
    for _ in range(len(edges)):  # Bellman-Ford style relaxation; a DAG settles fast
        changed = False
        for a, outs in edges.items():
            for b in outs:
                if rank[b] < rank[a] + 1 and rank[a] < len(edges):
                    rank[b] = rank[a] + 1
                    changed = True
        if not changed:
            break
    return rank
