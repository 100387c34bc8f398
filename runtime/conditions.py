"""Conditions compiled from the typed IR into closures (never ``eval``).

A condition of the IR (:data:`relbeh_dsl.ir.Condition`) becomes one Python closure
``f(ctx) -> bool`` built once, when a simulation is set up; the decision loop then calls
closures only, with no tree walking and no pydantic objects on the hot path. Every
closure reads the per-robot :class:`Ctx`: the blackboard's raw dict (only at the keys the
vocabulary declares), the robot's commitment role and state, the partner states last
heard (§5.3), the running primitive and its last status.

Semantics the closures implement (see ``docs/protocol.md`` for the relational part):

* a key predicate is true iff its blackboard value is truthy (missing: false);
* a comparison with a missing operand (blackboard key never written, heuristic that
  returned None) is false, whatever the operator;
* ``StateIs`` for my own role tests my state, for a partner role the state last heard;
* ``BehaviourEnded(status, P)`` is true iff the primitive running now is ``P`` (any, if
  None) and its last update returned ``status``.
"""

from __future__ import annotations

import operator
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from relbeh_dsl import ir


Cond = Callable[["Ctx"], bool]
Val = Callable[["Ctx"], Any]


class Ctx:
    """Everything a condition may read for one robot, refreshed by the engine each tick.

    ``data`` is the blackboard's own ``key -> (value, stamp)`` dict (read-only here).
    ``known`` maps partner role -> state last heard. ``addressed`` is only meaningful
    while an accept rule is evaluated.
    """

    __slots__ = (
        "absent",
        "addressed",
        "bb",
        "data",
        "entered_at",
        "known",
        "known_bits",
        "known_phase",
        "latched",
        "now",
        "phase",
        "player_role",
        "primitive",
        "robot",
        "role",
        "state",
        "status",
        "world",
    )

    def __init__(self, robot: str, bb: Any, world: Any) -> None:
        self.robot = robot
        self.bb = bb
        self.data = bb._data
        self.world = world
        self.now = 0.0
        self.role: str | None = None
        self.state: str | None = None
        self.known: dict[str, str] = {}
        self.primitive: str | None = None
        self.status: str = "invalid"
        self.entered_at = 0.0
        self.addressed = False
        self.player_role: str | None = None
        # repeatable phases and barriers (docs/protocol.md): my phase and latches, and
        # what the partners last said of theirs; untouched by thesis commitments
        self.phase = 0
        self.latched = 0
        self.known_phase: dict[str, int] = {}
        self.known_bits: dict[str, int] = {}
        #: role sets: the optional members absent from my current instance
        self.absent: frozenset[str] = frozenset()


class ConditionError(ValueError):
    """The IR names something the vocabulary does not define (a compiler bug)."""


_OPS: dict[str, Callable[[Any, Any], bool]] = {
    "==": operator.eq,
    "!=": operator.ne,
    "<": operator.lt,
    "<=": operator.le,
    ">": operator.gt,
    ">=": operator.ge,
}


