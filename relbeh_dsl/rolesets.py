"""Role sets (IR 1.3): ``roles kicker, receivers[1..3]`` and the quantifiers over them.

The semantics are in docs/protocol.md, "Role sets". A set ``S[a..b]`` is lowered to its
member roles ``S[1]`` .. ``S[b]`` (the first ``a`` required), so the runtime and the
verifier see ordinary N-ary roles; what is particular to sets lives here:

* :func:`set_decls` reads the bounds when the syntax tree is built;
* :func:`expand_roles` checks them (RB193-RB195) and lists the members;
* :func:`quantified`, :func:`set_subject` and :func:`barrier_roles` resolve the
  conditions that name a set (``all S.state == X``, ``any S.succeeded(P)``, ``me == S``,
  ``all[S] C``), reporting a set used without a quantifier and a quantifier over a plain
  role (RB196);
* :func:`table_rows` gives every member its set's row.
"""

from __future__ import annotations

import re
from typing import Any

from relbeh_dsl import ir_plain as ir
from relbeh_dsl import syntax as s
from relbeh_dsl.diagnostics import Diagnostic, Location, error

#: the largest role set: every member is a robot of the commitment, and the verifier's
#: state space and the sync message's roles grow with it
MAX_SET_SIZE = 8
#: member atoms a quantifier may range over: ``S.state OP X`` and these calls
LATCHED = ("succeeded", "failed")
_BOUNDS = re.compile(r"(\d+)(?:\s*\.\.\s*(\d+))?")


def member(name: str, k: int) -> str:
    """The role name of the k-th member (from 1) of set ``name``."""
    return f"{name}[{k}]"


def _count(digits: str) -> int:
    # bounded before int(): a 5,000-digit bound is hostile input, not a number
    return int(digits) if len(digits) <= 6 else 10**6


def set_decls(file: str, name_of: Any, loc_of: Any, roles_tree: Any) -> tuple[s.SetDecl, ...]:
    """The ``S[a..b]`` declarations of one ``roles`` line (``name_of``/``loc_of``: the
    builder's token helpers)."""
    out = []
    for decl in roles_tree.children:
        name_tok, size = decl.children
        if size is None:
            continue
        tok = size.children[0]
        m = _BOUNDS.fullmatch(str(tok))
        if m is None:  # the terminal's pattern is this one
            continue
        low = _count(m.group(1))
        high = _count(m.group(2)) if m.group(2) is not None else low
        out.append(s.SetDecl(name_of(name_tok), low, high, str(tok), loc_of(size)))
    return tuple(out)


def expand_roles(
    syn: s.BehaviourSyn, roles: tuple[str, ...], file: str, diags: list[Diagnostic]
) -> tuple[tuple[str, ...], tuple[ir.RoleSet, ...]]:
    """The commitment's roles with every set replaced by its members, and the sets."""
    decls = {d.name.text: d for d in syn.sets}
    if not decls:
        return roles, ()
    out: list[str] = []
    sets: list[ir.RoleSet] = []
    for r in roles:
        d = decls.get(r)
        if d is None:
            out.append(r)
            continue
        low, high = d.low, d.high
        if low < 1 or high < low:
            why = "a set needs at least one robot" if low < 1 else "the minimum exceeds the maximum"
            lo, hi = max(1, min(low, high)), max(1, low, high)
            help_ = f"help: write '{r}[{lo}]'" if lo == hi else f"help: write '{r}[{lo}..{hi}]'"
            diags.append(error("RB193", f"role set '{r}[{d.text}]': {why}", file, d.loc, help_))
            low, high = 1, max(1, min(high, MAX_SET_SIZE))
        if high > MAX_SET_SIZE:
            diags.append(
                error(
                    "RB194",
                    f"role set '{r}' may have {high} robots; the cap is {MAX_SET_SIZE}",
                    file,
                    d.loc,
                    "note: every member is a robot of the commitment and a field of its messages",
                )
            )
            high, low = MAX_SET_SIZE, min(low, MAX_SET_SIZE)
        members = tuple(member(r, k) for k in range(1, high + 1))
        sets.append(ir.RoleSet(name=r, low=low, high=high, members=members))
        out.extend(members)
    if syn.initiator is not None and syn.initiator.text in decls:
        diags.append(
            error(
                "RB195",
                f"the initiator '{syn.initiator.text}' is a role set",
                file,
                syn.initiator.loc,
                "note: one robot sends the request; make the initiator a plain role",
            )
        )
    return tuple(out), tuple(sets)


def table_rows(sets: dict[str, ir.RoleSet], role: str) -> tuple[str, ...]:
    """The roles a table row named ``role`` fills: a set's members, or the role."""
    rs = sets.get(role)
    return rs.members if rs is not None else (role,)


