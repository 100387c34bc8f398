"""What the Promela export's modules share: the asserted properties, the encodings of
reactions and lookup tables, and the generator's state and its expression helpers.

The joint tick is written by :mod:`relbeh_dsl.export.promela_team`, the properties by
:mod:`relbeh_dsl.export.promela_team_props` and the repeatable phases and barriers by
:mod:`relbeh_dsl.export.promela_phases`; each writes from one :class:`GenBase`, which
holds the model, the integer types and the output lines, so no module of the export
imports another but this one.
"""

from __future__ import annotations

from relbeh_dsl.verify.model import R_ACCEPT, R_CONFLICT, R_NONE, R_REQUEST, R_SWITCH, ModelError
from relbeh_dsl.verify.team import TeamModel

#: Properties encoded as assertions.
ASSERTED = ("completeness", "solitude", "agreement", "inform", "phantom", "spurious")


def reaction_code(rx) -> int:
    """A reaction as a byte: 0 none, 1 conflict, 2 request, 3 accept, 10 + target."""
    return {R_NONE: 0, R_CONFLICT: 1, R_REQUEST: 2, R_ACCEPT: 3}.get(
        rx.kind, 10 + rx.target if rx.kind == R_SWITCH else 0
    )


def cond_expr(name: str, table: dict[int, int], default: int = 0) -> str:
    """``(x == k1 -> v1 : (x == k2 -> v2 : default))`` for a small lookup table."""
    out = str(default)
    for k in sorted(table, reverse=True):
        if table[k] != default:
            out = f"({name} == {k} -> {table[k]} : {out})"
    return out


def bitset_macro(name: str, rows: list[int] | tuple[int, ...]) -> str:
    """``#define name(s, k)``: word ``k`` of the bit set ``rows[s]``, in 31-bit words
    (SPIN's int has 32 bits)."""
    nw = (len(rows) + 30) // 31
    words = {s * nw + k: r >> (31 * k) & 0x7FFFFFFF for s, r in enumerate(rows) for k in range(nw)}
    return f"#define {name}(s, k) {cond_expr(f'((s) * {nw} + (k))', words)}"


def int_type(bound: int, what: str) -> str:
    """The smallest Promela integer type holding 0..bound, or a clear refusal."""
    if bound < 255:
        return "byte"
    if bound < 32767:
        return "short"
    if bound < 2**31 - 1:
        return "int"
    raise ModelError(f"too many {what} for SPIN's 32-bit integers ({bound})")


class GenBase:
    """The generator of one model's text: the model, the encodings, the lines written.

    Encodings: role and robot fields hold index + 1 (0: none); a message is ``state + S
    * (sender role + R * roles) + SINCE * age + XU * (phase + 4 * latches)``, where
    ``roles`` (the initiator's messages only) holds the robot + 1 of each non-initiator
    role in base R + 1, ``age`` (a request only) its instance's age, and the last term
    (a commitment with phases or barriers only) the sender's phase modulo 4 and its
    barrier latches; a channel slot holds message + 1."""

    def __init__(self, m: TeamModel) -> None:
        self.m = m
        self.R, self.S = m.R, m.N
        self.C = len(m.channels)
        T = m.timers
        big = max(m.heard_cap, T.repeat, m.solitude_bound + 1, T.min_gap)
        if big > 32000:
            raise ModelError("timers too long for the Promela model's counters; raise --tick")
        self.counter = "byte" if big < 250 else "short"
        self.base = self.R + 1
        #: a request carries its instance's age: message + SINCE * age
        self.since_unit = self.S * self.R * self.base ** (self.R - 1)
        nmsg = self.since_unit * (T.expire + 1)
        #: phases and barriers: message + XU * (phase + 4 * latches)
        self.ext = m.ext
        self.ext_unit = nmsg
        if self.ext:
            nmsg *= 4 << len(m.barrier_list)
        self.msgtype = int_type(nmsg + 2, "messages")
        #: state codes (up to left(none) + 1) and world choices (10 + target) fit this
        self.small = int_type(self.S + 12, "states")
        self.lines: list[str] = []

    @property
    def NOTB(self) -> int:
        """The ``TB`` of a commitment without a tiebreak: no state code, no choice."""
        return max(255, self.S + 11)

    def w(self, s: str = "") -> None:
        self.lines.append(s)

    def k(self, x: int, i: int) -> int:
        """The index of robot x's field about role i."""
        return x * self.R + i

    def chan(self, y: int, x: int) -> int:
        return self.m.channels.index((y, x))

    def vec_expr(self) -> str:
        """The initiator's roles field of its messages, from its bindings."""
        terms = [f"bd[{self.k(0, i)}] * {self.base ** (i - 1)}" for i in range(1, self.R)]
        return "(" + " + ".join(terms) + ")" if terms else "0"

    def msg_of(self, x: int, state: str) -> str:
        """Message + 1 sent by robot x in ``state`` (an expression); with phases or
        barriers it carries x's phase and latches (none in an end state)."""
        S, R = self.S, self.R
        ext = f" + XU * (ISEND({state}) -> 0 : ph[{x}] + 4 * lat[{x}])" if self.ext else ""
        if x == 0:
            return f"(({state}) + {S} * (rl[0] - 1 + {R} * {self.vec_expr()}){ext} + 1)"
        return (
            f"(({state}) + {S} * (rl[{x}] - 1 + {R} * (rl[{x}] == 1 -> {self.vec_expr()} : 0))"
            f"{ext} + 1)"
        )

    def digit(self, vec: str, i: int) -> str:
        return f"(({vec} / {self.base ** (i - 1)}) % {self.base})"

    def partners(self, x: int, cond: str) -> str:
        """OR over the partner roles i of robot x (i + 1 != rl[x]) of ``cond`` (with {i})."""
        parts = [
            f"(rl[{x}] != {i + 1} && {cond.format(i=i, k=self.k(x, i))})" for i in range(self.R)
        ]
        return "(" + " || ".join(parts) + ")"

    def all_partners(self, x: int, cond: str) -> str:
        parts = [
            f"(rl[{x}] == {i + 1} || {cond.format(i=i, k=self.k(x, i))})" for i in range(self.R)
        ]
        return "(" + " && ".join(parts) + ")"

    def gone(self, x: int, crash: str = "crashed") -> str:
        return f"(st[{x}] > S || {crash} == {x + 1})"

    def behind(self, x: int, k: str, kp: str | None = None) -> str:
        """Robot x's partner, known in state ``k`` (phase ``kp``, by default the known
        phase of the same field), is behind x: by the DAG, or with phases by position."""
        if not self.ext:
            return f"BEHIND({k}, st[{x}])"
        if kp is None:
            kp = "kph" + k[2:]  # kn[...] -> kph[...]
        return f"POSBEHIND({k}, {kp}, st[{x}], ph[{x}])"
