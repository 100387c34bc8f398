"""Repeatable phases and barriers (IR 1.2) in the Promela model, as the single verifier
core models them (:mod:`relbeh_dsl.verify.team`, docs/protocol.md).

Each robot holds its phase modulo 4 (``ph``), the phase and the barrier latches it last
heard per role (``kph``, ``kb``) and its own latches (``lat``); every message carries
the sender's phase and latches (none in an end state). A position (phase, state) is
ahead of another when its phase is one later, or in the same phase by the DAG; an end
state is ahead of every state that can reach it. A barrier's partner part holds when
every named partner is known at my position with the barrier's latch set, and an
``again`` edge is open only once every partner is known in my phase. Heard latches
are kept only while the partner's known position is mine or ahead, and at the end of a
tick every phase is shifted so that the first robot at work (committed, not crashed,
not in an end state) is in phase 0 -- the checker's canonical form
(``explore.Layout.canon``), so SPIN stores the checker's states.

Each function takes the generator (:class:`~relbeh_dsl.export.promela_base.GenBase`)
and writes or returns one part of the text.
"""

from __future__ import annotations

import itertools

from relbeh_dsl.export.promela_base import GenBase, bitset_macro, cond_expr, int_type

#: per-tick temporaries of the extension, zeroed with the others
SCRATCH = ("cd", "ip", "bp", "bk", "mph", "mlat")
SCRATCH_PER_ROBOT = ("wl", "pl", "gd")


def declare(g: GenBase) -> None:
    """The macros and the variables of phases and latches."""
    m, S, R, w = g.m, g.S, g.R, g.w
    w(f"#define XU {g.ext_unit}")
    w(f"#define XMAX {4 << len(m.barrier_list)}")
    w("#define PD(a, b) (((a) - (b) + 4) % 4)")
    w(bitset_macro("ENDR", m.end_reach))
    w("#define ENDAHEAD(k, s) ((ENDR(s, (k) / 31) >> ((k) % 31)) & 1)")
    w(
        "#define POSAHEAD(k, kp, s, p) ((k) < S && !ISEND(s) && (ISEND(k) -> ENDAHEAD(k, s) : "
        "(PD(kp, p) == 1 || (PD(kp, p) == 0 && AHEAD(k, s)))))"
    )
    w("#define POSBEHIND(k, kp, s, p) ((k) < S && POSAHEAD(s, p, k, kp))")
    w(f"#define BACK(a, b) {cond_expr(f'((a) * {S} + (b))', {a * S + b: 1 for a, b in m.back})}")
    w(f"#define BACKFROM(s) {cond_expr('(s)', {s: 1 for s, b in m.back_from.items() if b})}")
    lt = int_type(1 << len(m.barrier_list), "barriers")  # a latch mask
    w(f"byte ph[{R}], kph[{R * R}]; {lt} lat[{R}], kb[{R * R}];")
    # bk: the follow key, up to 4 (S + 1); wl and pl: latch masks
    w(f"{g.small} cd, ip, bp, mph; int bk; {lt} mlat, wl[{R}], pl[{R}]; byte gd[{R}];")


def latch_bits(g: GenBase, st: int) -> int:
    """The barriers latched in state ``st``, as a bit mask."""
    bits = 0
    for bit, _ in g.m.latch_at[st]:
        bits |= bit
    return bits


def xkeys(g: GenBase, st: int):
    """Every (my latches, barriers whose partner part holds, back-edge guard) a robot
    can decide with in ``st``: the extension of the decision key."""
    bits = latch_bits(g, st)
    subsets = [s for s in range(bits + 1) if s & ~bits == 0]
    guards = (False, True) if g.m.back_from[st] else (True,)
    return itertools.product(subsets, subsets, guards)


def xkey_cond(x: int, xkey: tuple) -> list[str]:
    lat, plat, guard = xkey
    return [f"lat[{x}] == {lat}", f"pl[{x}] == {plat}", f"gd[{x}] == {int(guard)}"]


def decision_inputs(g: GenBase, x: int) -> str:
    """Statements computing robot x's ``pl`` (the barriers whose partner part holds at
    its position) and ``gd`` (every partner known in its phase, where an ``again`` edge
    leaves its state), for the world's choice."""
    m = g.m
    per_state = {}
    for st in range(g.S):
        terms = [f"({partner_part(g, x, st, bit)} -> {bit} : 0)" for bit, _ in m.latch_at[st]]
        if terms:
            per_state[st] = " + ".join(terms)
    pl = "0"
    for st in sorted(per_state, reverse=True):
        pl = f"(st[{x}] == {st} -> {per_state[st]} : {pl})"
    inphase = g.all_partners(x, f"kph[{{k}}] == ph[{x}]")
    return f"pl[{x}] = {pl}; gd[{x}] = (BACKFROM(st[{x}]) -> {inphase} : 1)"


def partner_part(g: GenBase, x: int, st: int, bit: int) -> str:
    """The partner part of barrier ``bit`` for robot x in state ``st`` (the checker's
    ``plat``, :mod:`relbeh_dsl.verify.robot`): each named partner other than me known at
    my position with the latch set -- every one for ``all[R] C``, one for its dual
    ``any[R] C`` (IR 1.3; none named but me: ``all`` holds, ``any`` does not)."""
    m = g.m
    heard = [
        (
            q,
            f"(kn[{g.k(x, q)}] == {st} && kph[{g.k(x, q)}] == ph[{x}] && (kb[{g.k(x, q)}] & {bit}))",
        )
        for q in m.bar_roles[bit]
    ]
    if bit in m.bar_any:
        return "(" + (" || ".join(f"(rl[{x}] != {q + 1} && {h})" for q, h in heard) or "0") + ")"
    return " && ".join(f"(rl[{x}] == {q + 1} || {h})" for q, h in heard) or "1"


