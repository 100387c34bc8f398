"""Breadth-first exploration of the joint model, with a state budget.

Every state is reached first at its smallest depth, so the first violation of a property
found is the end of a shortest counterexample (in ticks). The graph keeps, per state,
its BFS parent and the choice that led there (traces are rebuilt from them), and the
deduplicated successor lists (for the trap property, a backward search).
"""

from __future__ import annotations

import time
from array import array
from collections.abc import Callable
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


#: ``(states expanded, states found)`` during a search
Progress = Callable[[int, int], None]
PROGRESS_EVERY = 20_000


class Layout:
    """Bit layout of a packed joint state: robot local states are interned to ids, and
    ``(idA, idB, inAB, lateAB, lostAB, inBA, lateBA, lostBA, crashed, alone)`` packed
    into one int (hashing one int is much cheaper than hashing an 18-tuple)."""

    def __init__(self, model: JointModel) -> None:
        widths = [
            ("alone", (model.solitude_bound + 1).bit_length()),
            ("crashed", 2),
            ("lostBA", max(1, (model.options.loss or 0).bit_length())),
            ("lateBA", (model.N + 1).bit_length()),
            ("inBA", (model.N + 1).bit_length()),
            ("lostAB", max(1, (model.options.loss or 0).bit_length())),
            ("lateAB", (model.N + 1).bit_length()),
            ("inAB", (model.N + 1).bit_length()),
            ("idB", 24),
            ("idA", 24),
        ]
        shift = 0
        self.shift: dict[str, int] = {}
        self.mask: dict[str, int] = {}
        for name, w in widths:
            self.shift[name] = shift
            self.mask[name] = (1 << w) - 1
            shift += w
        self.locs: list[tuple] = []
        self.ids: dict[tuple, int] = {}

    def intern(self, loc: tuple) -> int:
        i = self.ids.get(loc)
        if i is None:
            i = self.ids[loc] = len(self.locs)
            self.locs.append(loc)
        return i

    def field(self, code: int, name: str) -> int:
        return code >> self.shift[name] & self.mask[name]

    def decoder(self):
        """A fast ``code -> 18-tuple`` function (shifts and masks bound as locals)."""
        sh, mk, locs = self.shift, self.mask, self.locs
        s_a, s_b, m_id = sh["idA"], sh["idB"], mk["idA"]
        s_i1, s_l1, s_x1, m_m, m_x = (
            sh["inAB"],
            sh["lateAB"],
            sh["lostAB"],
            mk["inAB"],
            mk["lostAB"],
        )
        s_i2, s_l2, s_x2, s_c, m_a = (
            sh["inBA"],
            sh["lateBA"],
            sh["lostBA"],
            sh["crashed"],
            mk["alone"],
        )

        def decode(c: int) -> tuple:
            return (
                *locs[c >> s_a & m_id],
                *locs[c >> s_b & m_id],
                (c >> s_i1 & m_m) - 1,
                (c >> s_l1 & m_m) - 1,
                c >> s_x1 & m_x,
                (c >> s_i2 & m_m) - 1,
                (c >> s_l2 & m_m) - 1,
                c >> s_x2 & m_x,
                c >> s_c & 3,
                c & m_a,
            )

        return decode

    def decode(self, code: int) -> tuple:
        return self.decoder()(code)

    def encode(self, s: tuple) -> int | None:
        ia, ib = self.ids.get(s[0:5]), self.ids.get(s[5:10])
        if ia is None or ib is None:
            return None
        vals = {
            "idA": ia,
            "idB": ib,
            "inAB": s[10] + 1,
            "lateAB": s[11] + 1,
            "lostAB": s[12],
            "inBA": s[13] + 1,
            "lateBA": s[14] + 1,
            "lostBA": s[15],
            "crashed": s[16],
            "alone": s[17],
        }
        return sum(v << self.shift[k] for k, v in vals.items())


