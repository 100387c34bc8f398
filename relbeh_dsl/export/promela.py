"""The joint model of a commitment in Promela, for a cross-check by SPIN.

The same model as :mod:`relbeh_dsl.verify.model`, written as one Promela process: every
loop iteration is one joint tick inside an ``atomic`` block of a fixed number of steps
(crash choice, two channel fates, a ``d_step`` for delivery and the protocol's decided
part, the two robots' world choices, a ``d_step`` for the rest and the properties), so
SPIN's breadth-first search (``-DBFS``) finds shortest counterexamples in ticks, as the
Python checker does. Each tick prints ``TICK`` so a replayed trail counts its ticks.

What the two share is only the static analysis of the rule conditions (which reactions
the free world can choose in each situation, computed from the IR by
:mod:`relbeh_dsl.verify.conditions`): the protocol step, the channels, the timers and the
properties are written here a second time, in Promela. Every property is an assertion
guarded by ``CHK_<name>``; all are on unless SPIN is run with ``-DONLY -DCHK_<name>``.
``trap`` and ``reachability`` are graph properties (not assertions) and are checked by
the Python checker only.
"""

from __future__ import annotations

from collections.abc import Iterable

from relbeh_dsl import ir
from relbeh_dsl.verify.model import (
    R_ACCEPT,
    R_CONFLICT,
    R_NONE,
    R_REQUEST,
    R_SWITCH,
    CheckOptions,
    JointModel,
    ModelError,
)

#: Properties encoded as assertions.
ASSERTED = ("completeness", "solitude", "agreement", "inform", "phantom", "spurious")
E = 255  # empty channel slot / no message


def _code(rx) -> int:
    """A reaction as a byte: 0 none, 1 conflict, 2 request, 3 accept, 10 + target."""
    return {R_NONE: 0, R_CONFLICT: 1, R_REQUEST: 2, R_ACCEPT: 3}.get(
        rx.kind, 10 + rx.target if rx.kind == R_SWITCH else 0
    )


def _cond_expr(name: str, table: dict[int, int], default: int = 0) -> str:
    """``(x == k1 -> v1 : (x == k2 -> v2 : default))`` for a small lookup table."""
    out = str(default)
    for k in sorted(table, reverse=True):
        if table[k] != default:
            out = f"({name} == {k} -> {table[k]} : {out})"
    return out


def _pairs_expr(s: str, k: str, pairs: Iterable[tuple[int, int]]) -> str:
    items = [f"({s} == {a} && {k} == {b})" for a, b in sorted(pairs)]
    return "(" + " || ".join(items) + ")" if items else "0"


