"""Breadth-first exploration of the N-robot model (:mod:`.team`), with a state budget.

The same search as :mod:`.explore` (first violation found = end of a shortest
counterexample; BFS parents and choices kept for traces; successor lists kept for the
trap property), for any number of robots. A joint state is packed into one int; the
fields of each robot's *group* -- its local state id and the channels into it -- are
contiguous, so one shift and mask give the key of everything that robot's tick depends
on. A robot's tick (fates of its incoming channels x its options) is computed once per
group key and cached as ready-to-OR ints, so a joint successor is the OR of one choice
per robot.

A joint choice is ``(crash, entry per robot, option per robot)``: an *entry* is one
combination of fates of the channels into that robot. Successors are enumerated with
the crash outermost, then the entries of robots 1..N-1 and 0, then the options of
robots 0..N-1: for two robots exactly the order of :func:`.explore.explore`, so both
explorers build the same graph.
"""

from __future__ import annotations

import itertools
import time
from array import array
from dataclasses import dataclass, field

from relbeh_dsl.verify.explore import PROGRESS_EVERY, Progress, Witness
from relbeh_dsl.verify.model import F_CONFLICT, F_LOST
from relbeh_dsl.verify.team import STALE_SHIFT, TeamModel

# per-option summary bits, ORed over the robots of a joint choice
M_GONE, M_LIVE, M_QD, M_QF, M_ENDED, M_LOOP, M_UNCOMMITTED, M_MISSING = (1 << k for k in range(8))
LOC_BITS = 24