class _States:
    """The explored states as 18-tuples, decoded on access."""

    def __init__(self, codes: list[int], layout: Layout) -> None:
        self._codes, self._layout = codes, layout

    def __len__(self) -> int:
        return len(self._codes)

    def __getitem__(self, i: int) -> tuple:
        return self._layout.decode(self._codes[i])


@dataclass
class Graph:
    model: JointModel
    codes: list[int] = field(default_factory=list)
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
    layout: Layout | None = None
    index: dict = field(default_factory=dict)

    @property
    def states(self) -> _States:
        return _States(self.codes, self.layout)

    @property
    def max_depth(self) -> int:
        return max(self.depth) if len(self.depth) else 0


def explore(
    model: JointModel, max_states: int | None = None, progress: Progress | None = None
) -> Graph:
    """Explore every joint state reachable from the initial one (up to the budget).

    ``progress(expanded, found)`` is called every :data:`PROGRESS_EVERY` states expanded
    (a long proof shows it is alive; the CLI draws it on a terminal)."""
    budget = model.options.max_states if max_states is None else max_states
    t0 = time.perf_counter()
    lay = Layout(model)
    g = Graph(model, layout=lay)
    sh = lay.shift
    s_a, s_b, s_iab, s_lab, s_xab = sh["idA"], sh["idB"], sh["inAB"], sh["lateAB"], sh["lostAB"]
    s_iba, s_lba, s_xba, s_cr = sh["inBA"], sh["lateBA"], sh["lostBA"], sh["crashed"]
    m_id, m_msg, m_lost, m_alone = (
        lay.mask["idA"],
        lay.mask["inAB"],
        lay.mask["lostAB"],
        lay.mask["alone"],
    )
    intern, locs, decode = lay.intern, lay.locs, lay.decoder()
    init = model.initial()
    code0 = (intern(init[0:5]) << s_a) | (intern(init[5:10]) << s_b)
    index = {code0: 0}
    codes = g.codes
    codes.append(code0)
    g.parent.append(-1)
    g.choice.append(())
    g.depth.append(0)
    parent, choices, depth = g.parent, g.choice, g.depth
    succ_start, succ = g.succ_start, g.succ
    violations = g.violations
    entered = g.entered
    robot_options = model.robot_options
    channel_options = model.channel_options
    crash_on = model.options.crash
    N, NONE = model.N, model.NONE
    bound = model.solitude_bound
    cap = bound + 1
    Q = model.Q_DONE
    disagree, phantom, missing, inform = (
        model.disagree,
        model.phantom,
        model.missing_reaction,
        model.inform_gap,
    )
    ocache: dict[int, tuple] = {}
    ccache: dict[tuple, tuple] = {}

    def ropts(r: int, i: int, msg: int) -> tuple:
        if msg + 1 >= 1 << 21:  # the cache key packs the message in 21 bits
            raise ValueError("too many commitment states for the exploration cache")
        key = (i << 22) | ((msg + 1) << 1) | r
        got = ocache.get(key)
        if got is None:
            s_id, s_in = (s_a, s_iab) if r == 0 else (s_b, s_iba)
            got = ocache[key] = tuple(
                ((intern(loc) << s_id) | ((out + 1) << s_in), fl, loc[0], k, loc[0] > N, loc[0] < N)
                for k, (loc, out, fl, _) in enumerate(robot_options(r, locs[i], msg))
            )
        return got

    def crashed_opt(r: int, i: int) -> tuple:
        loc = locs[i]
        s_id = s_a if r == 0 else s_b
        return (((intern((loc[0], NONE, 0, 0, 0)) << s_id), 0, loc[0], 0, loc[0] > N, loc[0] < N),)

    def copts(d: int, inflight: int, late: int, lost: int) -> tuple:
        key = (d, inflight, late, lost)
        got = ccache.get(key)
        if got is None:
            s_l, s_x = (s_lab, s_xab) if d == 0 else (s_lba, s_xba)
            got = ccache[key] = tuple(
                (f, msg, ((nl + 1) << s_l) | (nx << s_x))
                for f, msg, nl, nx in channel_options((inflight, late, lost))
            )
        return got

    end_or_left = frozenset(model.END) | {model.Q_DONE, model.Q_FAILED}
    loop = model.LOOP
    miss0, miss1 = model.missing
    max_alone = 0
    i = 0
    while i < len(codes):
        c = codes[i]
        if progress is not None and not i % PROGRESS_EVERY:
            progress(i, len(codes))
        succ_start.append(len(succ))
        ia0, ib0 = c >> s_a & m_id, c >> s_b & m_id
        st_a, st_b = locs[ia0][0], locs[ib0][0]
        chab = copts(0, (c >> s_iab & m_msg) - 1, (c >> s_lab & m_msg) - 1, c >> s_xab & m_lost)
        chba = copts(1, (c >> s_iba & m_msg) - 1, (c >> s_lba & m_msg) - 1, c >> s_xba & m_lost)
        crashed0 = c >> s_cr & 3
        alone = c & m_alone
        na_up = alone + 1 if alone < cap else cap
        crash_choices = [0]
        if crash_on and crashed0 == 0:
            if st_a < N:
                crash_choices.append(1)
            if st_b < N:
                crash_choices.append(2)
        d1 = depth[i] + 1
        key_a, key_b = ia0 << 22, (ib0 << 22) | 1
        full = False
        for cr in crash_choices:
            crashed = crashed0 or cr
            ccode = crashed << s_cr
            for fab, m_b, cab in chab:
                if crashed == 2:
                    ob = crashed_opt(1, ib0)
                else:
                    ob = ocache.get(key_b | ((m_b + 1) << 1)) or ropts(1, ib0, m_b)
                for fba, m_a, cba in chba:
                    if crashed == 1:
                        oa = crashed_opt(0, ia0)
                    else:
                        oa = ocache.get(key_a | ((m_a + 1) << 1)) or ropts(0, ia0, m_a)
                    base = ccode | cab | cba
                    for ca, fla, sa, ka, left_a, in_a in oa:
                        gone_a = left_a or crashed == 1
                        live_a = in_a and crashed != 1
                        for cb, flb, sb, kb, left_b, in_b in ob:
                            if (gone_a and in_b and crashed != 2) or (
                                live_a and (left_b or crashed == 2)
                            ):
                                na = na_up
                                ns = base | ca | cb | na_up
                            else:
                                na = 0
                                ns = base | ca | cb
                            if fla or flb:
                                flags = fla | flb
                                ch = (cr, fab, fba, ka, kb)
                                if flags & F_CONFLICT and "completeness" not in violations:
                                    violations["completeness"] = Witness(
                                        i, ch, -1, 0 if fla & F_CONFLICT else 1, "conflict"
                                    )
                                if flags & F_LOST and "spurious" not in violations:
                                    # lost contact while the partner was still committed
                                    x = 0 if fla & F_LOST else 1
                                    if (st_b if x == 0 else st_a) < N and crashed0 != 2 - x:
                                        violations["spurious"] = Witness(i, ch, -1, x)
                            j = index.get(ns)
                            if j is None:
                                j = len(codes)
                                if j >= budget:
                                    full = True
                                    break
                                index[ns] = j
                                codes.append(ns)
                                parent.append(i)
                                ch = (cr, fab, fba, ka, kb)
                                choices.append(ch)
                                depth.append(d1)
                                if na > max_alone:
                                    max_alone = na
                                    if na > bound and "solitude" not in violations:
                                        violations["solitude"] = Witness(i, ch, j)
                                if sa in end_or_left or sb in end_or_left:
                                    t = decode(ns)
                                    if (
                                        (sa == Q or sb == Q)
                                        and "agreement" not in violations
                                        and disagree(t)
                                    ):
                                        violations["agreement"] = Witness(i, ch, j)
                                    if "inform" not in violations:
                                        for x in (0, 1):
                                            if inform(t, x):
                                                violations["inform"] = Witness(i, ch, j, x)
                                                break
                                if (
                                    (sa in loop or sb in loop)
                                    and "phantom" not in violations
                                    and phantom(decode(ns))
                                ):
                                    violations["phantom"] = Witness(i, ch, j)
                                if (miss0 or miss1) and "completeness" not in violations:
                                    mr = missing(decode(ns))
                                    if mr:
                                        violations["completeness"] = Witness(
                                            i, ch, j, mr - 1, "missing"
                                        )
                            succ.append(j)
                        if full:
                            break
                    if full:
                        break
                if full:
                    break
            if full:
                break
        if full:
            g.complete = False
            break
        i += 1
    g.transitions = len(succ)
    st_of = [loc[0] for loc in locs]
    for sel, x in ((s_a, 0), (s_b, 1)):
        entered.update((x, st_of[k]) for k in {c >> sel & m_id for c in codes})
    succ_start.append(len(succ))
    g.index = index
    for w in violations.values():
        if w.state < 0:  # transition witness: its target
            code = lay.encode(successor(model, decode(codes[w.parent]), w.choice))
            w.state = index.get(code, -1) if code is not None else -1
    g.max_alone = max_alone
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