def to_promela(
    commitment: ir.Commitment, options: CheckOptions | None = None, *, loss: int | None = None
) -> str:
    """The Promela text of ``commitment``'s joint model under ``options``
    (or ``CheckOptions(loss=loss)`` when only ``loss`` is given).

    Two roles: the two-robot model below; more: the N-robot model
    (:mod:`relbeh_dsl.export.promela_team`). Raises
    :class:`relbeh_dsl.verify.ModelError` for commitments the model does not cover.
    """
    if options is None:
        options = CheckOptions(loss=loss if loss is not None else 0)
    if len(commitment.roles) != 2 or commitment.back_edges() or commitment.barriers():
        from relbeh_dsl.export.promela_team import to_promela_team

        return to_promela_team(commitment, options)
    m = JointModel(commitment, options)
    o = m.options
    T = m.timers
    N = m.N
    big = max(m.heard_cap, T.repeat, m.solitude_bound + 1)
    if big > 32000:
        raise ModelError("timers too long for the Promela model's counters; raise --tick")
    counter = "byte" if big < 250 else "short"  # heard / sent ticks and the solitude count
    roles = m.roles
    reach = {s: m.reach[s] for s in range(N)}
    loop_mask = sum(1 << s for s in m.LOOP)
    lines: list[str] = []
    w = lines.append
    w(f"/* relbeh joint model of commitment '{commitment.name}' ({roles[0]} = A, {roles[1]} = B)")
    w(
        f"   loss <= {o.loss if o.loss is not None else 'any'} consecutive per direction, "
        f"delay={int(o.delay)}, crash={int(o.crash)}, tick={o.tick}s"
    )
    w(
        "   states: "
        + ", ".join(f"{i}={n}" for i, n in enumerate(m.names))
        + f", {m.IDLE}=idle, {m.Q_DONE}=left(done), {m.Q_FAILED}=left(failed), {m.Q_NONE}=left(none) */"
    )
    w("#ifndef ONLY")
    for p in ASSERTED:
        w(f"#define CHK_{p} 1")
    w("#endif")
    consts = {
        "N": N,
        "IDLE": m.IDLE,
        "QD": m.Q_DONE,
        "QF": m.Q_FAILED,
        "QN": m.Q_NONE,
        "NONE": m.NONE,
        "REQ": m.REQ,
        "ACC": m.ACC,
        "DONE": m.DONE,
        "FAILED": m.FAILED,
        "TB": m.tiebreak if m.tiebreak >= 0 else E,
        "TREP": T.repeat,
        "TTO": T.timeout,
        "TREQ": T.request,
        "TEXP": T.expire,
        "RMAX": T.repeat_max,
        "HCAP": m.heard_cap,
        "BOUND": m.solitude_bound,
        "ACAP": m.solitude_bound + 1,
        "E": E,
        "LOSS": o.loss if o.loss is not None else 0,
        "UNBOUNDED": int(o.loss is None),
        "DELAY": int(o.delay),
        "CRASH": int(o.crash),
        "LOOPMASK": loop_mask,
    }
    for k, v in consts.items():
        w(f"#define {k} {v}")
    w(f"#define REACH(s) {_cond_expr('s', reach)}")
    w("#define AHEAD(k, s) ((k) < N && ((REACH(s) >> (k)) & 1))")
    w("#define BEHIND(k, s) ((k) < N && ((REACH(k) >> (s)) & 1))")
    w("#define ISEND(s) ((s) == DONE || (s) == FAILED)")
    w("#define ISLOOP(s) ((s) < N && ((LOOPMASK >> (s)) & 1))")
    w(f"#define MISSING_A {_pairs_expr('sA', 'kA', m.missing[0])}")
    w(f"#define MISSING_B {_pairs_expr('sB', 'kB', m.missing[1])}")
    w("")
    w(f"byte sA = IDLE, kA = NONE, rA; {counter} hA, tA;")
    w(f"byte sB = IDLE, kB = NONE, rB; {counter} hB, tB;")
    w("byte inAB = E, lateAB = E, lostAB, inBA = E, lateBA = E, lostBA;")
    w(f"byte crashed; {counter} alone;")
    w("/* per-tick temporaries, all zero between ticks */")
    w(
        "byte cr, fAB, fBA, wA, wB, dA, dB, mA, mB, lA, lB, oA, oB, flA, flB, sdA, sdB, pvA, pvB, xA, xB, psA, psB, pcr;"
    )
    w("")
    for x, r in (("A", 0), ("B", 1)):
        y = "B" if x == "A" else "A"
        w(_pre(x, y, r))
        w(_post(x, r))
    w(_inform("A", "B", "inAB", "lateAB", 1, 2))
    w(_inform("B", "A", "inBA", "lateBA", 2, 1))
    w("")
    w("active proctype joint() {")
    w("  do")
    w("  :: atomic {")
    w("    if")
    w("    :: cr = 0")
    w("    :: (CRASH && crashed == 0 && sA < N) -> cr = 1")
    w("    :: (CRASH && crashed == 0 && sB < N) -> cr = 2")
    w("    fi;")
    for ch in ("AB", "BA"):
        w("    if")
        w(f"    :: f{ch} = 0")
        w(f"    :: (in{ch} != E && (UNBOUNDED || lost{ch} < LOSS)) -> f{ch} = 1")
        w(f"    :: (DELAY && in{ch} != E) -> f{ch} = 2")
        w(f"    :: (in{ch} != E && late{ch} != E) -> f{ch} = 3")
        w("    fi;")
    w("    d_step {")
    w("      psA = sA; psB = sB; pcr = crashed;")
    w("      if :: (cr != 0) -> crashed = cr :: else -> skip fi;")
    for ch, to in (("AB", "B"), ("BA", "A")):
        w("      if")
        w(f"      :: (in{ch} == E) ->")
        w(
            f"         if :: (late{ch} != E) -> m{to} = late{ch}; l{to} = 2; lost{ch} = 0 :: else -> m{to} = E fi;"
        )
        w(f"         late{ch} = E")
        w("      :: else ->")
        w("         if")
        w(
            f"         :: (f{ch} == 0) -> m{to} = in{ch}; l{to} = 1; x{to} = late{ch} + 1; late{ch} = E; lost{ch} = 0"
        )
        w(f"         :: (f{ch} == 3) -> m{to} = in{ch}; l{to} = 1; late{ch} = E; lost{ch} = 0")
        w(f"         :: (f{ch} == 1) ->")
        w(
            f"            if :: (late{ch} != E) -> m{to} = late{ch}; l{to} = 2; lost{ch} = (UNBOUNDED -> 0 : 1)"
        )
        w(f"               :: else -> m{to} = E; lost{ch} = (UNBOUNDED -> 0 : lost{ch} + 1) fi;")
        w(f"            late{ch} = E")
        w("         :: else ->")
        w(
            f"            if :: (late{ch} != E) -> m{to} = late{ch}; l{to} = 2; lost{ch} = 0 :: else -> m{to} = E fi;"
        )
        w(f"            late{ch} = in{ch}")
        w("         fi")
        w("      fi;")
        w(f"      in{ch} = E;")
    w("      PRE_A; PRE_B")
    w("    };")
    for x, r in (("A", 0), ("B", 1)):
        w("    if")
        opts = _world_options(m, x, r)
        for guard, code in opts:
            w(f"    :: ({guard}) -> w{x} = {code}")
        w(f"    :: else -> w{x} = 0")
        w("    fi;")
    w("    d_step {")
    w("      POST_A; POST_B;")
    w("      inAB = oA; inBA = oB;")
    w("      if")
    w(
        "      :: (((sA > N || crashed == 1) && sB < N && crashed != 2) || ((sB > N || crashed == 2) && sA < N && crashed != 1)) ->"
    )
    w("         alone = (alone < ACAP -> alone + 1 : ACAP)")
    w("      :: else -> alone = 0")
    w("      fi;")
    w('      printf("TICK %d %d %d %d\\n", sA, sB, kA, kB);')
    w("#if CHK_completeness")
    w("      assert(!(flA & 1) && !(flB & 1));")
    w("      assert(!(crashed != 1 && MISSING_A) && !(crashed != 2 && MISSING_B));")
    w("#endif")
    w("#if CHK_solitude")
    w("      assert(alone <= BOUND);")
    w("#endif")
    w("#if CHK_agreement")
    w("      assert(!(crashed == 0 && ((sA == QD && sB == QF) || (sA == QF && sB == QD))));")
    w("#endif")
    w("#if CHK_inform")
    w("      assert(!GAP_A && !GAP_B);")
    w("#endif")
    w("#if CHK_phantom")
    w("      assert(!(ISLOOP(sA) && (sB == IDLE || sB == QN || (sB == REQ && kB == NONE))));")
    w("      assert(!(ISLOOP(sB) && (sA == IDLE || sA == QN || (sA == REQ && kA == NONE))));")
    w("#endif")
    w("#if CHK_spurious")
    w("      assert(!((flA & 2) && psB < N && pcr != 2) && !((flB & 2) && psA < N && pcr != 1));")
    w("#endif")
    w(
        "      cr = 0; fAB = 0; fBA = 0; wA = 0; wB = 0; dA = 0; dB = 0; mA = 0; mB = 0; lA = 0; lB = 0;"
    )
    w(
        "      oA = 0; oB = 0; flA = 0; flB = 0; sdA = 0; sdB = 0; pvA = 0; pvB = 0; xA = 0; xB = 0; psA = 0; psB = 0; pcr = 0"
    )
    w("    }")
    w("  }")
    w("  od")
    w("}")
    return "\n".join(lines) + "\n"