class TeamLayout:
    """Bit layout of a packed N-robot joint state (see the module doc)."""

    def __init__(self, model: TeamModel) -> None:
        R, S = model.R, model.N
        self.model = model
        nmsg = S * (R - 1) + S * R ** (R - 1)  # acceptors' and the initiator's messages
        if model.ext:  # with a phase (modulo 4) and the barrier latches
            nmsg *= 4 << len(model.barrier_list)
        self.msg_bits = (nmsg + 1).bit_length()
        self.lost_bits = max(1, (model.options.loss or 0).bit_length())
        self.alone_bits = (model.solitude_bound + 1).bit_length()
        self.crash_bits = R.bit_length()
        shift = 0
        #: per robot: ticks committed since a partner left or crashed (or since it
        #: joined, if one already had), saturating past the solitude bound
        self.s_alone = []
        for _ in range(R):
            self.s_alone.append(shift)
            shift += self.alone_bits
        self.s_crash, shift = shift, shift + self.crash_bits
        self.g_shift: list[int] = []
        self.g_bits: list[int] = []
        #: per channel: (in flight, held back, loss run) shifts in the whole code
        self.ch_shift: list[tuple[int, int, int]] = [(0, 0, 0)] * len(model.channels)
        for x in range(R):
            start = shift
            self.g_shift.append(start)
            shift += LOC_BITS
            for c in model.incoming[x]:
                self.ch_shift[c] = (shift, shift + self.msg_bits, shift + 2 * self.msg_bits)
                shift += 2 * self.msg_bits + self.lost_bits
            self.g_bits.append(shift - start)
        self.m_msg = (1 << self.msg_bits) - 1
        self.m_lost = (1 << self.lost_bits) - 1
        self.m_loc = (1 << LOC_BITS) - 1
        self.m_alone = (1 << self.alone_bits) - 1
        self.m_crash = (1 << self.crash_bits) - 1
        #: per (robots gone, robots live and committed): the alone fields that count
        self.counting = [
            [
                sum(
                    self.m_alone << self.s_alone[x]
                    for x in range(R)
                    if live >> x & 1 and gone & ~(1 << x)
                )
                for live in range(1 << R)
            ]
            for gone in range(1 << R)
        ]
        self.g_mask = [(1 << b) - 1 for b in self.g_bits]
        full = (1 << shift) - 1
        #: per set of robots gone (bit x: robot x left or crashed): the code bits kept
        #: when the channels into gone robots are emptied
        self.keep: list[int] = []
        for gone in range(1 << R):
            m = full
            for x in range(R):
                if gone >> x & 1:
                    for c in model.incoming[x]:
                        s_in = self.ch_shift[c][0]
                        m &= ~(((1 << (2 * self.msg_bits + self.lost_bits)) - 1) << s_in)
            self.keep.append(m)
        self.locs: list[tuple] = []
        self.ids: dict[tuple, int] = {}
        #: repeatable phases: states equal up to a shift of every phase are one state
        self.phased = bool(model.ext and model.back)
        self._loc_shift: dict[tuple[int, int], int] = {}
        self._msg_shift: dict[tuple[int, int], int] = {}

    def canon(self, code: int) -> int:
        """``code`` with every phase (the robots', the ones they heard, the ones on the
        air) shifted so that the first robot committed in a setup or Loop state is in
        phase 0. The model only compares phases (an end state's is always 0), so this
        merges states that behave alike (docs/protocol.md: store the difference, not
        the counter)."""
        if not self.phased:
            return code
        m, locs, m_loc, N, END = self.model, self.locs, self.m_loc, self.model.N, self.model.END
        crashed = code >> self.s_crash & self.m_crash  # a crashed robot's phases stay 0
        d = -1  # none in a setup or Loop state: no phase is ever compared again, zero them
        for x, sh in enumerate(self.g_shift):
            loc = locs[code >> sh & m_loc]
            if loc[0] < N and loc[0] not in END and crashed != x + 1:
                d = loc[12]
                break
        if not d:
            return code
        out = code
        for x, sh in enumerate(self.g_shift):
            if crashed == x + 1:
                continue
            k = code >> sh & m_loc
            nk = self._loc_shift.get((k, d))
            if nk is None:
                nk = self._loc_shift[(k, d)] = self.intern(_shift_loc(m, locs[k], d))
            out = out & ~(m_loc << sh) | nk << sh
        m_msg = self.m_msg
        for si, sl, _ in self.ch_shift:
            for s in (si, sl):
                v = code >> s & m_msg
                if v:
                    nv = self._msg_shift.get((v, d))
                    if nv is None:
                        mst, mrole, mroles, mph, mlat = m.msgs[v - 1]
                        if d < 0:
                            mph = 0
                        elif mst not in END:
                            mph = (mph - d) % 4
                        nv = self._msg_shift[(v, d)] = 1 + m.msg(mst, mrole, mroles, mph, mlat)
                    out = out & ~(m_msg << s) | nv << s
        return out

    def intern(self, loc: tuple) -> int:
        i = self.ids.get(loc)
        if i is None:
            i = self.ids[loc] = len(self.locs)
            if i > self.m_loc:
                raise ValueError("too many robot states for the packed layout")
            self.locs.append(loc)
        return i

    def group(self, code: int, x: int) -> int:
        return code >> self.g_shift[x] & self.g_mask[x]

    def alone_up(self, code: int, cap: int) -> int:
        """Every alone field of ``code`` one tick on (saturating at ``cap``)."""
        out = 0
        for sh in self.s_alone:
            a = code >> sh & self.m_alone
            out |= (a + 1 if a < cap else cap) << sh
        return out

    def max_alone(self, bits: int) -> int:
        return max(bits >> sh & self.m_alone for sh in self.s_alone)

    def locs_of(self, code: int) -> tuple:
        return tuple(self.locs[code >> sh & self.m_loc] for sh in self.g_shift)

    def chans_of(self, code: int) -> tuple:
        return tuple(
            (
                (code >> si & self.m_msg) - 1,
                (code >> sl & self.m_msg) - 1,
                code >> sx & self.m_lost,
            )
            for si, sl, sx in self.ch_shift
        )

    def decode(self, code: int) -> tuple:
        """``(locs, channels, crashed, alone per robot)`` of a packed state."""
        locs = self.locs_of(code)
        chans = tuple(
            (
                (code >> si & self.m_msg) - 1,
                (code >> sl & self.m_msg) - 1,
                code >> sx & self.m_lost,
            )
            for si, sl, sx in self.ch_shift
        )
        alone = tuple(code >> sh & self.m_alone for sh in self.s_alone)
        return locs, chans, code >> self.s_crash & self.m_crash, alone

    def encode(self, s: tuple) -> int:
        locs, chans, crashed, alone = s
        code = crashed << self.s_crash
        for a, sh in zip(alone, self.s_alone, strict=True):
            code |= a << sh
        for x, loc in enumerate(locs):
            code |= self.intern(loc) << self.g_shift[x]
        for (inflight, late, lost), (si, sl, sx) in zip(chans, self.ch_shift, strict=True):
            code |= (inflight + 1) << si | (late + 1) << sl | lost << sx
        return code


