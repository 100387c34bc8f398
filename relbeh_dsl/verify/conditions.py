"""Rule conditions with the world left free: which rule sets can hold in a situation.

The verifier never asks the world anything. A condition is split into *exact* atoms,
decided by the protocol state (``me == kicker``, ``receiver.state == accept``,
``behaviour == aimAndPass`` when the running primitive is the table's, constants), and
*free* atoms, decided by the world (predicates, comparisons of sensed quantities, time in
state, player role, whether a request is addressed to me, the running primitive's last
status). Free atoms may take any value on any tick, but one atom has one value per tick:
the running primitive has one status (running/success/failure), so
``succeeded(intercept)`` and ``failed`` never hold together, and ``succeeded(P)`` needs
``P`` to be the primitive running (as the runtime evaluates it). :func:`outcomes` enumerates every valuation of the free atoms and
returns the distinct sets of rules that hold: the reactions the world can choose from.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

from relbeh_dsl import ir

#: Status values of a primitive, as the free atom ``status(P)`` sees them.
_STATUS = ("running", "success", "failure")
#: Above this many valuations a situation is over-approximated rule by rule.
MAX_VALUATIONS = 1 << 14


@dataclass(frozen=True, slots=True)
class Situation:
    """What a robot knows when it evaluates rules: the exact part of the environment."""

    role: str
    partner_role: str
    state: str  # my commitment state (or "idle" before setup)
    known: str | None  # partner's last heard state
    primitive: str | None  # the commitment's primitive now running, if decided
    #: N roles: (role, last heard state or None) for every partner role; when given,
    #: ``partner_role`` / ``known`` are unused
    partners: tuple[tuple[str, str | None], ...] = ()
    #: barriers (docs/protocol.md): the commitment's barriers in latch order, my latches
    #: set before this tick, and the barriers whose partner part holds (each named
    #: partner known at my position with that latch set)
    barriers: tuple[ir.Barrier, ...] = ()
    latched: int = 0
    partners_latched: int = 0


def _key(obj: ir.PredicateCall | ir.Compare) -> str:
    return obj.model_dump_json()


def free_atoms(cond: ir.Condition, sit: Situation, out: dict[tuple, tuple]) -> None:
    """Collect the free atoms of ``cond`` (name -> domain) into ``out``."""
    match cond.kind:
        case "and" | "or":
            for a in cond.args:
                free_atoms(a, sit, out)
        case "not":
            free_atoms(cond.arg, sit, out)
        case "barrier":
            free_atoms(cond.condition, sit, out)
        case "predicate":
            out[("pred", cond.name, _key(cond))] = (False, True)
        case "compare":
            if _exact_compare(cond) is None:
                out[("cmp", _key(cond))] = (False, True)
        case "player_role_is":
            prev = out.get(("prole",), ("<other>",))
            out[("prole",)] = tuple(sorted(set(prev) | {cond.player_role}))
        case "addressed_to_me":
            out[("addressed",)] = (False, True)
        case "behaviour_is":
            if sit.primitive is None:
                _add_current(out, cond.primitive)
        case "behaviour_ended":
            out[("status",)] = _STATUS
            if sit.primitive is None and cond.primitive is not None:
                _add_current(out, cond.primitive)


def _add_current(out: dict[tuple, tuple], name: str) -> None:
    """The primitive running now, when the protocol does not decide it (setup, a "—"
    cell, the tick of a follow): one free value among the names mentioned, or another."""
    prev = out.get(("cur",), ("<other>",))
    out[("cur",)] = tuple(sorted(set(prev) | {name}))


def _exact_compare(cond: ir.Compare) -> bool | None:
    left, right = cond.left, cond.right
    if left.kind == "symbol" and right.kind == "symbol" and cond.op in ("==", "!="):
        return (left.name == right.name) is (cond.op == "==")
    if left.kind != "number" or right.kind != "number":
        return None
    a, b = left.value, right.value
    return {
        "==": a == b,
        "!=": a != b,
        "<": a < b,
        "<=": a <= b,
        ">": a > b,
        ">=": a >= b,
    }[cond.op]


def evaluate(cond: ir.Condition, sit: Situation, val: dict[tuple, object]) -> bool:
    """Truth of ``cond`` in situation ``sit`` under the free-atom valuation ``val``."""
    match cond.kind:
        case "const":
            return cond.value
        case "and":
            return all(evaluate(a, sit, val) for a in cond.args)
        case "or":
            return any(evaluate(a, sit, val) for a in cond.args)
        case "not":
            return not evaluate(cond.arg, sit, val)
        case "role_is":
            return cond.role == sit.role
        case "state_is":
            if cond.role == sit.role:
                return sit.state in cond.states
            if sit.partners:
                known = next((k for r, k in sit.partners if r == cond.role), None)
                return known is not None and known in cond.states
            if cond.role == sit.partner_role:
                return sit.known is not None and sit.known in cond.states
            return False
        case "behaviour_is":
            current = sit.primitive if sit.primitive is not None else val[("cur",)]
            return current == cond.primitive
        case "behaviour_ended":  # the running primitive's last status (runtime semantics)
            if val[("status",)] != cond.status:
                return False
            if cond.primitive is None:
                return True
            current = sit.primitive if sit.primitive is not None else val[("cur",)]
            return current == cond.primitive
        case "predicate":
            return bool(val[("pred", cond.name, _key(cond))])
        case "compare":
            exact = _exact_compare(cond)
            return exact if exact is not None else bool(val[("cmp", _key(cond))])
        case "player_role_is":
            return val[("prole",)] == cond.player_role
        case "addressed_to_me":
            return bool(val[("addressed",)])
        case "barrier":  # my latch (set now if its condition holds) and the partners'
            bit = 1 << sit.barriers.index(cond)
            if cond.quantifier == "any":  # some named partner's latch, or mine
                if sit.partners_latched & bit:
                    return True
                if cond.roles and sit.role not in cond.roles:
                    return False
                return bool(sit.latched & bit) or evaluate(cond.condition, sit, val)
            if not sit.partners_latched & bit:
                return False
            if cond.roles and sit.role not in cond.roles:
                return True
            return bool(sit.latched & bit) or evaluate(cond.condition, sit, val)
    raise ValueError(f"unknown condition kind {cond.kind!r}")


def outcomes(conds: tuple[ir.Condition, ...], sit: Situation) -> tuple[frozenset[int], ...]:
    """Every distinct set of indices of ``conds`` that can hold together in ``sit``.

    Deterministic order (by first valuation reaching it), so the verifier and the
    Promela exporter number reactions identically.
    """
    atoms: dict[tuple, tuple] = {}
    for c in conds:
        free_atoms(c, sit, atoms)
    names = sorted(atoms, key=repr)
    domains = [atoms[n] for n in names]
    total = 1
    for d in domains:
        total *= len(d)
    seen: dict[frozenset[int], None] = {}
    if total > MAX_VALUATIONS:  # sound over-approximation: each rule alone, and none
        seen[frozenset()] = None
        for i, c in enumerate(conds):
            if can_hold(c, sit):
                seen[frozenset({i})] = None
        return tuple(seen)
    for values in itertools.product(*domains):
        val = dict(zip(names, values, strict=True))
        held = frozenset(i for i, c in enumerate(conds) if evaluate(c, sit, val))
        seen.setdefault(held, None)
    return tuple(seen)


def latched_outcomes(
    conds: tuple[ir.Condition, ...], latch: tuple[tuple[int, ir.Condition], ...], sit: Situation
) -> tuple[tuple[frozenset[int], int], ...]:
    """:func:`outcomes` with the barriers' latches: every distinct (set of indices of
    ``conds`` that hold, latches set after this tick). ``latch`` lists the barriers to
    latch in this state as (bit, condition); a latch already set stays set."""
    if not latch:
        return tuple((held, sit.latched) for held in outcomes(conds, sit))
    atoms: dict[tuple, tuple] = {}
    for c in conds:
        free_atoms(c, sit, atoms)
    for _, c in latch:
        free_atoms(c, sit, atoms)
    names = sorted(atoms, key=repr)
    domains = [atoms[n] for n in names]
    total = 1
    for d in domains:
        total *= len(d)
    if total > MAX_VALUATIONS:
        raise ValueError("too many free atoms in a state with barriers for the verifier")
    seen: dict[tuple[frozenset[int], int], None] = {}
    for values in itertools.product(*domains):
        val = dict(zip(names, values, strict=True))
        bits = sit.latched
        for bit, c in latch:
            if not bits & bit and evaluate(c, sit, val):
                bits |= bit
        held = frozenset(i for i, c in enumerate(conds) if evaluate(c, sit, val))
        seen.setdefault((held, bits), None)
    return tuple(seen)


def can_hold(cond: ir.Condition, sit: Situation) -> bool:
    """Whether some valuation of the free atoms makes ``cond`` true in ``sit``."""
    return any(0 in held for held in outcomes((cond,), sit)) if _small(cond, sit) else True


def _small(cond: ir.Condition, sit: Situation) -> bool:
    atoms: dict[tuple, tuple] = {}
    free_atoms(cond, sit, atoms)
    total = 1
    for d in atoms.values():
        total *= len(d)
    return total <= MAX_VALUATIONS


def tests_partner_state(cond: ir.Condition, partner_role: str, state: str) -> bool:
    """Whether ``cond`` mentions ``partner_role.state`` with ``state`` among its values:
    the rule is a declared reaction to that observation."""
    match cond.kind:
        case "and" | "or":
            return any(tests_partner_state(a, partner_role, state) for a in cond.args)
        case "not":
            return tests_partner_state(cond.arg, partner_role, state)
        case "state_is":
            return cond.role == partner_role and state in cond.states
    return False


def roles_tested(cond: ir.Condition) -> frozenset[str]:
    """The roles whose state ``cond`` tests (``R.state == S``): the only part of what a
    robot heard from its partners that can change which rules hold."""
    match cond.kind:
        case "and" | "or":
            return frozenset().union(*(roles_tested(a) for a in cond.args))
        case "not":
            return roles_tested(cond.arg)
        case "state_is":
            return frozenset((cond.role,))
    return frozenset()


#: Preferred values first: a replay scripts as little as possible.
_PREFER = {False: 0, True: 1, "running": 0, "success": 1, "failure": 2, "<other>": -1}


def witness(conds: tuple[ir.Condition, ...], sit: Situation, want) -> dict[tuple, object] | None:
    """A valuation of the free atoms under which the set of holding conditions
    satisfies ``want`` (preferring false predicates, running primitives, no named
    current primitive), or None."""
    atoms: dict[tuple, tuple] = {}
    for c in conds:
        free_atoms(c, sit, atoms)
    names = sorted(atoms, key=repr)
    domains = [sorted(atoms[n], key=lambda v: (_PREFER.get(v, 3), repr(v))) for n in names]
    total = 1
    for d in domains:
        total *= len(d)
    if total > MAX_VALUATIONS:
        return None
    for values in itertools.product(*domains):
        val = dict(zip(names, values, strict=True))
        held = frozenset(i for i, c in enumerate(conds) if evaluate(c, sit, val))
        if want(held):
            return val
    return None


def inline_definitions(
    commitment: ir.Commitment, vocabulary: ir.Vocabulary | None
) -> ir.Commitment:
    """``commitment`` with every call of a defined predicate (``predicate p = cond``)
    replaced by its definition, recursively, so the checker evaluates it instead of
    treating ``p`` as one more free atom: ``lost_grip = not holding`` can then never
    hold together with ``holding``. Definitions have no parameters and no cycles
    (the compiler rejects both, RB122 and RB123). Pure: returns a new commitment."""
    if vocabulary is None:
        return commitment
    defs = {p.name: p.definition for p in vocabulary.predicates if p.definition is not None}
    if not defs:
        return commitment

    def sub(cond: ir.Condition) -> ir.Condition:
        if cond.kind == "predicate" and cond.name in defs and not cond.args:
            return sub(defs[cond.name])
        if cond.kind in ("and", "or"):
            return cond.model_copy(update={"args": tuple(sub(a) for a in cond.args)})
        if cond.kind == "not":
            return cond.model_copy(update={"arg": sub(cond.arg)})
        return cond

    return commitment.model_copy(
        update={
            "setup": tuple(
                s.model_copy(update={"condition": sub(s.condition)}) for s in commitment.setup
            ),
            "rules": tuple(
                r.model_copy(update={"condition": sub(r.condition)}) for r in commitment.rules
            ),
        }
    )
