"""Breadth-first exploration of the joint model (:mod:`.team`), with a state budget.

Every state is reached first at its smallest depth, so the first violation of a property
found is the end of a shortest counterexample (in ticks). The graph keeps, per state,
its BFS parent and the choice that led there (traces are rebuilt from them), and the
deduplicated successor lists (for the trap property, a backward search).

A joint state is packed into one int; the fields of each robot's *group* -- its local
state id and the channels into it -- are contiguous, so one shift and mask give the key
of everything that robot's tick depends on. A robot's tick (fates of its incoming
channels x its options) is computed once per group key and cached as ready-to-OR ints,
so a joint successor is the OR of one choice per robot.

A joint choice is ``(crash, entry per robot, option per robot)``: an *entry* is one
combination of fates of the channels into that robot. Successors are enumerated with
the crash outermost, then the entries of robots 1..N-1 and 0, then the options of
robots 0..N-1.

The properties are checked by hooks (:data:`STATE_HOOKS`, :data:`TRANSITION_HOOKS`):
each gets the model, the violations found so far and the step, and records a
:class:`Witness` for the property it judges.
"""

from __future__ import annotations

import itertools
import time
from array import array
from collections.abc import Callable
from dataclasses import dataclass, field

from relbeh_dsl.verify.model import F_CONFLICT, F_JOIN, F_LOST
from relbeh_dsl.verify.team import STALE_SHIFT, Channel, Joint, Local, TeamModel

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
    "late",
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


# per-option summary bits, ORed over the robots of a joint choice
M_GONE, M_LIVE, M_QD, M_QF, M_ENDED, M_LOOP, M_UNCOMMITTED, M_MISSING = (1 << k for k in range(8))
LOC_BITS = 24


class Layout:
    """Bit layout of a packed N-robot joint state (see the module doc)."""

    def __init__(self, model: TeamModel) -> None:
        R = model.R
        self.model = model
        self.msg_bits = (model.max_msgs + 1).bit_length()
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
        self.locs: list[Local] = []
        self.ids: dict[Local, int] = {}
        #: repeatable phases: states equal up to a shift of every phase are one state
        self.phased = bool(model.ext and model.back)
        self._loc_shift: dict[tuple[int, int], int] = {}
        self._msg_shift: dict[tuple[int, int], int] = {}

    def canon(self, code: int) -> int:
        """``code`` with every phase (the robots', the ones they heard, the ones on the
        air) shifted so that the first robot committed in a setup or Loop state is in
        phase 0. The model only compares phases (an end state's is always 0), so this
        merges states that behave alike (docs/protocol.md: store the difference, not
        the counter). With nobody in a setup or Loop state no phase is read again, and
        a crashed robot's are never read: they are 0."""
        if not self.phased:
            return code
        m, locs, m_loc, N, END = self.model, self.locs, self.m_loc, self.model.N, self.model.END
        crashed = code >> self.s_crash & self.m_crash
        d = -1
        for x, sh in enumerate(self.g_shift):
            loc = locs[code >> sh & m_loc]
            if loc.st < N and loc.st not in END and crashed != x + 1:
                d = loc.ph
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
                        mst, mrole, mroles, mph, mlat = m.msgs[v - 1][:5]
                        since = m.msg_since[v - 1] if len(m.msgs[v - 1]) > 5 else -1
                        if d < 0:
                            mph = 0
                        elif mst not in END:
                            mph = (mph - d) % 4
                        nv = 1 + m.msg(mst, mrole, mroles, mph, mlat, since)
                        self._msg_shift[(v, d)] = nv
                    out = out & ~(m_msg << s) | nv << s
        return out

    def intern(self, loc: Local) -> int:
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

    def locs_of(self, code: int) -> tuple[Local, ...]:
        return tuple(self.locs[code >> sh & self.m_loc] for sh in self.g_shift)

    def chans_of(self, code: int) -> tuple[Channel, ...]:
        return tuple(
            Channel(
                (code >> si & self.m_msg) - 1,
                (code >> sl & self.m_msg) - 1,
                code >> sx & self.m_lost,
            )
            for si, sl, sx in self.ch_shift
        )

    def decode(self, code: int) -> Joint:
        """The joint state packed in ``code``."""
        alone = tuple(code >> sh & self.m_alone for sh in self.s_alone)
        crashed = code >> self.s_crash & self.m_crash
        return Joint(self.locs_of(code), self.chans_of(code), crashed, alone)

    def encode(self, s: Joint) -> int:
        locs, chans, crashed, alone = s
        code = crashed << self.s_crash
        for a, sh in zip(alone, self.s_alone, strict=True):
            code |= a << sh
        for x, loc in enumerate(locs):
            code |= self.intern(loc) << self.g_shift[x]
        for (inflight, late, lost), (si, sl, sx) in zip(chans, self.ch_shift, strict=True):
            code |= (inflight + 1) << si | (late + 1) << sl | lost << sx
        return code