def _shift_loc(m: TeamModel, loc: tuple, d: int) -> tuple:
    """A committed robot's local state with every phase it holds ``d`` phases earlier
    (``d`` < 0: every phase 0)."""
    if loc[0] >= m.N:
        return loc
    if d < 0:
        return (*loc[:12], 0, (0,) * len(loc[13]), *loc[14:])
    role, kn, end = loc[1], loc[2], m.END
    kph = tuple(
        (p - d) % 4 if i != role and kn[i] != m.NONE and kn[i] not in end else p
        for i, p in enumerate(loc[13])
    )
    ph = loc[12] if loc[0] in end else (loc[12] - d) % 4
    return (*loc[:12], ph, kph, *loc[14:])


class _States:
    def __init__(self, codes: list[int], layout: TeamLayout) -> None:
        self._codes, self._layout = codes, layout

    def __len__(self) -> int:
        return len(self._codes)

    def __getitem__(self, i: int) -> tuple:
        return self._layout.decode(self._codes[i])


@dataclass
class TeamGraph:
    """The explored graph of a :class:`.team.TeamModel` (fields as :class:`.explore.Graph`)."""

    model: TeamModel
    layout: TeamLayout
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
    entered: set = field(default_factory=set)
    index: dict = field(default_factory=dict)
    entries: object = None  # the (robot, group, frozen) -> entries function of the run

    @property
    def states(self) -> _States:
        return _States(self.codes, self.layout)

    @property
    def max_depth(self) -> int:
        return max(self.depth) if len(self.depth) else 0