def barrier_roles(sets: dict[str, ir.RoleSet], name: str) -> tuple[str, ...] | None:
    """``all[S, r] C``: the members a set name in a barrier's list stands for."""
    rs = sets.get(name)
    return rs.members if rs is not None else None


def _guarded(rs: ir.RoleSet, atom: Any, quantifier: str) -> ir.Condition:
    """``all``/``any`` of ``atom(m)`` over the present members of ``rs``."""
    terms: list[ir.Condition] = []
    for k, m in enumerate(rs.members):
        a = atom(m)
        if k >= rs.low:  # optional: absent members do not count
            filled = ir.RoleFilled(role=m)
            a = (
                ir.Or(args=(ir.Not(arg=filled), a))
                if quantifier == "all"
                else ir.And(args=(filled, a))
            )
        terms.append(a)
    if len(terms) == 1:
        return terms[0]
    return ir.And(args=tuple(terms)) if quantifier == "all" else ir.Or(args=tuple(terms))


def _set_ref(scope: Any, c: s.Cond) -> tuple[s.Name, s.Call] | None:
    """The subject of ``S.state OP X`` / ``S.succeeded(P)`` when ``S`` is a role."""
    call = c.left if isinstance(c, s.Comparison) else c
    if not isinstance(call, s.Call) or len(call.parts) != 2:
        return None
    head, tail = call.parts
    if tail.text != "state" and tail.text not in LATCHED:
        return None
    if head.text not in scope.sets and head.text not in scope.roles:
        return None
    return head, call


def quantified(scope: Any, c: s.BarrierCond, negated: bool) -> ir.Condition | None:
    """``all S.state == X``, ``any S.succeeded(P)`` ...; None when ``c`` names no set
    member atom (a plain barrier, resolved by the caller)."""
    got = _set_ref(scope, c.arg)
    if got is None:
        return None
    head, call = got
    placeholder = ir.BoolConst(value=True)
    rs = scope.sets.get(head.text)
    q = c.quantifier
    if rs is None:
        scope.err(
            "RB196",
            f"'{q} {head.text}.…' quantifies over '{head.text}', which is not a role set",
            head.loc,
            f"help: test the role directly, e.g. '{call.dotted} …' without '{q}'",
        )
        return placeholder
    if c.roles is not None:
        scope.err(
            "RB196",
            f"'{q}[...]' and a set '{head.text}' together",
            c.loc,
            f"help: write '{q} {head.text}.{call.parts[1].text} ...'",
        )
        return placeholder
    if isinstance(c.arg, s.Comparison):  # the members' known states: no latch
        test = scope.condition(
            s.Comparison(
                s.Call((s.Name(rs.members[0], head.loc), call.parts[1]), None, call.loc),
                c.arg.op,
                c.arg.right,
                c.arg.loc,
            ),
            negated,
        )
        if isinstance(test, ir.BoolConst):  # the state name was wrong (reported)
            return test

        def atom(m: str) -> ir.Condition:
            return _retarget(test, m)

        return _guarded(rs, atom, q)
    # S.succeeded(P): each member's latch, the barrier over the set's members
    inner = s.Call(call.parts[1:], call.args, call.loc)
    return scope.barrier(s.BarrierCond((head,), inner, c.loc, q), negated)


def _retarget(cond: ir.Condition, role: str) -> ir.Condition:
    if isinstance(cond, ir.StateIs):
        return cond.model_copy(update={"role": role})
    if isinstance(cond, ir.Not):
        return ir.Not(arg=_retarget(cond.arg, role))
    return cond


def set_subject(scope: Any, subject: str, name: str, loc: Location) -> ir.Condition | None:
    """``me == S`` (membership), or RB196 for ``S.state`` without a quantifier; None when
    ``name`` is not a set."""
    rs = scope.sets.get(name)
    if rs is None:
        return None
    if subject == "me":
        return ir.Or(args=tuple(ir.RoleIs(role=m) for m in rs.members))
    scope.err(
        "RB196",
        f"'{name}' is a role set of up to {rs.high} robots; say which of them",
        loc,
        f"help: write 'all {name}.state == ...' or 'any {name}.state == ...'",
    )
    return ir.BoolConst(value=True)


def set_call(scope: Any, c: s.Call) -> ir.Condition | None:
    """``S.succeeded(P)`` outside a quantifier: RB196; None when it names no set."""
    if len(c.parts) != 2 or c.parts[0].text not in scope.sets:
        return None
    name = c.parts[0].text
    scope.err(
        "RB196",
        f"'{c.dotted}' names a role set; say whether all or any of its members",
        c.loc,
        f"help: write 'all {name}.{c.parts[1].text}(...)' or 'any {name}.{c.parts[1].text}(...)'",
    )
    return ir.BoolConst(value=True)