class ConditionCompiler:
    """Builds closures for one vocabulary; caches predicate macros by name."""

    def __init__(self, vocabulary: ir.Vocabulary) -> None:
        self.vocabulary = vocabulary
        self._points = {s.name: (s.point.x, s.point.y) for s in vocabulary.symbols if s.point}
        self._macros: dict[str, Cond] = {}
        self._expanding: set[str] = set()

    # ------------------------------------------------------------------ conditions

    def condition(self, cond: ir.Condition, barriers: Barriers | None = None) -> Cond:
        """Compile one condition tree to a closure ``f(ctx) -> bool``.

        ``barriers`` maps each barrier of the commitment to its latch bit and the roles
        it waits for (built by the relational layer); a barrier needs it."""
        # a match on the kind tag (not on classes): the IR may be pydantic or plain
        match cond.kind:
            case "const":
                v = bool(cond.value)
                return (lambda c: True) if v else (lambda c: False)
            case "and":
                return self._chain([self.condition(a, barriers) for a in cond.args], conj=True)
            case "or":
                return self._chain([self.condition(a, barriers) for a in cond.args], conj=False)
            case "not":
                f = self.condition(cond.arg, barriers)
                return lambda c: not f(c)
            case "barrier":
                if barriers is None or cond not in barriers:
                    raise ConditionError("a barrier outside a commitment's switch rules")
                return _barrier(*barriers[cond])
            case "predicate":
                return self._predicate(cond)
            case "compare":
                return self._compare(cond)
            case "role_is":
                role = cond.role
                return lambda c: c.role == role
            case "player_role_is":
                pr = cond.player_role
                return lambda c: c.player_role == pr
            case "state_is":
                role, states = cond.role, frozenset(cond.states)
                return lambda c: (c.state if c.role == role else c.known.get(role)) in states
            case "behaviour_is":
                name = cond.primitive
                return lambda c: c.primitive == name
            case "behaviour_ended":
                status, prim = cond.status, cond.primitive
                if prim is None:
                    return lambda c: c.status == status
                return lambda c: c.status == status and c.primitive == prim
            case "addressed_to_me":
                return lambda c: c.addressed
            case "role_filled":
                member = cond.role
                return lambda c: member not in c.absent
        raise ConditionError(f"unknown condition kind {cond.kind!r}")

    @staticmethod
    def _chain(fs: list[Cond], conj: bool) -> Cond:
        """One closure for an and/or of n terms (flat for n <= 4: fewer calls per test)."""
        if not fs:
            return (lambda c: True) if conj else (lambda c: False)
        if len(fs) == 1:
            return fs[0]
        if len(fs) > 4:
            head = ConditionCompiler._chain(fs[:3], conj)
            return ConditionCompiler._chain([head, ConditionCompiler._chain(fs[3:], conj)], conj)
        return (_AND if conj else _OR)[len(fs)](*fs)

    def _predicate(self, cond: ir.PredicateCall) -> Cond:
        name = cond.name
        pdef = self.vocabulary.predicate(name)
        if pdef is None:
            raise ConditionError(
                f"predicate {name!r} is not in vocabulary {self.vocabulary.name!r}"
            )
        if pdef.key is not None:
            key = pdef.key

            def keyed(c: Ctx, _k: str = key) -> bool:
                e = c.data.get(_k)
                return e is not None and bool(e[0])

            return keyed
        if pdef.definition is not None:
            if cond.args:
                raise ConditionError(f"predicate macro {name!r} takes no arguments")
            if name not in self._macros:
                if name in self._expanding:
                    raise ConditionError(f"predicate macro {name!r} is recursive")
                self._expanding.add(name)
                self._macros[name] = self.condition(pdef.definition)
                self._expanding.discard(name)
            return self._macros[name]
        args = [self.value(a) for a in cond.args]

        def native(c: Ctx) -> bool:
            vals = tuple(a(c) for a in args)
            return bool(c.world.predicate(c.robot, name, vals, c.bb))

        return native

    def _compare(self, cond: ir.Compare) -> Cond:
        op = _OPS[cond.op]
        left, right = self.value(cond.left), self.value(cond.right)
        lc, rc = _const_of(cond.left, self), _const_of(cond.right, self)
        if rc is not _NOCONST:

            def cmp_const(c: Ctx, _l: Val = left, _r: Any = rc, _op=op) -> bool:
                a = _l(c)
                return a is not None and _op(a, _r)

            return cmp_const
        if lc is not _NOCONST:

            def const_cmp(c: Ctx, _l: Any = lc, _r: Val = right, _op=op) -> bool:
                b = _r(c)
                return b is not None and _op(_l, b)

            return const_cmp

        def cmp(c: Ctx) -> bool:
            a = left(c)
            if a is None:
                return False
            b = right(c)
            return b is not None and op(a, b)

        return cmp

    # ------------------------------------------------------------------ values

    def value(self, v: ir.Value) -> Val:
        """Compile one value to a closure ``f(ctx) -> value or None``."""
        match v.kind:
            case "number" | "point" | "symbol":
                const = _const_of(v, self)
                return lambda c: const
            case "quantity":
                key = v.key

                def quantity(c: Ctx, _k: str = key) -> Any:
                    e = c.data.get(_k)
                    return None if e is None else e[0]

                return quantity
            case "heuristic":
                name = v.name
                return lambda c: c.world.heuristic(c.robot, name, c.bb)
            case "time_in_state":
                return lambda c: c.now - c.entered_at
            case "age":
                key = v.quantity.key

                def age(c: Ctx, _k: str = key) -> float:
                    e = c.data.get(_k)
                    return float("inf") if e is None else c.now - e[1]

                return age
        raise ConditionError(f"unknown value kind {v.kind!r}")


_NOCONST = object()

#: barrier -> (latch bit, the roles it waits for, all | any)
Barriers = dict["ir.Barrier", tuple[int, tuple[str, ...], str]]


def _barrier(bit: int, roles: tuple[str, ...], quantifier: str = "all") -> Cond:
    """``all[roles] C``: my latch (if my role is named) and every named partner known at
    my (phase, state) with its latch set (docs/protocol.md, "Barriers"); ``any[roles]
    C``: my latch or one such partner's. Absent members of a role set do not count."""

    def barrier(c: Ctx) -> bool:
        me = c.role
        if me in roles and not c.latched & bit:
            return False
        st, ph, known = c.state, c.phase, c.known
        kp, kb, absent = c.known_phase, c.known_bits, c.absent
        for q in roles:
            if (
                q != me
                and q not in absent
                and (known.get(q) != st or kp.get(q, 0) != ph or not kb.get(q, 0) & bit)
            ):
                return False
        return True

    def some(c: Ctx) -> bool:
        me = c.role
        if me in roles and c.latched & bit:
            return True
        st, ph, known = c.state, c.phase, c.known
        kp, kb = c.known_phase, c.known_bits
        for q in roles:
            if q != me and known.get(q) == st and kp.get(q, 0) == ph and kb.get(q, 0) & bit:
                return True
        return False

    return some if quantifier == "any" else barrier


def _const_of(v: ir.Value, comp: ConditionCompiler) -> Any:
    match v.kind:
        case "number":
            return float(v.value)
        case "point":
            return (float(v.x), float(v.y))
        case "symbol":
            return comp._points.get(v.name, v.name)
    return _NOCONST


def _and2(a: Cond, b: Cond) -> Cond:
    return lambda c: a(c) and b(c)


def _and3(a: Cond, b: Cond, d: Cond) -> Cond:
    return lambda c: a(c) and b(c) and d(c)


def _and4(a: Cond, b: Cond, d: Cond, e: Cond) -> Cond:
    return lambda c: a(c) and b(c) and d(c) and e(c)


def _or2(a: Cond, b: Cond) -> Cond:
    return lambda c: a(c) or b(c)


def _or3(a: Cond, b: Cond, d: Cond) -> Cond:
    return lambda c: a(c) or b(c) or d(c)


def _or4(a: Cond, b: Cond, d: Cond, e: Cond) -> Cond:
    return lambda c: a(c) or b(c) or d(c) or e(c)


#: n -> the flat conjunction / disjunction of n closures
_AND: dict[int, Callable[..., Cond]] = {2: _and2, 3: _and3, 4: _and4}
_OR: dict[int, Callable[..., Cond]] = {2: _or2, 3: _or3, 4: _or4}