def _world_options(m: JointModel, x: str, r: int) -> list[tuple[str, int]]:
    """Guarded world choices: one per reaction of every decision situation."""
    out = []
    idle = m.reactions[r][("idle",)]
    if [rx.kind for rx in idle] != [R_NONE]:
        for rx in idle:
            out.append((f"d{x} == 2", _code(rx)))
    for key, rxs in m.reactions[r].items():
        if key == ("idle",) or [rx.kind for rx in rxs] == [R_NONE]:
            continue
        st, kn = key[0], key[1]
        pv = key[2] + 1 if len(key) == 3 else 0  # 1 + the state followed from, this tick
        for rx in rxs:
            out.append((f"d{x} == 1 && s{x} == {st} && k{x} == {kn} && pv{x} == {pv}", _code(rx)))
    return out


def _pre(x: str, y: str, r: int) -> str:
    """Delivery and the decided part of robot x's tick; sets d{x} (1: switch decision,
    2: setup decision) or finishes the tick (o{x} = message to send)."""
    cid = 1 if x == "A" else 2
    s, k, h, t, rp, msg, lat = f"s{x}", f"k{x}", f"h{x}", f"t{x}", f"r{x}", f"m{x}", f"l{x}"
    q = ("QD", "QF")
    if r == 0:
        idle = f"d{x} = 2"
    else:
        idle = (
            f"if :: ({msg} == REQ) -> {k} = REQ; {h} = {lat} :: else -> if :: ({k} == REQ) -> {h}++ :: else -> skip fi fi;"
            f" if :: ({k} != REQ || {h} > TREQ) -> {k} = NONE; {h} = 0 :: else -> d{x} = 2 fi"
        )
    quit_keep = f"{s} = ({s} == DONE -> {q[0]} : {q[1]}); {k} = NONE; {h} = 0; {t} = 0; {rp} = 0"
    body = f"""#define PRE_{x} \\
  o{x} = E; \\
  if \\
  :: (crashed == {cid}) -> {k} = NONE; {h} = 0; {t} = 0; {rp} = 0 \\
  :: else -> \\
    if \\
    :: ({s} > N) -> skip \\
    :: ({s} == IDLE) -> {t} = 0; {rp} = 0; {idle} \\
    :: else -> \\
      {t} = ({t} < TREP -> {t} + 1 : TREP); \\
      {h} = ({h} < HCAP -> {h} + 1 : HCAP); \\
      if :: (x{x} != 0 && x{x} != E + 1 && BEHIND(x{x} - 1, {s})) -> {rp} = 0 :: else -> skip fi; \\
      if :: ({msg} != E) -> {k} = {msg}; {h} = {lat}; if :: BEHIND({k}, {s}) -> {rp} = 0 :: else -> skip fi :: else -> skip fi; \\
      if \\
      :: ({s} == REQ && {k} == NONE) -> \\
        if \\
        :: ({h} >= TEXP) -> {s} = QN; {k} = NONE; {h} = 0; {t} = 0; {rp} = 0 \\
        :: else -> if :: ({t} >= TREP) -> {t} = 0; o{x} = {s} :: else -> skip fi \\
        fi \\
      :: (ISEND({s}) && ISEND({k}) && (TB == E || {s} == {k})) -> {quit_keep} \\
      :: (ISEND({s}) && ISEND({k}) && TB != E && {s} != {k} && {s} != TB) -> {s} = TB; {t} = 0; {rp} = 0; o{x} = TB \\
      :: else -> \\
        if \\
        :: ({h} > TTO) -> \\
          if \\
          :: ISEND({s}) -> {quit_keep} \\
          :: else -> {s} = QF; {k} = NONE; {h} = 0; {t} = 0; {rp} = 0; o{x} = FAILED; fl{x} = 2 \\
          fi \\
        :: else -> \\
          if \\
          :: AHEAD({k}, {s}) -> pv{x} = {s} + 1; {s} = {k}; {rp} = 0; sd{x} = 1 \\
          :: else -> if :: ({rp} < RMAX && BEHIND({k}, {s})) -> {rp}++; sd{x} = 1 :: else -> skip fi \\
          fi; \\
          if \\
          :: ISEND({s}) -> \\
            if :: (sd{x} || {t} >= TREP) -> {t} = 0; o{x} = {s} :: else -> skip fi \\
          :: else -> d{x} = 1 \\
          fi \\
        fi \\
      fi \\
    fi \\
  fi
"""
    return body


