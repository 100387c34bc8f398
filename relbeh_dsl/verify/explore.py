"""Breadth-first exploration of the joint model (:mod:`.team`), with a state budget.

Every state is reached first at its smallest depth, so the first violation of a property
found is the end of a shortest counterexample (in ticks). The graph keeps, per state,
its BFS parent and the ordinal of the transition that led there (traces are rebuilt
from them, :mod:`.paths`), and the deduplicated successor lists (for the trap property,
a backward search).

A joint state is packed into one int (:mod:`.layout`). A robot's tick (fates of its
incoming channels x its options) is computed once per group key and cached; each
option is one ready-to-OR int holding its code bits, its image under the symmetry
renaming (if any) and its flags and summary bits, so a joint successor, its renamed
twin and the flags of the tick are one OR of one int per robot.

A joint choice is ``(crash, entry per robot, option per robot)``: an *entry* is one
combination of fates of the channels into that robot. Successors are enumerated with
the crash outermost, then the entries of robots 1..N-1 and 0, then the options of
robots 0..N-1 (:func:`choices_of` yields them in that order; a choice's *ordinal* is
its place in it).

The properties are checked by hooks (:mod:`.hooks`): :data:`STATE_HOOKS` on every new
state, :data:`TRANSITION_HOOKS` on transitions with the flags they ask for.
"""

from __future__ import annotations

import itertools
import time
from array import array
from collections.abc import Callable
from dataclasses import dataclass, field

from relbeh_dsl.verify.hooks import (
    M_ENDED,
    M_GONE,
    M_LIVE,
    M_LOOP,
    M_MISSING,
    M_QD,
    M_QF,
    M_UNCOMMITTED,
    PROPERTIES,
    STATE_HOOKS,
    TRANSITION_HOOKS,
    StateHook,
    TransitionHook,
    Witness,
    state_checks,
    transition_checks,
)
from relbeh_dsl.verify.layout import Layout
from relbeh_dsl.verify.team import STALE_SHIFT, Joint, Local, TeamModel

__all__ = [
    "PROPERTIES",
    "STATE_HOOKS",
    "TRANSITION_HOOKS",
    "Graph",
    "Layout",
    "StateHook",
    "Stepper",
    "TransitionHook",
    "Witness",
    "choices_of",
    "explore",
    "nth_choice",
    "successor_code",
]

#: ``(states expanded, states found)`` during a search
Progress = Callable[[int, int], None]
PROGRESS_EVERY = 20_000
#: bits of the summary (``M_*``) in an option's packed meta field
SUMMARY_BITS = 8


class _States:
    def __init__(self, codes: list[int], layout: Layout) -> None:
        self._codes, self._layout = codes, layout

    def __len__(self) -> int:
        return len(self._codes)

    def __getitem__(self, i: int) -> Joint:
        return self._layout.decode(self._codes[i])


@dataclass
class Graph:
    """The explored graph of a :class:`.team.TeamModel`: packed states (``codes``), BFS
    parents, the ordinals of the choices that led there, depths, successor lists (CSR),
    the violations found. With symmetries, ``codes`` holds canonical forms."""

    model: TeamModel
    layout: Layout
    codes: list[int] = field(default_factory=list)
    parent: array = field(default_factory=lambda: array("i"))
    choice: array = field(default_factory=lambda: array("i"))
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


class _Meta:
    """The packed int of an option: its code bits, then its image under each renaming
    of :attr:`.layout.Layout.perms` (one code width each), then its flags, summary,
    gone and live bits."""

    def __init__(self, model: TeamModel, lay: Layout) -> None:
        R = model.R
        self.fl_bits = STALE_SHIFT + R
        self.m_fl = (1 << self.fl_bits) - 1
        self.sh_mt = self.fl_bits
        self.sh_gone = self.sh_mt + SUMMARY_BITS
        self.sh_live = self.sh_gone + R
        self.m_r = (1 << R) - 1
        self.images = len(lay.perms)
        self.shift = lay.width * (1 + self.images)

    def pack(self, lay: Layout, x: int, code: int, fl: int, sb: int, gone: int, live: int) -> int:
        meta = fl | sb << self.sh_mt | gone << self.sh_gone | live << self.sh_live
        v = code | meta << self.shift
        for k in range(self.images):
            v |= lay.image(code, k, x) << (lay.width * (k + 1))
        return v


