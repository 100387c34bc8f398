"""Breadth-first exploration of the joint model, with a state budget.

Every state is reached first at its smallest depth, so the first violation of a property
found is the end of a shortest counterexample (in ticks). The graph keeps, per state,
its BFS parent and the choice that led there (traces are rebuilt from them), and the
deduplicated successor lists (for the trap property, a backward search).
"""

from __future__ import annotations

import time
from array import array
from dataclasses import dataclass, field

from relbeh_dsl.verify.model import F_CONFLICT, F_LOST, JointModel

#: Property names, in report order.
PROPERTIES = (
    "completeness",
    "trap",
    "reachability",
    "solitude",
    "agreement",
    "inform",
    "phantom",
    "spurious",
)


@dataclass
class Witness:
    """The last step of a shortest violating run: ``parent --choice--> state``."""

    parent: int
    choice: tuple
    state: int
    robot: int = -1  # the robot concerned, when known
    detail: str = ""


@dataclass
class Graph:
    model: JointModel
    states: list[tuple] = field(default_factory=list)
    parent: array = field(default_factory=lambda: array("i"))
    choice: list = field(default_factory=list)
    depth: array = field(default_factory=lambda: array("i"))
    succ_start: array = field(default_factory=lambda: array("i"))
    succ: array = field(default_factory=lambda: array("i"))
    transitions: int = 0
    complete: bool = True
    seconds: float = 0.0
    violations: dict[str, Witness] = field(default_factory=dict)
    max_alone: int = 0
    entered: set = field(default_factory=set)  # (robot, state index) ever taken

    @property
    def max_depth(self) -> int:
        return max(self.depth) if len(self.depth) else 0


def explore(model: JointModel, max_states: int | None = None) -> Graph:
    """Explore every joint state reachable from the initial one (up to the budget)."""
    budget = model.options.max_states if max_states is None else max_states
    t0 = time.perf_counter()
    g = Graph(model)
    init = model.initial()
    index = {init: 0}
    states = g.states
    states.append(init)
    g.parent.append(-1)
    g.choice.append(())
    g.depth.append(0)
    parent, choices, depth = g.parent, g.choice, g.depth
    succ_start, succ = g.succ_start, g.succ
    violations = g.violations
    entered = g.entered
    ropts = model.robot_options
    copts = model.channel_options
    crash_on = model.options.crash
    N = model.N
    bound = model.solitude_bound
    cap = bound + 1
    Q = model.Q_DONE
    disagree, phantom, missing, inform = (
        model.disagree,
        model.phantom,
        model.missing_reaction,
        model.inform_gap,
    )
    max_alone = 0
    i = 0
    while i < len(states):
        s = states[i]
        succ_start.append(len(succ))
        local = set()
        A, B = s[0:5], s[5:10]
        crashed0 = s[16]
        alone = s[17]
        crash_choices = [0]
        if crash_on and crashed0 == 0:
            if s[0] < N:
                crash_choices.append(1)
            if s[5] < N:
                crash_choices.append(2)
        d1 = depth[i] + 1
        for cr in crash_choices:
            crashed = crashed0 or cr
            for fab in copts(s[10:13]):
                for fba in copts(s[13:16]):
                    if crashed == 1:
                        oa = (((*A[:1], model.NONE, 0, 0, 0), -1, 0, None),)
                    else:
                        oa = ropts(0, A, fba[1])
                    if crashed == 2:
                        ob = (((*B[:1], model.NONE, 0, 0, 0), -1, 0, None),)
                    else:
                        ob = ropts(1, B, fab[1])
                    for ia, (la, outa, fla, _) in enumerate(oa):
                        for ib, (lb, outb, flb, _) in enumerate(ob):
                            sa, sb = la[0], lb[0]
                            gone_a = sa > N or crashed == 1
                            gone_b = sb > N or crashed == 2
                            if (gone_a and sb < N and crashed != 2) or (
                                gone_b and sa < N and crashed != 1
                            ):
                                na = alone + 1 if alone < cap else cap
                            else:
                                na = 0
                            ns = la + lb + (outa, fab[2], fab[3], outb, fba[2], fba[3], crashed, na)
                            g.transitions += 1
                            flags = fla | flb
                            if flags:
                                ch = (cr, fab[0], fba[0], ia, ib)
                                if flags & F_CONFLICT and "completeness" not in violations:
                                    violations["completeness"] = Witness(
                                        i, ch, -1, 0 if fla & F_CONFLICT else 1, "conflict"
                                    )
                                if flags & F_LOST and "spurious" not in violations:
                                    # lost contact while the partner was still committed
                                    x = 0 if fla & F_LOST else 1
                                    y = 1 - x
                                    if s[5 * y] < N and crashed0 != y + 1:
                                        violations["spurious"] = Witness(i, ch, -1, x)
                            j = index.get(ns)
                            if j is None:
                                j = len(states)
                                if j >= budget:
                                    g.complete = False
                                    break
                                index[ns] = j
                                states.append(ns)
                                parent.append(i)
                                choices.append((cr, fab[0], fba[0], ia, ib))
                                depth.append(d1)
                                entered.add((0, sa))
                                entered.add((1, sb))
                                if na > max_alone:
                                    max_alone = na
                                if na > bound and "solitude" not in violations:
                                    violations["solitude"] = Witness(i, choices[j], j)
                                if (
                                    (sa == Q or sb == Q)
                                    and "agreement" not in violations
                                    and disagree(ns)
                                ):
                                    violations["agreement"] = Witness(i, choices[j], j)
                                if "phantom" not in violations and phantom(ns):
                                    violations["phantom"] = Witness(i, choices[j], j)
                                if "completeness" not in violations:
                                    m = missing(ns)
                                    if m:
                                        violations["completeness"] = Witness(
                                            i, choices[j], j, m - 1, "missing"
                                        )
                                if "inform" not in violations:
                                    for x in (0, 1):
                                        if inform(ns, x):
                                            violations["inform"] = Witness(i, choices[j], j, x)
                                            break
                            if j not in local:
                                local.add(j)
                                succ.append(j)
                        if not g.complete:
                            break
                    if not g.complete:
                        break
                if not g.complete:
                    break
            if not g.complete:
                break
        if not g.complete:
            break
        i += 1
    succ_start.append(len(succ))
    for w in violations.values():
        if w.state < 0:  # transition witness: its target
            w.state = _target(model, states[w.parent], w.choice, index)
    g.max_alone = max_alone
    g.index = index
    g.seconds = time.perf_counter() - t0
    return g


