"""Runs through the explored graph: shortest paths as concrete ticks, traps, and where
a trapped run gets stuck.

The graph stores, per state, its BFS parent and the ordinal of the choice from the
parent. Without symmetries a path is those choices read back. With them the graph holds
canonical forms, and the tick from a parent may produce a renaming of the stored child;
:func:`concrete_path` then walks back from the end, picking at each step the renaming
of the parent from which some choice gives exactly the state after it, so the ticks of
a trace follow one another and end in the stored state itself (where the witness names
its robots).
"""

from __future__ import annotations

from relbeh_dsl.verify.explore import Graph, choices_of, nth_choice, successor_code


def path_to(g: Graph, j: int) -> list[int]:
    """State indices from the initial state to ``j`` (a shortest path)."""
    out = []
    while j >= 0:
        out.append(j)
        j = g.parent[j]
    return out[::-1]


def concrete_path(g: Graph, j: int) -> list[tuple[int, tuple]]:
    """``(code before, choice)`` for each tick of a shortest run from the initial
    state to exactly ``g.codes[j]``."""
    path = path_to(g, j)
    codes = g.codes
    out: list[tuple[int, tuple]] = []
    target = codes[j]
    for k in range(len(path) - 1, 0, -1):
        prev = codes[path[k - 1]]
        ch = nth_choice(g, prev, g.choice[path[k]])
        if successor_code(g, prev, ch) != target:  # the stored child is a renaming
            ch, prev = _renamed_step(g, prev, target)
        out.append((prev, ch))
        target = prev
    out.reverse()
    return out


def _renamed_step(g: Graph, prev: int, target: int) -> tuple[tuple, int]:
    """A choice from a renaming of ``prev`` that gives exactly ``target``."""
    lay = g.layout
    for b in (prev, *(lay.image(prev, q) for q in range(len(lay.perms)))):
        for ch in choices_of(g, b):
            if successor_code(g, b, ch) == target:
                return ch, b
    raise AssertionError("no renaming of the parent reaches the state")  # pragma: no cover


def traps(g: Graph) -> int:
    """A reachable state from which no state with every robot out is reachable
    (smallest depth), or -1. Needs a complete graph."""
    import numpy as np

    n = len(g.codes)
    lay, m = g.layout, g.model
    st = [loc.st for loc in lay.locs]
    S = m.N

    def out(c: int) -> bool:
        cr = c >> lay.s_crash & lay.m_crash
        return all(st[c >> lay.g_shift[x] & lay.m_loc] >= S or cr == x + 1 for x in range(m.R))

    good = np.fromiter((out(c) for c in g.codes), dtype=bool, count=n)
    start = np.frombuffer(g.succ_start, dtype=np.int32)
    dst = np.frombuffer(g.succ, dtype=np.int32)
    src = np.repeat(np.arange(n, dtype=np.int32), np.diff(start))
    count = int(good.sum())
    while True:
        good[src[good[dst]]] = True
        c = int(good.sum())
        if c == count:
            break
        count = c
    bad = np.flatnonzero(~good)
    if bad.size == 0:
        return -1
    depth = np.frombuffer(g.depth, dtype=np.int32)
    return int(bad[np.argmin(depth[bad])])


def stuck_run(g: Graph, j: int, limit: int = 40) -> list[tuple[int, tuple]]:
    """From trap state ``j``, a run as deep as it goes without repeating a state, until
    it closes a cycle (or ``limit`` steps): where the robots get stuck. Each step is
    ``(code before, choice)``, starting exactly at ``g.codes[j]``."""
    start, succ, depth = g.succ_start, g.succ, g.depth
    canonical = g.layout.canonical
    seen = {j}
    out: list[tuple[int, tuple]] = []
    cur, code = j, g.codes[j]
    for _ in range(limit):
        nxt = sorted(set(succ[start[cur] : start[cur + 1]]), key=lambda k: (-depth[k], k))
        fresh = [k for k in nxt if k not in seen]
        k = fresh[0] if fresh else (nxt[0] if nxt else -1)
        if k < 0:
            break
        target = g.codes[k]
        choice = next(
            ch for ch in choices_of(g, code) if canonical(successor_code(g, code, ch)) == target
        )
        out.append((code, choice))
        if not fresh:
            break
        seen.add(k)
        cur, code = k, successor_code(g, code, choice)
    return out