def path_to(g: Graph, j: int) -> list[int]:
    """State indices from the initial state to ``j`` (a shortest path)."""
    out = []
    while j >= 0:
        out.append(j)
        j = g.parent[j]
    return out[::-1]


def traps(g: Graph) -> int:
    """A reachable state from which no state with both robots out is reachable
    (smallest depth), or -1. Needs a complete graph. Backward fixpoint, vectorised."""
    import numpy as np

    n = len(g.codes)
    lay, N = g.layout, g.model.N
    s_a, s_b, s_c, m_id = lay.shift["idA"], lay.shift["idB"], lay.shift["crashed"], lay.mask["idA"]
    st = [loc[0] for loc in lay.locs]

    def out(c: int) -> bool:  # both robots idle, left or crashed
        cr = c >> s_c & 3
        return (st[c >> s_a & m_id] >= N or cr == 1) and (st[c >> s_b & m_id] >= N or cr == 2)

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


def all_successors(model: JointModel, s: tuple) -> set[tuple]:
    """Every state one joint tick from ``s`` (the graph's edges out of ``s``)."""
    return {successor(model, s, ch) for ch in _choices(model, s)}


def stuck_run(g: Graph, j: int, limit: int = 40) -> list[tuple[int, tuple]]:
    """From trap state ``j``, a run of ``(state, choice)`` steps that goes as deep as it
    can without repeating a state, until it closes a cycle (or ``limit`` steps): where
    the robots get stuck."""
    m = g.model
    start, succ, depth = g.succ_start, g.succ, g.depth
    seen = {j}
    out: list[tuple[int, tuple]] = []
    cur = j
    for _ in range(limit):
        nxt = sorted(set(succ[start[cur] : start[cur + 1]]), key=lambda k: (-depth[k], k))
        fresh = [k for k in nxt if k not in seen]
        k = fresh[0] if fresh else (nxt[0] if nxt else -1)
        if k < 0:
            break
        s, target = g.states[cur], g.codes[k]
        choice = next(ch for ch in _choices(m, s) if g.layout.encode(successor(m, s, ch)) == target)
        out.append((k, choice))
        if not fresh:
            break
        seen.add(k)
        cur = k
    return out


def _choices(m: JointModel, s: tuple):
    """Every joint choice from ``s``: (crash, a->b fate, b->a fate, robot a's option, b's)."""
    crashes = [0]
    if m.options.crash and s[16] == 0:
        crashes += [x + 1 for x in (0, 1) if s[5 * x] < m.N]
    for cr in crashes:
        crashed = s[16] or cr
        for fab in m.channel_options(s[10:13]):
            for fba in m.channel_options(s[13:16]):
                na = 1 if crashed == 1 else len(m.robot_options(0, s[0:5], fba[1]))
                nb = 1 if crashed == 2 else len(m.robot_options(1, s[5:10], fab[1]))
                for ia in range(na):
                    for ib in range(nb):
                        yield (cr, fab[0], fba[0], ia, ib)