def _entries_fn(model: TeamModel, lay: TeamLayout):
    """``entries(x, group key, frozen)``: robot x's tick as a tuple of entries ``(fates,
    blocks, options)``, each option ``(code bits, flags, summary bits, gone bit, k, live
    bit)``."""
    S = model.N
    cache: dict[tuple, tuple] = {}
    m_loc, m_msg, m_lost = lay.m_loc, lay.m_msg, lay.m_lost
    intern, locs = lay.intern, lay.locs
    reduce = model.reduce
    END, LOOP = model.END, model.LOOP
    QD, QF, QN, IDLE = model.Q_DONE, model.Q_FAILED, model.Q_NONE, model.IDLE

    def summary(loc: tuple, frozen: bool) -> int:
        st = loc[0]
        b = 0
        if st > S or frozen:
            b |= M_GONE
        elif st < S:
            b |= M_LIVE
        if not frozen:
            if st == QD:
                b |= M_QD
            elif st == QF:
                b |= M_QF
            if st in END or st in (QD, QF):
                b |= M_ENDED
            if model.missing(loc):
                b |= M_MISSING
        if st in LOOP:
            b |= M_LOOP
        if st in (IDLE, QN) or model.requesting(loc):
            b |= M_UNCOMMITTED
        return b

    def entries(x: int, gkey: int, frozen: bool) -> tuple:
        key = (x, gkey, frozen)
        got = cache.get(key)
        if got is not None:
            return got
        loc = locs[gkey & m_loc]
        base = lay.g_shift[x]
        gbit = 1 << x
        chans = []
        for c in model.incoming[x]:
            si, sl, sx = (s - base for s in lay.ch_shift[c])
            chans.append(
                (c, ((gkey >> si & m_msg) - 1, (gkey >> sl & m_msg) - 1, gkey >> sx & m_lost))
            )
        if reduce and (frozen or loc[0] > S):  # nothing reaches it: channels stay empty
            fate_lists = [((-1, (), -1, 0),) for _ in chans]
        else:
            fate_lists = [model.channel_fates(ch) for _, ch in chans]
        out = []
        for combo in itertools.product(*fate_lists):
            bits = 0
            blocks = []
            for (c, _), (_, delivered, late, lost) in zip(chans, combo, strict=True):
                _, sl, sx = lay.ch_shift[c]
                bits |= (late + 1) << sl | lost << sx
                sender = model.channels[c][0]
                blocks.append(tuple((sender, mid, age) for mid, age in delivered))
            fates = tuple(f[0] for f in combo)
            blocks_t = tuple(blocks)
            opts = []
            if frozen:
                nl = model.frozen_loc(loc)
                sb = summary(nl, True)
                opts.append((bits | intern(nl) << base, 0, sb, gbit, 0, 0))
            else:
                for k, (nl, m, to, fl, _rx) in enumerate(model.robot_options(x, loc, blocks_t)):
                    code = bits | intern(nl) << base
                    if m >= 0:
                        for y, c in model.outgoing[x].items():
                            if to < 0 or to == y:
                                code |= (m + 1) << lay.ch_shift[c][0]
                    sb = summary(nl, False)
                    lbit = gbit if sb & M_LIVE else 0
                    opts.append((code, fl, sb, gbit if sb & M_GONE else 0, k, lbit))
            out.append((fates, blocks_t, tuple(opts), len(out)))
        got = cache[key] = tuple(out)
        return got

    return entries


