"""Whole-commitment checks on the IR: the state graph, rules that can never fire, the
§9.1.1 caveat, parameter sanity.

Each check is a pure function ``Commitment -> list[Diagnostic]``; :data:`CHECKS` is the
tuple the compiler runs (sqlglot-style passes). Spans come from the IR.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterator

from relbeh_dsl import ir_plain as ir
from relbeh_dsl.diagnostics import Diagnostic, Location, error, warning
from relbeh_dsl.spans import location

TYPE_CHECKING = False  # typing is not imported at run time: it costs a cold start
if TYPE_CHECKING:
    from typing import TypeAlias

    from relbeh_dsl import ir as pydantic_ir

    #: a condition of either realisation of the IR (satisfiability serves both)
    Condition: TypeAlias = ir.Condition | pydantic_ir.Condition

Check = Callable[[ir.Commitment, str], list[Diagnostic]]

#: above this many assignments of free atoms, satisfiability is assumed, not searched
MAX_ASSIGNMENTS = 4096


# ------------------------------------------------------------------------ graph


def rule_edges(c: ir.Commitment) -> dict[str, set[str]]:
    """Successors by switch rules (plus request -> accept): how robots can move."""
    succ: dict[str, set[str]] = {st.name: set() for st in c.states}
    succ[ir.REQUEST].add(ir.ACCEPT)
    for r in c.rules:
        for src in r.sources:
            succ.setdefault(src, set()).add(r.target)
    return succ


def declared_edges(c: ir.Commitment) -> dict[str, set[str]]:
    """Successors by declared predecessors: the DAG that defines 'ahead of'."""
    succ: dict[str, set[str]] = {st.name: set() for st in c.states}
    for st in c.states:
        for p in st.predecessors:
            succ.setdefault(p, set()).add(st.name)
    return succ


def reachable(succ: dict[str, set[str]], start: str) -> set[str]:
    seen = {start}
    stack = [start]
    while stack:
        for n in succ.get(stack.pop(), ()):
            if n not in seen:
                seen.add(n)
                stack.append(n)
    return seen


def _find_cycle(succ: dict[str, set[str]]) -> list[str] | None:
    WHITE, GREY, BLACK = 0, 1, 2
    colour = dict.fromkeys(succ, WHITE)
    for root in sorted(succ):
        if colour[root] != WHITE:
            continue
        stack: list[tuple[str, Iterator[str]]] = [(root, iter(sorted(succ[root])))]
        path = [root]
        colour[root] = GREY
        while stack:
            node, it = stack[-1]
            nxt = next(it, None)
            if nxt is None:
                colour[node] = BLACK
                stack.pop()
                path.pop()
                continue
            if colour.get(nxt, WHITE) == GREY:
                return [*path[path.index(nxt) :], nxt]
            if colour.get(nxt, WHITE) == WHITE:
                colour[nxt] = GREY
                stack.append((nxt, iter(sorted(succ.get(nxt, ())))))
                path.append(nxt)
    return None


def check_graph(c: ir.Commitment, file: str) -> list[Diagnostic]:
    diags: list[Diagnostic] = []
    declared = declared_edges(c)
    cycle = _find_cycle(declared)
    if cycle:
        st = c.state(cycle[0])
        diags.append(
            error(
                "RB162",
                "the states form a cycle: " + " -> ".join(cycle),
                file,
                location(st.span if st else c.span),
                "note: forward edges form a DAG so that 'ahead' is defined",
                f"help: to repeat, declare the edge that closes the cycle with 'again': "
                f"'{cycle[-1]} again after {cycle[-2]}' (a new phase)",
            )
        )
        return diags
    moves = rule_edges(c)
    from_request = reachable(moves, ir.REQUEST)
    for st in c.states:
        if st.phase is ir.Phase.LOOP and st.name not in from_request:
            diags.append(
                error(
                    "RB160",
                    f"state '{st.name}' can never be reached from request",
                    file,
                    location(st.span),
                    f"help: add a switch rule '{st.name} when ...'",
                )
            )
    if ir.DONE not in from_request:
        diags.append(
            error(
                "RB160",
                "no switch rule leads to 'done', so the commitment can never succeed",
                file,
                location(c.span),
            )
        )
    # the states that can reach done or failed: one search backwards from the ends
    back: dict[str, set[str]] = {}
    for src, dsts in moves.items():
        for dst in dsts:
            back.setdefault(dst, set()).add(src)
    can_end = reachable(back, ir.DONE) | reachable(back, ir.FAILED)
    for st in c.states:
        if st.phase is not ir.Phase.LOOP or st.name not in from_request:
            continue
        if st.name not in can_end:
            diags.append(
                error(
                    "RB161",
                    f"from state '{st.name}' neither done nor failed can be reached",
                    file,
                    location(st.span),
                    f"help: add e.g. 'failed from {st.name} when ...'",
                )
            )
    # parallel alternatives exclude each other: neither may lead to the other
    for st in c.states:
        for alt in st.alternatives:
            if alt in reachable(declared, st.name):
                diags.append(
                    error(
                        "RB165",
                        f"parallel states '{st.name}' and '{alt}' are alternatives, "
                        f"but '{alt}' comes after '{st.name}'",
                        file,
                        location(st.span),
                    )
                )
    by_name = {st.name: st for st in c.states}
    for r in c.rules:
        target = by_name.get(r.target)
        if target is None:
            continue
        for src in r.sources:
            if src in target.alternatives:
                diags.append(
                    error(
                        "RB165",
                        f"rule switches from '{src}' to its parallel alternative '{r.target}'",
                        file,
                        location(r.span),
                    )
                )
    return diags


# ------------------------------------------------------------------------ satisfiability


def _atoms(cond: Condition, out: list, seen: set | None = None) -> None:
    seen = set(out) if seen is None else seen
    if cond.kind == "and" or cond.kind == "or":
        for a in cond.args:
            _atoms(a, out, seen)
    elif cond.kind == "not":
        _atoms(cond.arg, out, seen)
    elif cond.kind != "const" and cond not in seen:
        seen.add(cond)
        out.append(cond)


def _eval(cond: Condition, env: dict) -> bool:
    # dispatched on ``kind``, so that both realisations of the IR are checked alike
    # (the compiler's plain classes; the pydantic models, e.g. for the graph export)
    if cond.kind == "const":
        return cond.value
    if cond.kind == "and":
        return all(_eval(a, env) for a in cond.args)
    if cond.kind == "or":
        return any(_eval(a, env) for a in cond.args)
    if cond.kind == "not":
        return not _eval(cond.arg, env)
    if cond.kind == "role_is":
        return env["me"] == cond.role
    if cond.kind == "player_role_is":
        return env.get("player_role") == cond.player_role
    if cond.kind == "behaviour_is":
        return env["behaviour"] == cond.primitive
    if cond.kind == "state_is":
        return env.get(("state", cond.role)) in cond.states
    return env[cond]


def satisfiable(cond: Condition, fixed: dict) -> bool:
    """Can ``cond`` be true given the protocol-decided facts in ``fixed``?

    ``fixed`` has ``me`` (a role), optionally ``behaviour`` (set with
    ``behaviour_known``) and ``("state", role)`` for the own role. Everything else is a
    free atom; mutually exclusive atoms (one player role, one state per partner, one
    behaviour) are enumerated as choices, independent ones as booleans.
    """
    return jointly_satisfiable(((cond, fixed),))


def jointly_satisfiable(
    parts: tuple[tuple[Condition, dict], ...], forced: dict | None = None
) -> bool:
    """Can every condition of ``parts`` be true at once, each with its own
    protocol-decided facts (as :func:`satisfiable`'s ``fixed``), under one valuation of
    the world atoms they share? ``forced``: world atoms given a value (not enumerated)."""
    forced = forced or {}
    atoms: list = []
    for cond, _ in parts:
        _atoms(cond, atoms)
    fixed = parts[0][1]
    groups: dict[object, list] = {}
    free: list = []
    for a in atoms:
        if a.kind == "role_is" or a in forced:
            continue
        if a.kind == "player_role_is":
            groups.setdefault("player_role", []).append(a.player_role)
        elif a.kind == "state_is":
            if any(("state", a.role) in f for _, f in parts):
                continue
            groups.setdefault(("state", a.role), []).extend(a.states)
        elif a.kind == "behaviour_is":
            if "behaviour_known" in fixed:
                continue
            groups.setdefault("behaviour", []).append(a.primitive)
        else:
            free.append(a)
    choices = [[(k, v) for v in [*dict.fromkeys(vals), "\x00other"]] for k, vals in groups.items()]
    choices += [[(a, True), (a, False)] for a in free]
    total = 1
    for ch in choices:
        total *= len(ch)
        if total > MAX_ASSIGNMENTS:
            return True
    for combo in itertools.product(*choices):
        envs = []
        for cond, f in parts:
            env = dict(forced)
            env.update(combo)
            env.update(f)
            if "behaviour" not in env:
                env["behaviour_known"] = True
                env["behaviour"] = "\x00other"
            envs.append((cond, env))
        if all(_eval(cond, env) for cond, env in envs):
            return True
    return False


class _Index:
    """Table cells and state phases of one commitment by key (the IR's lookups scan)."""

    def __init__(self, c: ir.Commitment | pydantic_ir.Commitment) -> None:
        self.cells: dict[tuple[str, str], ir.PrimitiveCall | pydantic_ir.PrimitiveCall | None]
        self.cells = {(t.role, t.state): t.primitive for t in c.table}
        self.phases = {st.name: st.phase for st in c.states}


def firing_roles(
    c: ir.Commitment | pydantic_ir.Commitment,
    rule: ir.SwitchRule | pydantic_ir.SwitchRule,
    source: str,
    index: _Index | None = None,
) -> list[str]:
    """The roles for which ``rule`` can fire from ``source`` (of either realisation of
    the IR: the graph export calls it on the pydantic one)."""
    index = index or _Index(c)
    out = []
    for role in c.roles:
        cell = index.cells.get((role, source))
        fixed: dict = {"me": role, ("state", role): source}
        if index.phases.get(source) is ir.Phase.LOOP:
            fixed["behaviour_known"] = True
            fixed["behaviour"] = cell.name if cell is not None else "\x00none"
        if satisfiable(rule.condition, fixed):
            out.append(role)
    return out


def check_rules_can_fire(c: ir.Commitment, file: str) -> list[Diagnostic]:
    diags = []
    index = _Index(c)
    for r in c.rules:
        if not any(firing_roles(c, r, src, index) for src in r.sources):
            diags.append(
                error(
                    "RB170",
                    f"rule '{r.target}' can never fire: its condition is contradictory for "
                    "every role in every state it switches from",
                    file,
                    location(r.span),
                    "note: 'behaviour == X' is decided by the table for the role and state",
                )
            )
    for sr in c.setup:
        roles = [c.initiator] if sr.kind == "request" else [x for x in c.roles if x != c.initiator]
        if not any(satisfiable(sr.condition, {"me": role}) for role in roles):
            diags.append(
                error(
                    "RB170",
                    f"this {sr.kind} rule can never fire: its condition is contradictory",
                    file,
                    location(sr.span),
                )
            )
    return diags


def check_symmetric_request(
    c: ir.Commitment, file: str, vocabulary: ir.Vocabulary
) -> list[Diagnostic]:
    """Warn at a request rule that a robot able to accept can satisfy too (RB175).

    At run time every robot whose request rule holds requests (docs/protocol.md, step
    2). If a robot whose accept rule holds for another role could satisfy the request
    rule as well, two robots can request in the same tick and neither accepts: the
    livelock `relbeh check`'s progress property finds. A request rule that needs a
    predicate declared ``exclusive`` (one robot of a team at a time) is safe.
    """
    exclusive = {p.name for p in vocabulary.predicates if p.exclusive}
    accepts = [s for s in c.setup if s.kind == "accept"]
    diags = []
    for sr in c.setup:
        if sr.kind != "request":
            continue
        atoms: list = []
        _atoms(sr.condition, atoms)
        off = {a: False for a in atoms if a.kind == "predicate" and a.name in exclusive}
        mine = {"me": c.initiator}
        if not jointly_satisfiable(((sr.condition, mine),), off):
            continue  # needs an exclusive predicate: one robot at a time
        both = [
            role
            for role in c.roles
            if role != c.initiator
            and any(
                jointly_satisfiable(
                    (
                        (sr.condition, mine),
                        (a.condition, {"me": role, ("state", c.initiator): "request"}),
                    ),
                    off,
                )
                for a in accepts
            )
        ]
        if both:
            diags.append(
                warning(
                    "RB175",
                    f"robots of more than one role can satisfy this request rule: a robot that "
                    f"may accept as {', '.join(both)} may request too, so two robots can request "
                    "in the same tick and never commit",
                    file,
                    location(sr.span),
                    "help: test a predicate declared `exclusive` (one robot of a team at a "
                    "time, like has_ball), or exclude the requester in the accept rule",
                )
            )
    return diags


# ------------------------------------------------------------------------ §9.1.1 caveat


def _acting(index: _Index, vocabulary: ir.Vocabulary, role: str, state: str) -> bool:
    cell = index.cells.get((role, state))
    if cell is None:
        return False
    prim = vocabulary.primitive(cell.name)
    return not (prim is not None and prim.passive)


def check_caveat(c: ir.Commitment, file: str, vocabulary: ir.Vocabulary) -> list[Diagnostic]:
    """Warn where only a non-acting role can move a state on (thesis §9.1.1)."""
    diags = []
    index = _Index(c)
    leaving_from: dict[str, list[ir.SwitchRule]] = {}
    for r in c.rules:
        if r.target != ir.FAILED:
            for src in dict.fromkeys(r.sources):
                leaving_from.setdefault(src, []).append(r)
    for st in c.states:
        if st.phase is not ir.Phase.LOOP:
            continue
        leaving = leaving_from.get(st.name, [])
        if not leaving:
            continue
        movers = {role for r in leaving for role in firing_roles(c, r, st.name, index)}
        acting = {role for role in c.roles if _acting(index, vocabulary, role, st.name)}
        if movers and acting and not (movers & acting):
            who = ", ".join(sorted(movers))
            doers = ", ".join(sorted(acting))
            diags.append(
                warning(
                    "RB171",
                    f"in state '{st.name}' only {who} can switch on, but only {doers} acts there",
                    file,
                    location(st.span),
                    "note: thesis §9.1.1: a passive partner that switches by itself drags the acting "
                    "one along, whatever the acting one knows",
                )
            )
    return diags


# ------------------------------------------------------------------------ parameters


def check_params(
    c: ir.Commitment, file: str, where: dict[str, Location] | None = None
) -> list[Diagnostic]:
    """Parameter sanity. ``where`` maps a parameter name (``contact.timeout``) to where
    the text sets it; the IR keeps no span per parameter, so without it (or for a
    default value) a problem is located at the behaviour's name."""
    where = where or {}
    at_name = location(c.span)
    p = c.params
    diags = []
    if p.contact_timeout <= p.contact_repeat:
        diags.append(
            error(
                "RB180",
                f"contact.timeout ({p.contact_timeout:g}s) must exceed contact.repeat "
                f"({p.contact_repeat:g}s), or contact is lost between two keep-alives",
                file,
                where.get("contact.timeout") or where.get("contact.repeat") or at_name,
                "note: thesis §5.4, Table 5.1",
            )
        )
    for name, value in (
        ("contact.repeat", p.contact_repeat),
        ("request.timeout", p.request_timeout),
    ):
        if value <= 0:
            diags.append(
                error("RB181", f"{name} must be positive", file, where.get(name) or at_name)
            )
    return diags


def check_commitment(
    c: ir.Commitment,
    file: str,
    vocabulary: ir.Vocabulary,
    param_locations: dict[str, Location] | None = None,
) -> list[Diagnostic]:
    """Every whole-commitment check, in a fixed order (``param_locations``: see
    :func:`check_params`)."""
    diags = check_params(c, file, param_locations)
    graph = check_graph(c, file)
    diags += graph
    if not any(d.code == "RB162" for d in graph):
        diags += check_rules_can_fire(c, file)
        diags += check_caveat(c, file, vocabulary)
        diags += check_symmetric_request(c, file, vocabulary)
    return diags