def follow_scan(g: GenBase, x: int, ks: int, ind: str) -> None:
    """One known partner (order slot ``ks``) in robot x's search for the position
    furthest ahead: an end state first, then the next phase, then the DAG rank."""
    w = g.w
    w(f"{ind}if :: (ko[{ks}] != 0) ->")
    for i in range(g.R):
        k = g.k(x, i)
        w(f"{ind}   if :: (ko[{ks}] == {i + 1}) -> i0 = kn[{k}]; ip = kph[{k}] :: else -> skip fi;")
    key = f"((ISEND(i0) -> 2 : 0) + (PD(ip, ph[{x}]) == 1 -> 1 : 0)) * {g.S + 1} + RANK(i0) + 1"
    w(f"{ind}   if :: POSAHEAD(i0, ip, st[{x}], ph[{x}]) ->")
    w(f"{ind}         if :: (best == NONE || {key} > bk) -> best = i0; bp = ip; bk = {key}")
    w(f"{ind}         :: else -> skip fi")
    w(f"{ind}      :: (!POSAHEAD(i0, ip, st[{x}], ph[{x}]) && POSBEHIND(i0, ip, st[{x}], ph[{x}])) -> bany = 1")  # fmt: skip
    w(f"{ind}      :: else -> skip fi")
    w(f"{ind}:: else -> skip fi;")


def followed(x: int) -> str:
    """After a follow: the latches drop, the phase is the partner's (not an end's)."""
    return f"; lat[{x}] = 0; ph[{x}] = (ISEND(best) -> ph[{x}] : bp)"


def switched(x: int) -> str:
    """Before a switch's message: an ``again`` edge starts the next phase."""
    return f"ph[{x}] = (BACK(st[{x}], w[{x}] - 10) -> (ph[{x}] + 1) % 4 : ph[{x}]); lat[{x}] = 0; "


def latched(x: int) -> str:
    """A reaction that stays: new latches are sent at once."""
    return f"if :: (wl[{x}] != lat[{x}]) -> sd[{x}] = 1; lat[{x}] = wl[{x}] :: else -> skip fi;"


def settle(g: GenBase, x: int) -> None:
    """A committed robot's fields made canonical, as the checker's ``loc_of``: no phase
    or latch in an end state, heard latches only from partners at my position or ahead."""
    w = g.w
    w(f"      if :: (st[{x}] < S && !rq[{x}]) ->")
    w(f"         if :: ISEND(st[{x}]) -> ph[{x}] = 0; lat[{x}] = 0 :: else -> skip fi;")
    for i in range(g.R):
        k = g.k(x, i)
        mine = f"(kn[{k}] == st[{x}] && kph[{k}] == ph[{x}])"
        w(
            f"         if :: (kb[{k}] != 0 && !({mine} || POSAHEAD(kn[{k}], kph[{k}], st[{x}], ph[{x}])))"
            f" -> kb[{k}] = 0 :: else -> skip fi;"
        )
    w("         skip")
    w("      :: else -> skip fi;")


def canon(g: GenBase) -> None:
    """Every phase (robots', heard, on the air) shifted so that the first robot at work
    is in phase 0; with nobody at work, every phase 0 (a crashed robot's stay 0)."""
    if not g.m.back:
        return
    w, R = g.w, g.R
    w("      cd = 255;")
    for x in range(R):
        w(
            f"      if :: (cd == 255 && st[{x}] < S && !ISEND(st[{x}]) && crashed != {x + 1}) -> cd = ph[{x}]"
            " :: else -> skip fi;"
        )
    slots = [f"{a}[{c}]" for c in range(g.C) for a in ("cin", "clate")]
    w("      if")
    w("      :: (cd == 255) ->")
    for x in range(R):
        zero = "; ".join([f"ph[{x}] = 0", *(f"kph[{g.k(x, i)}] = 0" for i in range(R))])
        w(f"         if :: (st[{x}] < S && crashed != {x + 1}) -> {zero} :: else -> skip fi;")
    for v in slots:
        w(
            f"         if :: ({v} != 0) -> {v} = {v} - XU * ((({v} - 1) / XU) % 4) :: else -> skip fi;"
        )
    w("         skip")
    w("      :: (cd != 255 && cd != 0) ->")
    for x in range(R):
        w(f"         if :: (st[{x}] < S && crashed != {x + 1}) ->")
        for i in range(R):
            k = g.k(x, i)
            w(
                f"              if :: (rl[{x}] != {i + 1} && kn[{k}] != NONE && !ISEND(kn[{k}])) -> "
                f"kph[{k}] = PD(kph[{k}], cd) :: else -> skip fi;"
            )
        w(f"              if :: !ISEND(st[{x}]) -> ph[{x}] = PD(ph[{x}], cd) :: else -> skip fi")
        w("            :: else -> skip fi;")
    for v in slots:
        w(f"         if :: ({v} != 0 && !ISEND(({v} - 1) % S)) -> mph = (({v} - 1) / XU) % 4;")
        w(f"              {v} = {v} + XU * PD(mph, cd) - XU * mph :: else -> skip fi;")
    w("         skip")
    w("      :: else -> skip")
    w("      fi;")