def explore_team(
    model: TeamModel, max_states: int | None = None, progress: Progress | None = None
) -> TeamGraph:
    """Explore every joint state reachable from the initial one (up to the budget);
    ``progress`` as for :func:`.explore.explore`."""
    budget = model.options.max_states if max_states is None else max_states
    t0 = time.perf_counter()
    lay = TeamLayout(model)
    g = TeamGraph(model, lay)
    entries = g.entries = _entries_fn(model, lay)
    R, S = model.R, model.N
    code0 = lay.encode(model.initial())
    index = {code0: 0}
    codes = g.codes
    codes.append(code0)
    g.parent.append(-1)
    g.choice.append(())
    g.depth.append(0)
    parent, choices, depth = g.parent, g.choice, g.depth
    succ_start, succ = g.succ_start, g.succ
    violations = g.violations
    locs = lay.locs
    g_shift, g_mask, m_loc = lay.g_shift, lay.g_mask, lay.m_loc
    s_crash, m_crash = lay.s_crash, lay.m_crash
    counting, alone_up, alone_max = lay.counting, lay.alone_up, lay.max_alone
    keep = lay.keep
    reduce = model.reduce
    phased, canon = lay.phased, lay.canon
    crash_on = model.options.crash
    bound = model.solitude_bound
    cap = bound + 1
    recv_order = (*range(1, R), 0)
    robots = range(R)
    max_alone = 0
    transitions = 0
    full = False
    i = 0
    while i < len(codes):
        c = codes[i]
        if progress is not None and not i % PROGRESS_EVERY:
            progress(i, len(codes))
        succ_start.append(len(succ))
        crashed0 = c >> s_crash & m_crash
        up = alone_up(c, cap)
        gkeys = [c >> g_shift[x] & g_mask[x] for x in robots]
        before = [locs[k & m_loc] for k in gkeys]
        crashes = [0]
        if crash_on and crashed0 == 0:
            crashes += [x + 1 for x in robots if before[x][0] < S]
        d1 = depth[i] + 1
        local: set[int] = set()
        for cr in crashes:
            crashed = crashed0 or cr
            ents = [entries(x, gkeys[x], crashed == x + 1) for x in robots]
            cbits = crashed << s_crash
            for ecombo in itertools.product(*(ents[x] for x in recv_order)):
                per = [None] * R
                for p, x in enumerate(recv_order):
                    per[x] = ecombo[p]
                for os in itertools.product(*(e[2] for e in per)):  # type: ignore[index]
                    transitions += 1
                    code, fl, mt, gone, live = cbits, 0, 0, 0, 0
                    for o in os:
                        code |= o[0]
                        fl |= o[1]
                        mt |= o[2]
                        gone |= o[3]
                        live |= o[5]
                    if reduce and gone:
                        code &= keep[gone]
                    if phased:
                        code = canon(code)
                    na = 0
                    if gone and live:
                        bits = up & counting[gone][live]
                        if bits:
                            code |= bits
                            na = alone_max(bits)
                    if fl & (F_CONFLICT | F_LOST):
                        _transition_checks(
                            model, violations, i, cr, per, ents, os, before, crashed0
                        )
                    j = index.get(code)
                    if j is None:
                        j = len(codes)
                        if j >= budget:
                            full = True
                            break
                        index[code] = j
                        codes.append(code)
                        parent.append(i)
                        choices.append(_choice(cr, per, ents, os))
                        depth.append(d1)
                        if na > max_alone:
                            max_alone = na
                            if na > bound and "solitude" not in violations:
                                violations["solitude"] = Witness(i, choices[j], j)
                        if mt & (M_ENDED | M_LOOP | M_MISSING):
                            _state_checks(model, lay, violations, i, choices[j], j, code, mt)
                    if j not in local:
                        local.add(j)
                        succ.append(j)
                if full:
                    break
            if full:
                break
        if full:
            g.complete = False
            break
        i += 1
    g.transitions = transitions
    succ_start.append(len(succ))
    for x in robots:
        sh = g_shift[x]
        g.entered.update((x, locs[k][0]) for k in {cc >> sh & m_loc for cc in codes})
    g.index = index
    for w in violations.values():
        if w.state < 0:  # a transition witness: its target
            w.state = index.get(successor_code(g, codes[w.parent], w.choice), -1)
    g.max_alone = max_alone
    g.seconds = time.perf_counter() - t0
    return g


def _choice(cr: int, per: list, ents: list, os: tuple) -> tuple:
    """The joint choice of one successor: (crash, entry index per robot, option per robot)."""
    return (cr, tuple(e[3] for e in per), tuple(o[4] for o in os))


def _transition_checks(model, violations, i, cr, per, ents, os, before, crashed0) -> None:
    for x, o in enumerate(os):
        fl = o[1]
        if fl & F_CONFLICT and "completeness" not in violations:
            violations["completeness"] = Witness(i, _choice(cr, per, ents, os), -1, x, "conflict")
        if fl & F_LOST and "spurious" not in violations:
            y = model.spurious(before, crashed0, x, fl >> STALE_SHIFT)
            if y:
                violations["spurious"] = Witness(
                    i, _choice(cr, per, ents, os), -1, x, f"partner:{y - 1}"
                )


def _state_checks(model, lay, violations, i, choice, j, code, mt) -> None:
    locs = lay.locs_of(code)
    crashed = code >> lay.s_crash & lay.m_crash
    if mt & M_QD and mt & M_QF and "agreement" not in violations and model.disagree(locs, crashed):
        violations["agreement"] = Witness(i, choice, j)
    if mt & M_ENDED and "inform" not in violations:
        gap = model.inform_gap(locs, lay.chans_of(code), crashed)
        if gap is not None:
            violations["inform"] = Witness(i, choice, j, gap[0], f"partner:{gap[1]}")
    if mt & M_LOOP and mt & M_UNCOMMITTED and "phantom" not in violations:
        x = model.phantom(locs)
        if x:
            violations["phantom"] = Witness(i, choice, j, x - 1)
    if mt & M_MISSING and "completeness" not in violations:
        for x in range(model.R):
            if crashed != x + 1:
                p = model.missing(locs[x])
                if p:
                    violations["completeness"] = Witness(i, choice, j, x, f"missing:{p - 1}")
                    break


