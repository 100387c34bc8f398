"""The properties in the N-robot Promela model: the solitude counters and the assertions.

Split from :mod:`relbeh_dsl.export.promela_team`, which transcribes the joint tick:
these functions write the part of each tick that judges it (completeness, solitude,
agreement, phantom, inform, spurious), from the same generator state
(:class:`~relbeh_dsl.export.promela_base.GenBase`). Each takes the generator as
``self`` because it is a method of it in all but module.
"""

from __future__ import annotations

import itertools

from relbeh_dsl.export.promela_base import GenBase


def alone(self: GenBase) -> None:
    """Per robot: ticks committed since another robot left or crashed."""
    R = self.R
    for x in range(R):
        others = " || ".join(self.gone(y) for y in range(R) if y != x)
        self.w(
            f"      if :: (st[{x}] < S && crashed != {x + 1} && ({others})) -> "
            f"alone[{x}] = (alone[{x}] < ACAP -> alone[{x}] + 1 : ACAP) :: else -> alone[{x}] = 0 fi;"
        )


def missing_expr(self: GenBase) -> str:
    """Robot x meets a partner in a state neither ahead nor behind with no reaction
    (with phases: a position, so each partner's phase relative to x's counts too)."""
    m, R = self.m, self.R
    items = []
    for role in range(R):
        others = [i for i in range(R) if i != role]
        for st in range(self.S):
            if st in m.END:
                continue
            for vals in itertools.product(range(self.S + 1), repeat=len(others)):
                kn = [m.NONE] * R
                for i, v in zip(others, vals, strict=True):
                    kn[i] = v
                conds = [f"st[x] == {st}", f"rl[x] == {role + 1}"]
                conds += [f"kn[x * {R} + {i}] == {kn[i]}" for i in others]
                if not self.ext:
                    if m.missing((st, role, tuple(kn))):
                        items.append("(" + " && ".join(conds) + ")")
                    continue
                # a phase is read only for a partner at work (not unknown, not ended)
                phased = [i for i in others if kn[i] < self.S and kn[i] not in m.END]
                for rel in itertools.product((0, 1, 3), repeat=len(phased)):
                    kph = [0] * R
                    for i, d in zip(phased, rel, strict=True):
                        kph[i] = d
                    loc = m.idle_loc(0)._replace(st=st, role=role, kn=tuple(kn), kph=tuple(kph))
                    if m.missing(loc):
                        pc = [f"PD(kph[x * {R} + {i}], ph[x]) == {kph[i]}" for i in phased]
                        items.append("(" + " && ".join(conds + pc) + ")")
    return "(" + " || ".join(items) + ")" if items else "0"


def asserts(self: GenBase) -> None:
    w, R = self.w, self.R
    w("#if CHK_completeness")
    for x in range(R):
        w(f"      assert(!(fl[{x}] & 1));")
        w(f"      assert(!(crashed != {x + 1} && MISSING({x})));")
    w("#endif")
    w("#if CHK_solitude")
    for x in range(R):
        w(f"      assert(alone[{x}] <= BOUND);")
    w("#endif")
    w("#if CHK_agreement")
    qd = " || ".join(f"(st[{x}] == QD && crashed != {x + 1})" for x in range(R))
    qf = " || ".join(f"(st[{x}] == QF && crashed != {x + 1})" for x in range(R))
    w(f"      assert(!(({qd}) && ({qf})));")
    w("#endif")
    w("#if CHK_phantom")
    # the commitment never formed: the initiator (robot 0) idle, left with no outcome, or
    # still requesting; a crashed robot runs nothing
    unc = (
        "(st[0] == IDLE || st[0] == QN || (st[0] == REQ && rl[0] == 1 && ("
        + (" || ".join(f"bd[{self.k(0, i)}] == 0" for i in range(1, R)) or "0")
        + ")))"
    )
    for x in range(1, R):
        w(f"      assert(!(ISLOOP(st[{x}]) && crashed != {x + 1} && {unc}));")
    w("#endif")
    w("#if CHK_inform")
    for y in range(R):
        w(f"      assert(!{gap(self, y)});")
    w("#endif")
    # not asserted unless asked (-DCHK_unreached_<s>): SPIN's verdict on whether state s
    # is ever entered, for the checker's reachability property
    for s in range(self.S):
        w(f"#ifdef CHK_unreached_{s}")
        w(f"      assert({' && '.join(f'st[{x}] != {s}' for x in range(R))});")
        w("#endif")
    w("#if CHK_spurious")
    for x in range(R):
        cands = []
        for y in range(R):
            if y == x:
                continue
            for r in range(R):
                k = self.k(x, r)
                cands.append(
                    f"(pst[{y}] < S && pcr != {y + 1} && prl[{y}] == {r + 1} && ((stl[{x}] >> {r}) & 1)"
                    f" && (pbd[{k}] == 0 || pbd[{k}] == {y + 1}) && pkn[{k}] != NONE)"
                )
        w(f"      assert(!((fl[{x}] & 2) && ({' || '.join(cands)})));")
    w("#endif")


def gap(self: GenBase, y: int) -> str:
    """Robot y works on while no ended partner's end state can reach it."""
    R = self.R
    counted, informed = [], []
    for x in range(R):
        if x == y:
            continue
        e = f"((st[{x}] == QD || st[{x}] == DONE) -> DONE : FAILED)"
        ended = f"(st[{x}] == QD || st[{x}] == QF || ISEND(st[{x}]))"
        per_role = []
        for r in range(R):
            k = self.k(y, r)
            c = self.chan(x, y)
            heard = "1" if y == 0 else f"kn[{k}] != NONE"
            base = (
                f"(rl[{x}] == {r + 1} && rl[{y}] != {r + 1} && (bd[{k}] == 0 || bd[{k}] == {x + 1})"
                f" && {heard})"
            )
            behind = " || ".join(self.behind(x, f"kn[{self.k(x, i)}]") for i in range(R))
            news = (
                f"(kn[{k}] == {e} || cin[{c}] != 0 || clate[{c}] != 0 || "
                f"(st[{x}] < S && rp[{x}] < RMAX && ({behind})))"
            )
            per_role.append((base, news))
        ok = f"(crashed != {x + 1} && {ended})"
        counted.append(f"({ok} && (" + " || ".join(b for b, _ in per_role) + "))")
        informed.append(f"({ok} && (" + " || ".join(f"({b} && {n})" for b, n in per_role) + "))")
    working = f"(crashed != {y + 1} && st[{y}] < S && !ISEND(st[{y}]))"
    return f"({working} && ({' || '.join(counted)}) && !({' || '.join(informed)}))"