def _post(x: str, r: int) -> str:
    """Apply robot x's world choice w{x} at its decision point d{x}."""
    s, k, h, t, rp = f"s{x}", f"k{x}", f"h{x}", f"t{x}", f"r{x}"
    if r == 0:
        idle = f"if :: (w{x} == 2) -> {s} = REQ; {k} = NONE; {h} = 0; {t} = 0; {rp} = 0; o{x} = REQ :: else -> skip fi"
    else:
        idle = f"if :: (w{x} == 3) -> {s} = ACC; {t} = 0; {rp} = 0; o{x} = ACC :: else -> skip fi"
    return f"""#define POST_{x} \\
  if \\
  :: (d{x} == 2) -> {idle} \\
  :: (d{x} == 1) -> \\
    if \\
    :: (w{x} >= 10) -> {s} = w{x} - 10; {t} = 0; {rp} = 0; o{x} = {s} \\
    :: else -> \\
      if :: (w{x} == 1) -> fl{x} = fl{x} | 1 :: else -> skip fi; \\
      if :: (sd{x} || {t} >= TREP) -> {t} = 0; o{x} = {s} :: else -> skip fi \\
    fi \\
  :: else -> skip \\
  fi
"""


def _inform(x: str, y: str, inch: str, latech: str, cx: int, cy: int) -> str:
    """GAP_x: x ended, y still works without knowing, nothing in flight, x will not resend."""
    s, k, rp = f"s{x}", f"k{x}", f"r{x}"
    ex = f"(({s} == QD || {s} == DONE) -> DONE : FAILED)"
    return (
        f"#define GAP_{x} (crashed != {cx} && ({s} == QD || {s} == QF || ISEND({s})) && "
        f"crashed != {cy} && s{y} < N && !ISEND(s{y}) && k{y} != {ex} && {inch} == E && {latech} == E && "
        f"({s} > N || !({rp} < RMAX && BEHIND({k}, {s}))))"
    )