def successor_code(g: TeamGraph, code: int, choice: tuple) -> int:
    """The packed state reached from ``code`` by ``choice``."""
    m, lay = g.model, g.layout
    cr, eidx, oidx = choice
    crashed = (code >> lay.s_crash & lay.m_crash) or cr
    out, gone, live = crashed << lay.s_crash, 0, 0
    for x in range(m.R):
        e = g.entries(x, lay.group(code, x), crashed == x + 1)[eidx[x]]  # type: ignore[operator]
        o = next(o for o in e[2] if o[4] == oidx[x])
        out |= o[0]
        gone |= o[3]
        live |= o[5]
    if m.reduce and gone:
        out &= lay.keep[gone]
    if gone and live:
        out |= lay.alone_up(code, m.solitude_bound + 1) & lay.counting[gone][live]
    return lay.canon(out)


def choices_of(g: TeamGraph, code: int):
    """Every joint choice from ``code`` (the graph's edges out of it), in BFS order."""
    m, lay = g.model, g.layout
    S, R = m.N, m.R
    crashed0 = code >> lay.s_crash & lay.m_crash
    crashes = [0]
    if m.options.crash and crashed0 == 0:
        crashes += [x + 1 for x in range(R) if lay.locs[lay.group(code, x) & lay.m_loc][0] < S]
    order = (*range(1, R), 0)
    for cr in crashes:
        crashed = crashed0 or cr
        ents = [g.entries(x, lay.group(code, x), crashed == x + 1) for x in range(R)]  # type: ignore[operator]
        for eidx in itertools.product(*(range(len(ents[x])) for x in order)):
            per = [0] * R
            for p, x in enumerate(order):
                per[x] = eidx[p]
            for oidx in itertools.product(*(range(len(ents[x][per[x]][2])) for x in range(R))):
                yield (cr, tuple(per), tuple(ents[x][per[x]][2][oidx[x]][4] for x in range(R)))


def team_traps(g: TeamGraph) -> int:
    """A reachable state from which no state with every robot out is reachable
    (smallest depth), or -1. Needs a complete graph."""
    import numpy as np

    n = len(g.codes)
    lay, m = g.layout, g.model
    st = [loc[0] for loc in lay.locs]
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


def team_stuck_run(g: TeamGraph, j: int, limit: int = 40) -> list[tuple[int, tuple]]:
    """From trap state ``j``, a run as deep as it goes without repeating a state, until
    it closes a cycle (or ``limit`` steps); as :func:`.explore.stuck_run`."""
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
        target = g.codes[k]
        choice = next(
            ch
            for ch in choices_of(g, g.codes[cur])
            if successor_code(g, g.codes[cur], ch) == target
        )
        out.append((k, choice))
        if not fresh:
            break
        seen.add(k)
        cur = k
    return out


class TeamStepper:
    """One joint tick of a :class:`.team.TeamModel` outside a search: the successors of
    a decoded state (what the conformance tests compare the runtime's steps against)."""

    def __init__(self, model: TeamModel) -> None:
        lay = TeamLayout(model)
        self.graph = TeamGraph(model, lay)
        self.graph.entries = _entries_fn(model, lay)

    def successors(self, s: tuple) -> set[tuple]:
        g = self.graph
        code = g.layout.encode(s)
        return {g.layout.decode(successor_code(g, code, ch)) for ch in choices_of(g, code)}
