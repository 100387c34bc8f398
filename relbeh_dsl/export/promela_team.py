"""The N-robot joint model (:mod:`relbeh_dsl.verify.team`) in Promela, for SPIN.

A second transcription of the model, written independently of the Python step: one
process, one ``atomic`` block per joint tick (crash choice, channel fates, delivery,
the initiator's arrival order, each robot's protocol step up to its world choice, the
world choices, the rest of the step and the properties), so SPIN's breadth-first search
counts ticks as the checker does and stores exactly the checker's joint states: every
field the checker keeps canonical (idle, left and crashed robots, the repeat counter
when nobody is behind, the channels into a robot that left) is made canonical here too.
What the two share is only the static analysis of the rule conditions (which reactions
the free world can choose at each decision, and where a reaction is missing).

The encodings of roles, robots and messages are :class:`GenBase`'s
(:mod:`relbeh_dsl.export.promela_base`); the properties are written by
:mod:`relbeh_dsl.export.promela_team_props`, phases and barriers by
:mod:`relbeh_dsl.export.promela_phases`.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator

from relbeh_dsl import ir
from relbeh_dsl.export import promela_phases as phases
from relbeh_dsl.export.promela_base import ASSERTED, GenBase, bitset_macro, cond_expr, reaction_code
from relbeh_dsl.export.promela_team_props import alone, asserts, missing_expr
from relbeh_dsl.verify.model import R_NONE, R_REQUEST, CheckOptions
from relbeh_dsl.verify.team import TeamModel


def to_promela_team(commitment: ir.Commitment, options: CheckOptions) -> str:
    """The Promela text of ``commitment``'s N-robot joint model under ``options``.

    Rule priorities come with the shared reaction analysis; repeatable phases and
    barriers (IR 1.2) are written by :mod:`relbeh_dsl.export.promela_phases`."""
    return _Gen(TeamModel(commitment, options)).text()


# the scratch variables of one tick, zeroed at its end so SPIN stores only the joint state
_SCRATCH = ("cr", "po", "pcr", "mst", "mrl", "mine", "best", "bany", "stale", "i0", "mv")  # fmt: skip
_SCRATCH_PER_ROBOT = ("rq", "lv", "d", "w", "o", "ot", "fl", "sd", "pvv", "dc", "stl", "pst", "prl", "pa")  # fmt: skip


class _Gen(GenBase):
    """The joint tick, written from the generator's state (:class:`GenBase`)."""

    # ------------------------------------------------------------------ text

    def text(self) -> str:
        m, R, S, C = self.m, self.R, self.S, self.C
        T, o = m.timers, m.options
        w = self.w
        c = m.commitment
        w(f"/* relbeh joint model of commitment '{c.name}', {R} robots (A = {m.roles[0]}, the")
        w(
            f"   initiator); loss <= {o.loss if o.loss is not None else 'any'} consecutive per channel, "
            f"delay={int(o.delay)}, crash={int(o.crash)}, tick={o.tick}s"
        )
        w(
            "   states: "
            + ", ".join(f"{i}={n}" for i, n in enumerate(m.names))
            + f", {m.IDLE}=idle, {m.Q_DONE}=left(done), {m.Q_FAILED}=left(failed), {m.Q_NONE}=left(none)"
        )
        w("   roles: " + ", ".join(f"{i + 1}={r}" for i, r in enumerate(m.roles)))
        w(
            "   channels: "
            + ", ".join(f"{i}={m.label(y)}->{m.label(x)}" for i, (y, x) in enumerate(m.channels))
            + " */"
        )
        w("#ifndef ONLY")
        for p in ASSERTED:
            w(f"#define CHK_{p} 1")
        w("#endif")
        consts = {
            "S": S,
            "NONE": m.NONE,
            "IDLE": m.IDLE,
            "QD": m.Q_DONE,
            "QF": m.Q_FAILED,
            "QN": m.Q_NONE,
            "REQ": m.REQ,
            "ACC": m.ACC,
            "DONE": m.DONE,
            "FAILED": m.FAILED,
            "TB": m.tiebreak if m.tiebreak >= 0 else self.NOTB,
            "NOTB": self.NOTB,
            "TREP": T.repeat,
            "TTO": T.timeout,
            "TREQ": T.request,
            "TEXP": T.expire,
            "TGAP": T.min_gap,
            "RMAX": T.repeat_max,
            "HCAP": m.heard_cap,
            "BOUND": m.solitude_bound,
            "ACAP": m.solitude_bound + 1,
            "LOSS": o.loss if o.loss is not None else 0,
            "UNBOUNDED": int(o.loss is None),
            "DELAY": int(o.delay),
            "CRASH": int(o.crash),
        }
        for k, v in consts.items():
            w(f"#define {k} {v}")
        # bit sets over the states, in 31-bit words: SPIN's int has 32 bits
        nw = (S + 30) // 31
        loop = sum(1 << s for s in m.LOOP)
        w(bitset_macro("REACH", m.reach))
        w(f"#define LOOPW(k) {cond_expr('(k)', {k: loop >> (31 * k) & 0x7FFFFFFF for k in range(nw)})}")  # fmt: skip
        w(f"#define RANK(s) {cond_expr('s', dict(enumerate(m.rank)))}")
        w("#define AHEAD(k, s) ((k) < S && ((REACH(s, (k) / 31) >> ((k) % 31)) & 1))")
        w("#define BEHIND(k, s) ((k) < S && ((REACH(k, (s) / 31) >> ((s) % 31)) & 1))")
        w("#define ISEND(s) ((s) == DONE || (s) == FAILED)")
        w("#define ISLOOP(s) ((s) < S && ((LOOPW((s) / 31) >> ((s) % 31)) & 1))")
        if self.ext:
            phases.declare(self)
        cnt, mt, sm = self.counter, self.msgtype, self.small
        w("")
        w(f"{sm} st[{R}] = IDLE, kn[{R * R}] = NONE;")
        w(f"{sm} rl[{R}], rp[{R}], bd[{R * R}], ko[{R * R}], to[{R}], pf[{R}], pv[{R * R}];")
        w(f"{cnt} hd[{R * R}], sn[{R}], ax[{R}], sc[{R}], cl[{R}] = TGAP;")
        w(f"{mt} cin[{C}], clate[{C}];")
        w(f"byte clost[{C}], crashed; {cnt} alone[{R}];")
        w("/* per-tick temporaries, all zero between ticks */")
        w(
            f"{sm} cr, f[{C}], da[{2 * C}], rq[{R}], lv[{R}], d[{R}], w[{R}], ot[{R}], fl[{R}], sd[{R}], pvv[{R}], dc[{R}], stl[{R}], po, pcr;"
        )
        w(
            f"{sm} pst[{R}], prl[{R}], pa[{R}], pkn[{R * R}], pbd[{R * R}], mst, mrl, mine, best, bany, stale, i0;"
        )
        w(f"{mt} dm[{2 * C}], o[{R}], mv;")
        w("")
        w(f"#define MISSING(x) {missing_expr(self)}")
        w("")
        w("active proctype joint() {")
        w("  do")
        w("  :: atomic {")
        self.crash_choice()
        self.fate_choices()
        w("    d_step {")
        self.save_pre()
        self.delivery()
        w("    };")
        self.order_choice()
        for x in range(R):
            self.pre(x)
        for x in range(R):
            self.world(x)
        for x in range(R):
            w("    d_step {")
            self.post(x)
            w("      skip")
            w("    };")
        w("    d_step {")
        self.channels_out()
        alone(self)
        if self.ext:
            phases.canon(self)
        w('      printf("TICK\\n");')
        asserts(self)
        self.reset()
        w("    }")
        w("  }")
        w("  od")
        w("}")
        return "\n".join(self.lines) + "\n"

    # ------------------------------------------------------------------ choices

    def crash_choice(self) -> None:
        w = self.w
        w("    if")
        w("    :: cr = 0")
        for x in range(self.R):
            w(f"    :: (CRASH && crashed == 0 && st[{x}] < S) -> cr = {x + 1}")
        w("    fi;")

    def fate_choices(self) -> None:
        w = self.w
        for c, (_y, x) in enumerate(self.m.channels):
            live = f"!(st[{x}] > S || cr == {x + 1} || crashed == {x + 1}) && cin[{c}] != 0"
            w("    if")
            w(f"    :: f[{c}] = 0")
            w(f"    :: ({live} && (UNBOUNDED || clost[{c}] < LOSS)) -> f[{c}] = 1")
            w(f"    :: ({live} && DELAY) -> f[{c}] = 2")
            w(f"    :: ({live} && clate[{c}] != 0) -> f[{c}] = 3")
            w("    fi;")

    def save_pre(self) -> None:
        w = self.w
        w("      pcr = crashed;")
        w("      if :: (cr != 0) -> crashed = cr :: else -> skip fi;")
        for x in range(self.R):
            w(f"      pst[{x}] = st[{x}]; prl[{x}] = rl[{x}];")
            for i in range(self.R):
                k = self.k(x, i)
                w(f"      pkn[{k}] = kn[{k}]; pbd[{k}] = bd[{k}];")

    def delivery(self) -> None:
        w = self.w
        for c, (_y, x) in enumerate(self.m.channels):
            a, b = 2 * c, 2 * c + 1
            w("      if")
            w(f"      :: {self.gone(x)} -> cin[{c}] = 0; clate[{c}] = 0; clost[{c}] = 0")
            w("      :: else ->")
            w("        if")
            w(f"        :: (cin[{c}] == 0) ->")
            w(
                f"           if :: (clate[{c}] != 0) -> dm[{a}] = clate[{c}]; da[{a}] = 2; clost[{c}] = 0 :: else -> skip fi;"
            )
            w(f"           clate[{c}] = 0")
            w(f"        :: (cin[{c}] != 0 && f[{c}] == 0) ->")
            w(
                f"           if :: (clate[{c}] != 0) -> dm[{a}] = clate[{c}]; da[{a}] = 2; dm[{b}] = cin[{c}]; da[{b}] = 1"
            )
            w(f"              :: else -> dm[{a}] = cin[{c}]; da[{a}] = 1 fi;")
            w(f"           clate[{c}] = 0; clost[{c}] = 0")
            w(
                f"        :: (cin[{c}] != 0 && f[{c}] == 3) -> dm[{a}] = cin[{c}]; da[{a}] = 1; clate[{c}] = 0; clost[{c}] = 0"
            )
            w(f"        :: (cin[{c}] != 0 && f[{c}] == 1) ->")
            w(
                f"           if :: (clate[{c}] != 0) -> dm[{a}] = clate[{c}]; da[{a}] = 2; clost[{c}] = (UNBOUNDED -> 0 : 1)"
            )
            w(f"              :: else -> clost[{c}] = (UNBOUNDED -> 0 : clost[{c}] + 1) fi;")
            w(f"           clate[{c}] = 0")
            w(f"        :: (cin[{c}] != 0 && f[{c}] == 2) ->")
            w(
                f"           if :: (clate[{c}] != 0) -> dm[{a}] = clate[{c}]; da[{a}] = 2; clost[{c}] = 0 :: else -> skip fi;"
            )
            w(f"           clate[{c}] = cin[{c}]")
            w("        fi;")
            w(f"        cin[{c}] = 0")
            w("      fi;")
        for x in range(self.R):
            unbound = " || ".join(f"bd[{self.k(x, i)}] == 0" for i in range(1, self.R)) or "0"
            cond = f"st[{x}] == REQ && rl[{x}] == 1 && ({unbound})" if x == 0 else "0"
            w(f"      rq[{x}] = ({cond} -> 1 : 0);")

    def order_choice(self) -> None:
        """The orders robots hear their senders in (:meth:`.robot.RobotTick._orders`):
        the initiator, still requesting, any order (``po``); with four robots or more an
        acceptor the initiator first, then its fellow acceptors in any order (``pa``).
        Only orders of at least two delivered senders are offered: the rest give the
        same tick."""
        w = self.w
        for x in range(self.R if self.R > 3 else 1):
            senders = self.fellows(x)
            perms = list(itertools.permutations(senders))
            if len(perms) < 2:
                continue
            two = " + ".join(f"(dm[{2 * self.chan(y, x)}] != 0)" for y in senders)
            var = "po" if x == 0 else f"pa[{x}]"
            guard = f"rq[0] && ({two}) >= 2" if x == 0 else f"({two}) >= 2"
            w("    if")
            w(f"    :: {var} = 0")
            for n in range(1, len(perms)):
                w(f"    :: ({guard}) -> {var} = {n}")
            w("    fi;")

    def fellows(self, x: int) -> list[int]:
        """The senders robot x may hear in any order: every acceptor for the initiator,
        the other acceptors for an acceptor."""
        return [y for y in range(1, self.R) if y != x]

    # ------------------------------------------------------------------ robot step

    def pre(self, x: int) -> None:
        """Aging, delivery and the decided part of robot x's tick; sets d[x] (1:
        switch decision, 2: request decision, 3: accept decision) or finishes. A few
        d_steps (SPIN bounds their length): aging, one per sender, the decision."""
        w, R = self.w, self.R
        w(f"    d_step {{ /* robot {self.m.label(x)}: aging */")
        w("      if")
        w(f"      :: (crashed == {x + 1}) ->")
        self.reset_fields(x, keep_role=True, indent="         ")
        w(f"      :: (st[{x}] > S) -> skip")
        w("      :: else ->")
        w(f"         lv[{x}] = 1; sn[{x}] = (sn[{x}] < TREP -> sn[{x}] + 1 : TREP);")
        w(f"         if :: (st[{x}] < S) ->")
        w(
            f"              if :: rq[{x}] -> ax[{x}] = (ax[{x}] < HCAP -> ax[{x}] + 1 : HCAP) :: else -> skip fi;"
        )
        for i in range(R):
            k = self.k(x, i)
            w(
                f"              if :: (rl[{x}] != {i + 1} && (rl[{x}] != 1 || bd[{k}] != 0)) -> hd[{k}] = (hd[{k}] < HCAP -> hd[{k}] + 1 : HCAP) :: else -> skip fi;"
            )
        w("              skip")
        if x != 0:
            w(
                f"            :: else -> if :: pf[{x}] -> ax[{x}] = ax[{x}] + 1 :: else -> skip fi; cl[{x}] = (cl[{x}] < TGAP -> cl[{x}] + 1 : TGAP)"
            )
        else:
            w("            :: else -> skip")
        w("         fi")
        w("      fi")
        w("    };")
        # receive: the initiator in the chosen order; an acceptor the initiator first,
        # then (four robots or more) its fellows in the chosen order
        if x != 0:
            self.recv_step(x, 0)
        perms = list(itertools.permutations(self.fellows(x)))
        if len(perms) > 1 and (x == 0 or R > 3):
            var = "po" if x == 0 else f"pa[{x}]"
            w("    if")
            for n, perm in enumerate(perms):
                w(f"    :: ({var} == {n}) ->")
                for y in perm:
                    self.recv_step(x, y)
                w("      skip")
            w("    fi;")
        else:
            for y in perms[0] if perms else ():
                self.recv_step(x, y)
        w(f"    d_step {{ /* robot {self.m.label(x)}: decide */")
        w(f"      if :: lv[{x}] ->")
        self.decide(x)
        w("      :: else -> skip fi")
        w("    };")

    def recv_step(self, x: int, y: int) -> None:
        self.w(f"    d_step {{ /* robot {self.m.label(x)} hears {self.m.label(y)} */")
        self.w(f"      if :: lv[{x}] ->")
        self.recv_channel(x, y, "         ")
        self.w("         skip")
        self.w("      :: else -> skip fi")
        self.w("    };")

    def recv_channel(self, x: int, y: int, ind: str) -> None:
        c = self.chan(y, x)
        for slot in (2 * c, 2 * c + 1):
            self.w(f"{ind}if :: (dm[{slot}] != 0) ->")
            self.recv(x, y, f"dm[{slot}] - 1", f"da[{slot}]", ind + "     ")
            self.w(f"{ind}   :: else -> skip fi;")

    def recv(self, x: int, y: int, msg: str, age: str, ind: str) -> None:
        """One delivered message ``msg`` (0-based) from robot y, ``age`` ticks old."""
        w, R, S = self.w, self.R, self.S
        ext = "; mph = (mv / XU) % 4; mlat = mv / (XU * 4)" if self.ext else ""
        w(f"{ind}mv = {msg}; mst = mv % S; mrl = (mv / S) % {R}{ext};")
        heard = "; kph[{k}] = mph; kb[{k}] = mlat" if self.ext else ""
        w(f"{ind}if")
        w(f"{ind}:: (st[{x}] < S) ->")
        w(f"{ind}   if")
        w(f"{ind}   :: (mrl + 1 == rl[{x}]) -> skip")
        if x == 0:
            w(f"{ind}   :: (mrl + 1 != rl[{x}] && rq[{x}]) ->")
            for i in range(R):
                k = self.k(x, i)
                w(f"{ind}      if :: (mrl == {i}) ->")
                w(f"{ind}         if :: (bd[{k}] == 0) -> bd[{k}] = {y + 1} :: else -> skip fi;")
                w(f"{ind}         if :: (bd[{k}] == {y + 1}) ->")
                self.append_order(x, i, f"{ind}            ", f"kn[{k}] == NONE")
                w(f"{ind}            kn[{k}] = mst; hd[{k}] = {age}" + heard.format(k=k))
                w(f"{ind}            :: else -> skip fi")
                w(f"{ind}         :: else -> skip fi;")
            allb = " && ".join(f"bd[{self.k(x, i)}] != 0" for i in range(1, R))
            w(f"{ind}      if :: ({allb}) -> rq[{x}] = 0; ax[{x}] = 0 :: else -> skip fi")
        w(f"{ind}   :: else ->")
        # committed receive: binding check, superseded, learning, known
        for i in range(R):
            k = self.k(x, i)
            w(f"{ind}      if :: (mrl == {i} && !(bd[{k}] != 0 && bd[{k}] != {y + 1})) ->")
            if i == 0 and x != 0:
                vec = f"(mv / {S * R})"
                mine = " : ".join(
                    f"(rl[{x}] == {r + 1} -> {self.digit(vec, r)}" for r in range(1, R)
                )
                w(f"{ind}         mine = {mine} : 0{')' * (R - 1)};")
                w(f"{ind}         if :: (mine != 0 && mine != {x + 1}) ->")
                self.reset_fields(x, keep_role=False, indent=f"{ind}            ")
                w(f"{ind}            st[{x}] = IDLE; fl[{x}] = fl[{x}] | 4")
                w(f"{ind}         :: else ->")
                for j in range(1, R):
                    kj = self.k(x, j)
                    w(
                        f"{ind}            if :: (bd[{kj}] == 0) -> bd[{kj}] = {self.digit(vec, j)} :: else -> skip fi;"
                    )
                w(f"{ind}            skip")
                w(f"{ind}         fi")
                w(f"{ind}      :: else -> skip fi;")
                w(
                    f"{ind}      if :: (mrl == {i} && st[{x}] < S && !(bd[{k}] != 0 && bd[{k}] != {y + 1})) ->"
                )
            w(f"{ind}         if :: (bd[{k}] == 0) -> bd[{k}] = {y + 1} :: else -> skip fi;")
            self.append_order(x, i, f"{ind}         ", f"kn[{k}] == NONE")
            w(f"{ind}         kn[{k}] = mst; hd[{k}] = {age}{heard.format(k=k)};")
            w(
                f"{ind}         if :: {self.behind(x, 'mst', 'mph')} -> rp[{x}] = 0 :: else -> skip fi"
            )
            w(f"{ind}      :: else -> skip fi;")
        w(f"{ind}      skip")
        w(f"{ind}   fi")
        if x != 0:
            w(f"{ind}:: (st[{x}] == IDLE && mrl == 0) ->")
            w(f"{ind}   if")
            w(
                f"{ind}   :: (mst == REQ) -> pf[{x}] = 1; ax[{x}] = {age}; sc[{x}] = (mv / {self.since_unit}) % (TEXP + 1); pv[{self.k(x, 0)}] = 1;"
            )
            vec = f"(mv / {S * R})"
            for j in range(1, R):
                w(f"{ind}      pv[{self.k(x, j)}] = {self.digit(vec, j)};")
            w(f"{ind}      skip")
            w(f"{ind}   :: (mst != REQ && pf[{x}]) -> pf[{x}] = 0; ax[{x}] = 0; sc[{x}] = 0;")
            for j in range(R):
                w(f"{ind}      pv[{self.k(x, j)}] = 0;")
            w(f"{ind}      skip")
            w(f"{ind}   :: else -> skip")
            w(f"{ind}   fi")
        w(f"{ind}:: else -> skip")
        w(f"{ind}fi")

    def append_order(self, x: int, role: int, ind: str, cond: str) -> None:
        """If ``cond``: put role into robot x's first free order slot."""
        w = self.w
        opts = []
        for s in range(self.R):
            free = [f"ko[{self.k(x, t)}] != 0" for t in range(s)] + [f"ko[{self.k(x, s)}] == 0"]
            opts.append(f":: ({' && '.join(free)}) -> ko[{self.k(x, s)}] = {role + 1}")
        w(
            f"{ind}if :: ({cond}) -> if "
            + " ".join(opts)
            + " :: else -> skip fi :: else -> skip fi;"
        )

    def reset_fields(self, x: int, keep_role: bool, indent: str) -> None:
        """Everything but the state (and, for a crash, the role) canonical."""
        parts = [
            f"rp[{x}] = 0",
            f"sn[{x}] = 0",
            f"ax[{x}] = 0",
            f"sc[{x}] = 0",
            f"to[{x}] = 0",
            f"pf[{x}] = 0",
            f"cl[{x}] = 0",
        ]
        if not keep_role:
            parts.append(f"rl[{x}] = 0")
        if self.ext:
            parts += [f"ph[{x}] = 0", f"lat[{x}] = 0"]
            parts += [f"{v}[{self.k(x, i)}] = 0" for i in range(self.R) for v in ("kph", "kb")]
        for i in range(self.R):
            k = self.k(x, i)
            parts += [
                f"kn[{k}] = NONE",
                f"hd[{k}] = 0",
                f"bd[{k}] = 0",
                f"ko[{k}] = 0",
                f"pv[{k}] = 0",
            ]
        self.w(indent + "; ".join(parts))

    def left(self, x: int, q: str, indent: str) -> None:
        self.reset_fields(x, keep_role=True, indent=indent)
        self.w(f"{indent}st[{x}] = {q}; fl[{x}] = fl[{x}] | 4")

    def decide(self, x: int) -> None:
        w, R = self.w, self.R
        ind = "         "
        w(f"{ind}if")
        w(f"{ind}:: (st[{x}] == IDLE) ->")
        w(f"{ind}   sn[{x}] = 0; rp[{x}] = 0;")
        if x == 0:
            w(f"{ind}   d[{x}] = 2")
        else:
            # request.timeout runs from the instance's first request (docs/protocol.md)
            w(
                f"{ind}   if :: (pf[{x}] && ax[{x}] + sc[{x}] > TREQ) -> pf[{x}] = 0; ax[{x}] = 0; sc[{x}] = 0;"
            )
            for j in range(R):
                w(f"{ind}         pv[{self.k(x, j)}] = 0;")
            w(f"{ind}         skip")
            w(f"{ind}      :: else -> skip fi;")
            w(f"{ind}   if :: (pf[{x}] == 0) -> ax[{x}] = 0; sc[{x}] = 0 :: else -> skip fi;")
            cands = []
            for r in range(1, R):
                before = [f"pv[{self.k(x, t)}] != 0" for t in range(1, r)]
                cands.append(
                    f":: ({' && '.join([*before, f'pv[{self.k(x, r)}] == 0'])}) -> dc[{x}] = {r}"
                )
            w(
                f"{ind}   if :: (pf[{x}] && cl[{x}] >= TGAP) -> if "
                + " ".join(cands)
                + " :: else -> skip fi :: else -> skip fi;"
            )
            w(f"{ind}   if :: (dc[{x}] != 0) -> d[{x}] = 3 :: else -> skip fi")
        w(f"{ind}:: (st[{x}] < S && rq[{x}]) ->")
        w(f"{ind}   if :: (ax[{x}] >= TEXP) ->")
        self.left(x, "QN", f"{ind}         ")
        w(
            f"{ind}      :: else -> if :: (sn[{x}] >= TREP) -> sn[{x}] = 0; o[{x}] = {self.msg_of(x, 'REQ')} + {self.since_unit} * ax[{x}]; ot[{x}] = to[{x}] :: else -> skip fi"
        )
        w(f"{ind}   fi")
        w(f"{ind}:: (st[{x}] < S && !rq[{x}]) ->")
        self.committed(x, ind + "   ")
        w(f"{ind}:: else -> skip")
        w(f"{ind}fi")

    def committed(self, x: int, ind: str) -> None:
        w, R = self.w, self.R
        allend = self.all_partners(x, "ISEND(kn[{k}])")
        allsame = self.all_partners(x, f"kn[{{k}}] == st[{x}]")
        q = f"(st[{x}] == DONE -> QD : QF)"
        w(f"{ind}if")
        w(f"{ind}:: (ISEND(st[{x}]) && {allend} && (TB == NOTB || {allsame})) ->")
        self.left(x, q, ind + "   ")
        w(f"{ind}:: (ISEND(st[{x}]) && {allend} && TB != NOTB && !{allsame} && st[{x}] != TB) ->")
        w(f"{ind}   st[{x}] = TB; sn[{x}] = 0; rp[{x}] = 0; o[{x}] = {self.msg_of(x, 'TB')}")
        w(f"{ind}:: else ->")
        stale = " | ".join(
            f"((rl[{x}] != {i + 1} && hd[{self.k(x, i)}] > TTO) -> {1 << i} : 0)" for i in range(R)
        )
        w(f"{ind}   stale = {stale};")
        w(f"{ind}   if")
        w(f"{ind}   :: (stale != 0 && ISEND(st[{x}])) ->")
        self.left(x, q, ind + "      ")
        # an acceptor that never saw the commitment form lapses silently (protocol.md 3.2)
        lapse = f"(st[{x}] == ACC && rl[{x}] != 1 && kn[{self.k(x, 0)}] == REQ)" if x else "0"
        if x:
            w(f"{ind}   :: (stale != 0 && {lapse}) ->")
            w(f"{ind}      stl[{x}] = stale;")
            self.left(x, "QN", ind + "      ")
            w(f"{ind}      fl[{x}] = fl[{x}] | 2")
        w(f"{ind}   :: (stale != 0 && !ISEND(st[{x}]) && !{lapse}) ->")
        w(f"{ind}      o[{x}] = {self.msg_of(x, 'FAILED')}; stl[{x}] = stale;")
        self.left(x, "QF", ind + "      ")
        w(f"{ind}      fl[{x}] = fl[{x}] | 2")
        w(f"{ind}   :: else ->")
        w(f"{ind}      best = NONE; bany = 0;")
        for s in range(R - 1):
            ks = self.k(x, s)
            if self.ext:
                phases.follow_scan(self, x, ks, ind + "      ")
                continue
            w(f"{ind}      if :: (ko[{ks}] != 0) ->")
            for i in range(R):
                w(
                    f"{ind}         if :: (ko[{ks}] == {i + 1}) -> i0 = kn[{self.k(x, i)}] :: else -> skip fi;"
                )
            w(
                f"{ind}         if :: AHEAD(i0, st[{x}]) -> if :: (best == NONE || RANK(i0) > RANK(best)) -> best = i0 :: else -> skip fi"
            )
            w(f"{ind}            :: (!AHEAD(i0, st[{x}]) && BEHIND(i0, st[{x}])) -> bany = 1")
            w(f"{ind}            :: else -> skip fi")
            w(f"{ind}         :: else -> skip fi;")
        ext = phases.followed(x) if self.ext else ""
        w(
            f"{ind}      if :: (best != NONE) -> pvv[{x}] = {self.run_class_expr(x)}; st[{x}] = best; rp[{x}] = 0; sd[{x}] = 1{ext}"
        )
        w(
            f"{ind}         :: (best == NONE && bany && rp[{x}] < RMAX) -> rp[{x}] = rp[{x}] + 1; sd[{x}] = 1"
        )
        w(f"{ind}         :: else -> skip fi;")
        w(
            f"{ind}      if :: ISEND(st[{x}]) -> if :: (sd[{x}] || sn[{x}] >= TREP) -> sn[{x}] = 0; o[{x}] = {self.msg_of(x, f'st[{x}]')} :: else -> skip fi"
        )
        ext = "; " + phases.decision_inputs(self, x) if self.ext else ""
        w(f"{ind}         :: else -> d[{x}] = 1{ext} fi")
        w(f"{ind}   fi")
        w(f"{ind}fi")

    # ------------------------------------------------------------------ world

    def world(self, x: int) -> None:
        m, w = self.m, self.w
        w("    if")
        if x == 0:
            for rx in m.reactions(("idle", 0)):
                if rx.kind == R_REQUEST:
                    rule = next(s for s in m._req_rules if s.id == rx.rules[0])
                    for to in range(1, self.R) if rule.to is not None else (-1,):
                        w(f"    :: (d[0] == 2) -> w[0] = {2 if to < 0 else 100 + to}")
                else:
                    w(f"    :: (d[0] == 2) -> w[0] = {reaction_code(rx)}")
        else:
            for cand in range(1, self.R):
                rxs = m.reactions(("idle", cand))
                if [rx.kind for rx in rxs] != [R_NONE]:
                    for rx in rxs:
                        w(
                            f"    :: (d[{x}] == 3 && dc[{x}] == {cand}) -> w[{x}] = {reaction_code(rx)}"
                        )
        for key in self.switch_keys():
            rxs = m.reactions(key)
            # the else branch below is "no reaction, no latch": a lone 'none' that keeps
            # a latch (mine set, the barrier's partner part not yet) must be written
            if [rx.kind for rx in rxs] == [R_NONE] and not (self.ext and rxs[0].latch):
                continue
            role, st, proj, prev = key[:4]
            cond = [
                f"d[{x}] == 1",
                f"st[{x}] == {st}",
                f"rl[{x}] == {role + 1}",
                f"pvv[{x}] == {self.run_class(role, prev)}",
            ]
            cond += [f"kn[{self.k(x, i)}] == {k}" for i, k in enumerate(proj) if i in m._tested[st]]
            cond += phases.xkey_cond(x, key[4:]) if self.ext else []
            for rx in rxs:
                wl = f"; wl[{x}] = {rx.latch}" if self.ext else ""
                w(f"    :: ({' && '.join(cond)}) -> w[{x}] = {reaction_code(rx)}{wl}")
        w(f"    :: else -> w[{x}] = 0")
        w("    fi;")

    def switch_keys(self) -> Iterator[tuple]:
        """Every switch decision key a robot can meet: (role, state, known projected on
        the roles the state's rules test, state followed from or -1), with phases or
        barriers extended by :func:`~relbeh_dsl.export.promela_phases.xkeys` (a follow
        may then come from any state: the partner may be a phase ahead).

        The state followed from matters to a decision only through the primitive that
        runs in the tick of the follow (:meth:`.team.TeamModel.situation`), so one state
        of each :meth:`run_class` stands for all: the reaction table grows with the
        states times the primitives, not with the states squared."""
        m = self.m
        for role in range(self.R):
            for st in range(self.S):
                if st in m.END:
                    continue
                tested = sorted(m._tested[st] - {role})
                prevs: dict[int, int] = {}
                for p in (-1, *(p for p in range(self.S) if self.came_from(st, p))):
                    prevs.setdefault(self.run_class(role, p), p)
                for vals in itertools.product(range(self.S + 1), repeat=len(tested)):
                    kn = [m.NONE] * self.R
                    for i, v in zip(tested, vals, strict=True):
                        kn[i] = v
                    for prev in prevs.values():
                        if not self.ext:
                            yield m._key(role, st, tuple(kn), prev)
                            continue
                        for xkey in phases.xkeys(self, st):
                            yield m._key(role, st, tuple(kn), prev, xkey)

    def run_class(self, role: int, prev: int) -> int:
        """The ``pvv`` value of a tick in which a robot in ``role`` followed from
        ``prev`` (0: it did not follow): 1 + the primitive the table runs there (1: none),
        numbered in :attr:`_prims` order."""
        if prev < 0:
            return 0
        m = self.m
        call = m.commitment.cell(m.roles[role], m.names[prev]) if prev in m.LOOP else None
        name = call.name if call is not None else None
        prims = self._prims
        if name not in prims:
            prims[name] = len(prims) + 1
        return prims[name]

    @property
    def _prims(self) -> dict[str | None, int]:
        got = self.__dict__.get("_prim_ids")
        if got is None:
            got = self.__dict__["_prim_ids"] = {None: 1}
            for role in range(self.R):  # number every primitive before any is written
                for st in range(self.S):
                    self.run_class(role, st)
        return got

    def run_class_expr(self, x: int) -> str:
        """Robot x's :meth:`run_class` of its current role and state, as an expression
        (one term per role and state)."""
        out = "1"
        for role in range(self.R - 1, -1, -1):
            table = {st: self.run_class(role, st) for st in range(self.S)}
            out = f"(rl[{x}] == {role + 1} -> {cond_expr(f'st[{x}]', table, 1)} : {out})"
        return out

    def came_from(self, st: int, p: int) -> bool:
        """A robot in ``p`` may follow a partner to ``st``."""
        return p not in self.m.END if self.ext else self.m.ahead(st, p)

    def post(self, x: int) -> None:
        w, R = self.w, self.R
        w(f"      /* robot {self.m.label(x)}: the world's choice */")
        w("      if")
        if x == 0:
            w("      :: (d[0] == 2 && w[0] >= 2) ->")
            w(
                "         st[0] = REQ; rl[0] = 1; bd[0] = 1; cl[0] = 0; to[0] = (w[0] >= 100 -> w[0] - 99 : 0);"
            )
            w(f"         o[0] = {self.msg_of(0, 'REQ')}; ot[0] = to[0]")
        else:
            w(f"      :: (d[{x}] == 3 && w[{x}] == 3) ->")
            w(f"         st[{x}] = ACC; rl[{x}] = dc[{x}] + 1;")
            for j in range(R):
                k = self.k(x, j)
                w(f"         bd[{k}] = ({j} == dc[{x}] -> {x + 1} : pv[{k}]); pv[{k}] = 0;")
            w(
                f"         kn[{self.k(x, 0)}] = REQ; hd[{self.k(x, 0)}] = ax[{x}]; ko[{self.k(x, 0)}] = 1;"
            )
            w(
                f"         ax[{x}] = 0; sc[{x}] = 0; pf[{x}] = 0; cl[{x}] = 0; sn[{x}] = 0; rp[{x}] = 0;"
            )
            w(f"         o[{x}] = {self.msg_of(x, 'ACC')}")
        w(f"      :: (d[{x}] == 1 && w[{x}] >= 10) ->")
        ext = phases.switched(x) if self.ext else ""
        w(
            f"         {ext}st[{x}] = w[{x}] - 10; sn[{x}] = 0; rp[{x}] = 0; o[{x}] = {self.msg_of(x, f'st[{x}]')}"
        )
        w(f"      :: (d[{x}] == 1 && w[{x}] < 10) ->")
        w(f"         if :: (w[{x}] == 1) -> fl[{x}] = fl[{x}] | 1 :: else -> skip fi;")
        if self.ext:
            w("         " + phases.latched(x))
        w(
            f"         if :: (sd[{x}] || sn[{x}] >= TREP) -> sn[{x}] = 0; o[{x}] = {self.msg_of(x, f'st[{x}]')} :: else -> skip fi"
        )
        w("      :: else -> skip")
        w("      fi;")
        if self.ext:
            phases.settle(self, x)
        behind = self.partners(x, self.behind(x, "kn[{k}]", "kph[{k}]"))
        w(
            f"      if :: (st[{x}] < S && !rq[{x}] && rp[{x}] != 0 && !{behind}) -> rp[{x}] = 0 :: else -> skip fi;"
        )
        w(f"      if :: (st[{x}] < S && !rq[{x}]) -> to[{x}] = 0 :: else -> skip fi;")

    def channels_out(self) -> None:
        w = self.w
        for c, (y, x) in enumerate(self.m.channels):
            w(
                f"      if :: (o[{y}] != 0 && (ot[{y}] == 0 || ot[{y}] == {x + 1})) -> cin[{c}] = o[{y}] :: else -> skip fi;"
            )
        for c, (_y, x) in enumerate(self.m.channels):
            w(
                f"      if :: {self.gone(x)} -> cin[{c}] = 0; clate[{c}] = 0; clost[{c}] = 0 :: else -> skip fi;"
            )

    def reset(self) -> None:
        R, C = self.R, self.C
        scratch = (*_SCRATCH, *phases.SCRATCH) if self.ext else _SCRATCH
        per_robot = (
            (*_SCRATCH_PER_ROBOT, *phases.SCRATCH_PER_ROBOT) if self.ext else _SCRATCH_PER_ROBOT
        )
        parts = [f"{v} = 0" for v in scratch]
        for c in range(C):
            parts.append(f"f[{c}] = 0")
        for s in range(2 * C):
            parts += [f"dm[{s}] = 0", f"da[{s}] = 0"]
        for x in range(R):
            parts += [f"{v}[{x}] = 0" for v in per_robot]
            for i in range(R):
                parts += [f"pkn[{self.k(x, i)}] = 0", f"pbd[{self.k(x, i)}] = 0"]
        for n in range(0, len(parts), 12):
            self.w("      " + "; ".join(parts[n : n + 12]) + (";" if n + 12 < len(parts) else ""))