def _shift_loc(m: TeamModel, loc: Local, d: int) -> Local:
    """A committed robot's local state with every phase it holds ``d`` phases earlier
    (``d`` < 0: every phase 0)."""
    if loc.st >= m.N:
        return loc
    if d < 0:
        return loc._replace(ph=0, kph=(0,) * len(loc.kph))
    kn, end = loc.kn, m.END
    kph = tuple(
        (p - d) % 4 if i != loc.role and kn[i] != m.NONE and kn[i] not in end else p
        for i, p in enumerate(loc.kph)
    )
    return loc._replace(ph=loc.ph if loc.st in end else (loc.ph - d) % 4, kph=kph)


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
    parents, choices and depths, successor lists (CSR), the violations found."""

    model: TeamModel
    layout: Layout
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


def _entries_fn(model: TeamModel, lay: Layout):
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
        if reduce and (frozen or loc.st > S):  # nothing reaches it: channels stay empty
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


def explore(
    model: TeamModel,
    max_states: int | None = None,
    progress: Progress | None = None,
    state_hooks: tuple[StateHook, ...] | None = None,
    transition_hooks: tuple[TransitionHook, ...] | None = None,
) -> Graph:
    """Explore every joint state reachable from the initial one (up to the budget);
    ``progress(expanded, found)`` is called every :data:`PROGRESS_EVERY` states."""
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
    g = Graph(model, lay)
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
            crashes += [x + 1 for x in robots if before[x].st < S]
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
                    if fl & t_flags:
                        _transition_checks(
                            model, t_hooks, violations, i, cr, per, ents, os, before, crashed0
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
                        if mt & s_bits:
                            _state_checks(
                                model, lay, s_hooks, violations, i, choices[j], j, code, mt
                            )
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
        g.entered.update((x, locs[k].st) for k in {cc >> sh & m_loc for cc in codes})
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


@dataclass(frozen=True)
class StateHook:
    """A property judged on every newly found state whose summary has every bit of
    ``needs`` (the OR over the robots of their option summaries, ``M_*``).
    ``check(model, layout, code)`` returns ``(robot, detail)`` for a violation, or
    None."""

    name: str
    needs: int
    check: Callable[[TeamModel, Layout, int], tuple[int, str] | None]


@dataclass(frozen=True)
class TransitionHook:
    """A property judged on a transition in which some robot's option has a flag of
    ``flags`` (``F_*``). ``check(model, before, crashed, x, flags)`` gets the robots'
    local states before the tick and robot x's option flags; it returns ``(robot,
    detail)`` for a violation, or None."""

    name: str
    flags: int
    check: Callable[[TeamModel, list, int, int, int], tuple[int, str] | None]


def _agreement(m: TeamModel, lay: Layout, code: int):
    crashed = code >> lay.s_crash & lay.m_crash
    return (-1, "") if m.disagree(lay.locs_of(code), crashed) else None


def _inform(m: TeamModel, lay: Layout, code: int):
    crashed = code >> lay.s_crash & lay.m_crash
    gap = m.inform_gap(lay.locs_of(code), lay.chans_of(code), crashed)
    return None if gap is None else (gap[0], f"partner:{gap[1]}")


def _phantom(m: TeamModel, lay: Layout, code: int):
    x = m.phantom(lay.locs_of(code))
    return (x - 1, "") if x else None


def _missing(m: TeamModel, lay: Layout, code: int):
    locs = lay.locs_of(code)
    crashed = code >> lay.s_crash & lay.m_crash
    for x in range(m.R):
        if crashed != x + 1:
            p = m.missing(locs[x])
            if p:
                return x, f"missing:{p - 1}"
    return None


def _conflict(m: TeamModel, before: list, crashed0: int, x: int, fl: int):
    return (x, "conflict") if fl & F_CONFLICT else None


def _spurious(m: TeamModel, before: list, crashed0: int, x: int, fl: int):
    if not fl & F_LOST:
        return None
    y = m.spurious(before, crashed0, x, fl >> STALE_SHIFT)
    return (x, f"partner:{y - 1}") if y else None


def _late(m: TeamModel, before: list, crashed0: int, x: int, fl: int):
    """Robot x accepts a request whose initiator had already given up (left)."""
    return (x, "partner:0") if fl & F_JOIN and before[0].st == m.Q_NONE else None


#: The properties judged on states, in the order they are tried on one state. A new
#: property is one more hook here (docs/verification.md, "Adding to the model").
STATE_HOOKS: tuple[StateHook, ...] = (
    StateHook("agreement", M_QD | M_QF, _agreement),
    StateHook("inform", M_ENDED, _inform),
    StateHook("phantom", M_LOOP | M_UNCOMMITTED, _phantom),
    StateHook("completeness", M_MISSING, _missing),
)
#: The properties judged on transitions.
TRANSITION_HOOKS: tuple[TransitionHook, ...] = (
    TransitionHook("completeness", F_CONFLICT, _conflict),
    TransitionHook("spurious", F_LOST, _spurious),
    TransitionHook("late", F_JOIN, _late),
)


def _transition_checks(model, hooks, violations, i, cr, per, ents, os, before, crashed0) -> None:
    for x, o in enumerate(os):
        fl = o[1]
        for h in hooks:
            if fl & h.flags and h.name not in violations:
                got = h.check(model, before, crashed0, x, fl)
                if got is not None:
                    choice = _choice(cr, per, ents, os)
                    violations[h.name] = Witness(i, choice, -1, got[0], got[1])


def _state_checks(model, lay, hooks, violations, i, choice, j, code, mt) -> None:
    for h in hooks:
        if mt & h.needs == h.needs and h.name not in violations:
            got = h.check(model, lay, code)
            if got is not None:
                violations[h.name] = Witness(i, choice, j, got[0], got[1])


def successor_code(g: Graph, code: int, choice: tuple) -> int:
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
    it closes a cycle (or ``limit`` steps): where the robots get stuck."""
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


class Stepper:
    """One joint tick of a :class:`.team.TeamModel` outside a search: the successors of
    a decoded state (what the conformance tests compare the runtime's steps against)."""

    def __init__(self, model: TeamModel) -> None:
        lay = Layout(model)
        self.graph = Graph(model, lay)
        self.graph.entries = _entries_fn(model, lay)

    def successors(self, s: Joint) -> set[Joint]:
        g = self.graph
        code = g.layout.encode(s)
        return {g.layout.decode(successor_code(g, code, ch)) for ch in choices_of(g, code)}


def path_to(g: Graph, j: int) -> list[int]:
    """State indices from the initial state to ``j`` (a shortest path)."""
    out = []
    while j >= 0:
        out.append(j)
        j = g.parent[j]
    return out[::-1]