def _entries_fn(model: TeamModel, lay: Layout, meta: _Meta):
    """``entries(x, group key, frozen)``: robot x's tick as a tuple of entries ``(fates,
    blocks, options, index, packed)``, each option ``(code bits, flags, summary bits,
    gone bit, k, live bit)`` and ``packed`` the options as :class:`_Meta` ints."""
    S = model.N
    #: per robot, per frozen (0/1): group key -> entries (explore reads them directly)
    cache: list[tuple[dict[int, tuple], dict[int, tuple]]] = [({}, {}) for _ in range(model.R)]
    m_loc, m_msg, m_lost = lay.m_loc, lay.m_msg, lay.m_lost
    intern, locs = lay.intern, lay.locs
    reduce = model.reduce
    END, LOOP = model.END, model.LOOP
    QD, QF, QN, IDLE = model.Q_DONE, model.Q_FAILED, model.Q_NONE, model.IDLE

    def summary(loc: Local, frozen: bool) -> int:
        st = loc.st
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
        per = cache[x][frozen]
        got = per.get(gkey)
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
        fate_lists: list[tuple[tuple, ...]]  # per channel: (fate, delivered, late, lost)
        if reduce and (frozen or loc.st > S):  # nothing reaches it: channels stay empty
            fate_lists = [((-1, (), -1, 0),) for _ in chans]
        else:
            fate_lists = [model.channel_fates(ch) for _, ch in chans]
        out: list[tuple] = []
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
            packed = tuple(meta.pack(lay, x, o[0], o[1], o[2], o[3], o[5]) for o in opts)
            out.append((fates, blocks_t, tuple(opts), len(out), packed))
        got = per[gkey] = tuple(out)
        return got

    entries.cache = cache  # type: ignore[attr-defined]
    return entries


def explore(
    model: TeamModel,
    max_states: int | None = None,
    progress: Progress | None = None,
    state_hooks: tuple[StateHook, ...] | None = None,
    transition_hooks: tuple[TransitionHook, ...] | None = None,
) -> Graph:
    """Explore every joint state reachable from the initial one (up to the budget);
    ``progress(expanded, found)`` is called every :data:`PROGRESS_EVERY` states. With
    :meth:`.team.TeamModel.symmetries`, one state of each orbit is kept (its smallest
    code); every property is invariant under them, so verdicts and depths are those of
    the full graph."""
    budget = model.options.max_states if max_states is None else max_states
    s_hooks = STATE_HOOKS if state_hooks is None else state_hooks
    t_hooks = TRANSITION_HOOKS if transition_hooks is None else transition_hooks
    s_bits = 0
    for h in s_hooks:
        s_bits |= h.needs
    t_flags = 0
    for th in t_hooks:
        t_flags |= th.flags
    t0 = time.perf_counter()
    lay = Layout(model)
    meta = _Meta(model, lay)
    g = Graph(model, lay)
    entries = g.entries = _entries_fn(model, lay, meta)
    R, S = model.R, model.N
    code0 = lay.canonical(lay.encode(model.initial()))
    index = {code0: 0}
    codes = g.codes
    codes.append(code0)
    g.parent.append(-1)
    g.choice.append(-1)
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
    m_code, width = lay.m_code, lay.width
    nperm = meta.images
    perms = lay.perms
    #: per renaming: (shift of its image, keep mask per set of robots gone)
    slices = [(width * (k + 1), [keep[pg] for pg in lay.perm_set[k]]) for k in range(nperm)]
    image_alone = lay.image_alone
    ecache = entries.cache
    #: alone bits -> (largest alone field, their image under each renaming)
    alone_cache: dict[int, tuple[int, tuple[int, ...]]] = {}
    aimgs: tuple[int, ...] = ()
    ms, m_fl, sh_mt, sh_gone, sh_live, m_r = (
        meta.shift,
        meta.m_fl,
        meta.sh_mt,
        meta.sh_gone,
        meta.sh_live,
        meta.m_r,
    )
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
            crashes += [x + 1 for x in robots if before[x].st < S]
        d1 = depth[i] + 1
        local: set[int] = set()
        t = -1  # the ordinal of the transition
        for cr in crashes:
            crashed = crashed0 or cr
            ents = []
            for x in robots:
                fz = crashed == x + 1
                e = ecache[x][fz].get(gkeys[x])
                ents.append(entries(x, gkeys[x], fz) if e is None else e)
            cb = crashed << s_crash
            if crashed:
                for k in range(nperm):
                    cb |= (perms[k][crashed - 1] + 1) << s_crash << slices[k][0]
            # every joint option of this crash choice, in choices_of order
            if R == 2:
                e0s, e1s = ents
                vals = [cb | a | b for e1 in e1s for e0 in e0s for a in e0[4] for b in e1[4]]
            elif R == 3:
                e0s, e1s, e2s = ents
                vals = [
                    cb | a | b | d
                    for e1 in e1s
                    for e2 in e2s
                    for e0 in e0s
                    for a in e0[4]
                    for b in e1[4]
                    for d in e2[4]
                ]
            else:
                vals = []
                for ecombo in itertools.product(*ents[1:], ents[0]):  # receive order
                    part = [cb]
                    for x in robots:  # robot x's entry sits at x - 1, robot 0's last
                        part = [v | o for v in part for o in ecombo[x - 1][4]]
                    vals.extend(part)
            for q, v in enumerate(vals):
                t += 1
                mt = v >> ms
                code = v & m_code
                fl = mt & m_fl
                gone = mt >> sh_gone & m_r
                bits = na = 0
                if gone:
                    if reduce:
                        code &= keep[gone]
                    live = mt >> sh_live & m_r
                    if live:
                        bits = up & counting[gone][live]
                        if bits:
                            code |= bits
                            got = alone_cache.get(bits)
                            if got is None:
                                got = alone_cache[bits] = (
                                    alone_max(bits),
                                    tuple(image_alone(bits, k) for k in range(nperm)),
                                )
                            na, aimgs = got
                if phased:
                    code = canon(code)
                key = code
                for k in range(nperm):
                    sh, keep_k = slices[k]
                    img = v >> sh & m_code
                    if gone:
                        if reduce:
                            img &= keep_k[gone]
                        if bits:
                            img |= aimgs[k]
                    if img < key:
                        key = img
                if fl & t_flags:
                    os = next(itertools.islice(_combos(ents), q, None))
                    flags = [o >> ms & m_fl for o in os]
                    transition_checks(model, t_hooks, violations, i, t, flags, before, crashed0)
                j = index.get(key)
                if j is None:
                    j = len(codes)
                    if j >= budget:
                        full = True
                        break
                    index[key] = j
                    codes.append(key)
                    parent.append(i)
                    choices.append(t)
                    depth.append(d1)
                    if na > max_alone:
                        max_alone = na
                        if na > bound and "solitude" not in violations:
                            violations["solitude"] = Witness(i, t, j)
                    sb = mt >> sh_mt
                    if sb & s_bits:
                        state_checks(model, lay, s_hooks, violations, i, t, j, code, sb)
                if j not in local:
                    local.add(j)
                    succ.append(j)
            if full:
                break
        transitions += t + 1
        if full:
            g.complete = False
            break
        i += 1
    g.transitions = transitions
    succ_start.append(len(succ))
    for x in robots:
        sh = g_shift[x]
        sts = {locs[k].st for k in {cc >> sh & m_loc for cc in codes}}
        for p in (tuple(robots), *lay.perms):
            g.entered.update((p[x], st) for st in sts)
    g.index = index
    for w in violations.values():
        w.choice = nth_choice(g, codes[w.parent], w.choice)  # type: ignore[arg-type]
        w.code = successor_code(g, codes[w.parent], w.choice)
        if w.state < 0:  # a transition witness: its target
            w.state = index.get(lay.canonical(w.code), -1)
    g.max_alone = max_alone
    g.seconds = time.perf_counter() - t0
    return g