def successor(model: JointModel, s: tuple, choice: tuple) -> tuple:
    """The state reached from ``s`` by ``choice = (crash, fateAB, fateBA, worldA, worldB)``."""
    cr, fab_k, fba_k, ia, ib = choice
    crashed = s[16] or cr
    fab = next(f for f in model.channel_options(s[10:13]) if f[0] == fab_k)
    fba = next(f for f in model.channel_options(s[13:16]) if f[0] == fba_k)
    A, B = s[0:5], s[5:10]
    oa = (
        (((*A[:1], model.NONE, 0, 0, 0), -1, 0, None),)
        if crashed == 1
        else model.robot_options(0, A, fba[1])
    )
    ob = (
        (((*B[:1], model.NONE, 0, 0, 0), -1, 0, None),)
        if crashed == 2
        else model.robot_options(1, B, fab[1])
    )
    la, outa = oa[ia][0], oa[ia][1]
    lb, outb = ob[ib][0], ob[ib][1]
    N, cap = model.N, model.solitude_bound + 1
    sa, sb = la[0], lb[0]
    gone_a = sa > N or crashed == 1
    gone_b = sb > N or crashed == 2
    if (gone_a and sb < N and crashed != 2) or (gone_b and sa < N and crashed != 1):
        na = min(s[17] + 1, cap)
    else:
        na = 0
    return la + lb + (outa, fab[2], fab[3], outb, fba[2], fba[3], crashed, na)


def _target(model: JointModel, s: tuple, choice: tuple, index: dict) -> int:
    return index.get(successor(model, s, choice), -1)


def path_to(g: Graph, j: int) -> list[int]:
    """State indices from the initial state to ``j`` (a shortest path)."""
    out = []
    while j >= 0:
        out.append(j)
        j = g.parent[j]
    return out[::-1]


def traps(g: Graph) -> int:
    """A reachable state from which no state with both robots out is reachable
    (smallest depth), or -1. Needs a complete graph."""
    n = len(g.states)
    out = g.model.out
    good = bytearray(n)
    preds: list[list[int]] = [[] for _ in range(n)]
    start, succ = g.succ_start, g.succ
    for i in range(n):
        for k in range(start[i], start[i + 1]):
            preds[succ[k]].append(i)
    todo = [i for i in range(n) if out(g.states[i])]
    for i in todo:
        good[i] = 1
    while todo:
        j = todo.pop()
        for p in preds[j]:
            if not good[p]:
                good[p] = 1
                todo.append(p)
    bad = [i for i in range(n) if not good[i]]
    return min(bad, key=lambda i: g.depth[i]) if bad else -1
