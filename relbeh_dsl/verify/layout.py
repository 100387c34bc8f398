"""How a joint state of :class:`.team.TeamModel` is packed into one int, and the
canonical forms the search stores: phase shifts (repeatable phases) and renamings of
interchangeable robots (symmetry).

The fields of each robot's *group* -- its local state id and the channels into it --
are contiguous, so one shift and mask give the key of everything that robot's tick
depends on. A robot's local state is interned to an id (:meth:`Layout.intern`).

**Symmetry.** For each renaming ``p`` of :meth:`.team.TeamModel.symmetries`,
:meth:`Layout.image` maps a code to the code of the renamed state: robot x's group
moves to robot ``p[x]``'s place, channel ``y->x`` to ``p[y]->p[x]``, and every robot
name held in a local state or a message is renamed. The map works field by field and
sends an empty field to an empty one, so the image of an OR of disjoint fields is the
OR of their images: the explorer ORs the images of the robots' options as it ORs the
options. The search stores the smallest of a state's images (its canonical form).
"""

from __future__ import annotations

from collections.abc import Sequence

from relbeh_dsl.verify.team import Channel, Joint, Local, TeamModel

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
        #: per local state id: its phase if it is at work (setup or Loop), else -1
        self.loc_ph: list[int] = []
        #: per robot: (group, phase shift, crashed) -> the shifted group
        self._grp_shift: list[dict[tuple[int, int, bool], int]] = [{} for _ in range(R)]
        self.m_low = (1 << self.g_shift[0]) - 1  # the alone and crash fields
        self.ids: dict[Local, int] = {}
        #: repeatable phases: states equal up to a shift of every phase are one state
        self.phased = bool(model.ext and model.back)
        self._loc_shift: dict[tuple[int, int], int] = {}
        self._msg_shift: dict[tuple[int, int], int] = {}
        self.width = shift  # the bits of a code
        self.m_code = full
        #: the renamings the model is symmetric under (identity left out)
        self.perms = model.symmetries()
        chan_at = {ch: c for c, ch in enumerate(model.channels)}
        #: per renaming: channel c -> the channel it becomes
        self._chan_map = [
            tuple(chan_at[(p[y], p[x])] for y, x in model.channels) for p in self.perms
        ]
        #: per renaming: the set of robots gone (a bit mask) it becomes
        self.perm_set = [
            tuple(sum(1 << p[x] for x in range(R) if g >> x & 1) for g in range(1 << R))
            for p in self.perms
        ]
        #: per robot: the channels whose fields a robot's option may set (into it, and
        #: the in-flight field of those out of it)
        self._own = [
            tuple(sorted({*model.incoming[x], *model.outgoing[x].values()})) for x in range(R)
        ]
        self._loc_img: list[dict[int, int]] = [{} for _ in self.perms]
        self._msg_img: list[dict[int, int]] = [{} for _ in self.perms]

    def canon(self, code: int) -> int:
        """``code`` with every phase (the robots', the ones they heard, the ones on the
        air) shifted so that the first robot committed in a setup or Loop state is in
        phase 0. The model only compares phases (an end state's is always 0), so this
        merges states that behave alike (docs/protocol.md: store the difference, not
        the counter). With nobody in a setup or Loop state no phase is read again, and
        a crashed robot's are never read: they are 0."""
        if not self.phased:
            return code
        crashed = code >> self.s_crash & self.m_crash
        lph, m_loc = self.loc_ph, self.m_loc
        d = -1
        for x, sh in enumerate(self.g_shift):
            if crashed != x + 1:
                p = lph[code >> sh & m_loc]
                if p >= 0:
                    d = p
                    break
        if not d:
            return code
        out = code & self.m_low
        for x, sh in enumerate(self.g_shift):
            gk = code >> sh & self.g_mask[x]
            frozen = crashed == x + 1
            cache = self._grp_shift[x]
            ng = cache.get((gk, d, frozen))
            if ng is None:
                ng = cache[(gk, d, frozen)] = self._shift_group(x, gk, d, frozen)
            out |= ng << sh
        return out

    def _shift_group(self, x: int, gk: int, d: int, frozen: bool) -> int:
        """Robot x's group ``gk`` with every phase ``d`` earlier (:meth:`canon`)."""
        m, locs, m_loc, END = self.model, self.locs, self.m_loc, self.model.END
        base = self.g_shift[x]
        code = gk << base
        out = code
        if not frozen:  # a crashed robot's phases are never read
            k = gk & m_loc
            nk = self._loc_shift.get((k, d))
            if nk is None:
                nk = self._loc_shift[(k, d)] = self.intern(_shift_loc(m, locs[k], d))
            out = out & ~m_loc << base | nk << base
        m_msg = self.m_msg
        for c in m.incoming[x]:
            si, sl, _ = self.ch_shift[c]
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
        return out >> base

    def intern(self, loc: Local) -> int:
        i = self.ids.get(loc)
        if i is None:
            i = self.ids[loc] = len(self.locs)
            if i > self.m_loc:
                raise ValueError("too many robot states for the packed layout")
            self.locs.append(loc)
            st = loc.st
            self.loc_ph.append(loc.ph if st < self.model.N and st not in self.model.END else -1)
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

    def chan_view(self, code: int) -> ChanView:
        """The channels of ``code``, each decoded when read."""
        return ChanView(self, code)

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

    # ----------------------------------------------------------------- symmetry

    def image(self, code: int, k: int, robot: int = -1) -> int:
        """The code of the state ``code`` renamed by ``self.perms[k]``. With ``robot``:
        of the fields robot's option sets only (its local state, the channels into it,
        the in-flight field of those out of it), the rest taken as empty."""
        p, model = self.perms[k], self.model
        cmap, limg, mimg = self._chan_map[k], self._loc_img[k], self._msg_img[k]
        m_msg, m_loc = self.m_msg, self.m_loc
        out = 0
        robots = range(model.R) if robot < 0 else (robot,)
        for x in robots:
            v = code >> self.g_shift[x] & m_loc
            nv = limg.get(v)
            if nv is None:
                nv = limg[v] = self.intern(model.permute_loc(self.locs[v], p))
            out |= nv << self.g_shift[p[x]]
        chans = range(len(model.channels)) if robot < 0 else self._own[robot]
        for c in chans:
            si, sl, sx = self.ch_shift[c]
            ti, tl, tx = self.ch_shift[cmap[c]]
            for s, t in ((si, ti), (sl, tl)):
                v = code >> s & m_msg
                if v:
                    nv = mimg.get(v)
                    if nv is None:
                        nv = mimg[v] = 1 + model.permute_msg(v - 1, p)
                    out |= nv << t
            out |= (code >> sx & self.m_lost) << tx
        if robot < 0:
            out |= self.image_alone(code, k)
            cr = code >> self.s_crash & self.m_crash
            out |= (p[cr - 1] + 1 if cr else 0) << self.s_crash
        return out

    def image_alone(self, code: int, k: int) -> int:
        """The alone fields of ``code`` renamed by ``self.perms[k]`` (the rest empty)."""
        p, out = self.perms[k], 0
        for x, sh in enumerate(self.s_alone):
            out |= (code >> sh & self.m_alone) << self.s_alone[p[x]]
        return out

    def canonical(self, code: int) -> int:
        """The smallest code of the renamings of ``code`` (``code`` itself without
        symmetries)."""
        best = code
        for k in range(len(self.perms)):
            v = self.image(code, k)
            if v < best:
                best = v
        return best


class ChanView(Sequence[Channel]):
    """The channels of one packed state, indexable like ``chans_of``'s tuple."""

    __slots__ = ("_code", "_lay")

    def __init__(self, lay: Layout, code: int) -> None:
        self._lay, self._code = lay, code

    def __len__(self) -> int:
        return len(self._lay.ch_shift)

    def __getitem__(self, c: int) -> Channel:  # type: ignore[override]
        lay, code = self._lay, self._code
        si, sl, sx = lay.ch_shift[c]
        return Channel(
            (code >> si & lay.m_msg) - 1, (code >> sl & lay.m_msg) - 1, code >> sx & lay.m_lost
        )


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