def _combos(ents: list):
    """Per joint choice of one crash choice, the packed option of each robot (robot
    order), in :func:`choices_of` order: the entries in receive order (robots 1..N-1,
    then 0), then the options in robot order."""
    R = len(ents)
    order = (*range(1, R), 0)
    for ecombo in itertools.product(*(ents[x] for x in order)):
        per = [ecombo[x - 1] for x in range(R)]  # robot x sits at x - 1, robot 0 last
        yield from itertools.product(*(e[4] for e in per))


def successor_code(g: Graph, code: int, choice: tuple) -> int:
    """The packed state reached from ``code`` by ``choice``, as the tick produces it
    (with the phase canonical form, without symmetry renaming: see
    :meth:`.layout.Layout.canonical`)."""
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


def choices_of(g: Graph, code: int):
    """Every joint choice from ``code`` (the graph's edges out of it), in BFS order."""
    m, lay = g.model, g.layout
    S, R = m.N, m.R
    crashed0 = code >> lay.s_crash & lay.m_crash
    crashes = [0]
    if m.options.crash and crashed0 == 0:
        crashes += [x + 1 for x in range(R) if lay.locs[lay.group(code, x) & lay.m_loc].st < S]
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


def nth_choice(g: Graph, code: int, t: int) -> tuple:
    """The joint choice of ordinal ``t`` from ``code``."""
    return next(itertools.islice(choices_of(g, code), t, None))


class Stepper:
    """One joint tick of a :class:`.team.TeamModel` outside a search: the successors of
    a decoded state (what the conformance tests compare the runtime's steps against)."""

    def __init__(self, model: TeamModel) -> None:
        lay = Layout(model)
        self.graph = Graph(model, lay)
        self.graph.entries = _entries_fn(model, lay, _Meta(model, lay))

    def successors(self, s: Joint) -> set[Joint]:
        g = self.graph
        code = g.layout.encode(s)
        return {g.layout.decode(successor_code(g, code, ch)) for ch in choices_of(g, code)}
