"""Role sets in the verifier: every size a set may form at, as a fixed-size commitment.

A role set lowers to ordinary member roles (docs/protocol.md, "Role sets"), so a set of
fixed size (``receivers[2]``) is checked as it stands: the model is the N-robot model
of its members, which is the runtime's semantics exactly. A set ``S[a..b]`` forms with
``k`` present members for some ``a <= k <= b``, and from then on the absent members are
never partners: the instance behaves as the commitment whose set is ``S[k]``.
:func:`fixed_sizes` gives one such commitment per combination of sizes, with the absent
members removed and ``role_filled`` decided, so ``relbeh check`` proves each
(docs/verification.md, "Role sets").
"""

from __future__ import annotations

import itertools

from relbeh_dsl import ir

#: at most this many size combinations are checked (each is a full search)
MAX_SIZES = 16


def fixed_sizes(c: ir.Commitment) -> list[ir.Commitment]:
    """``c`` itself when every set has one size; else one commitment per combination of
    sizes (named ``name[S=k]``), smallest first."""
    if all(rs.low == rs.high for rs in c.role_sets):
        return [c]
    ranges = [range(rs.low, rs.high + 1) for rs in c.role_sets]
    out = []
    for combo in itertools.islice(itertools.product(*ranges), MAX_SIZES):
        out.append(at_size(c, dict(zip((rs.name for rs in c.role_sets), combo, strict=True))))
    return out


def at_size(c: ir.Commitment, sizes: dict[str, int]) -> ir.Commitment:
    """``c`` with each set ``S`` of exactly ``sizes[S]`` members (the lowest-numbered;
    members are numbered in the order they were bound, so the present ones are those)."""
    absent: set[str] = set()
    sets = []
    for rs in c.role_sets:
        k = sizes.get(rs.name, rs.high)
        absent.update(rs.members[k:])
        sets.append(rs.model_copy(update={"low": k, "high": k, "members": rs.members[:k]}))
    label = ",".join(f"{rs.name}={len(rs.members)}" for rs in sets)
    rules = tuple(r.model_copy(update={"condition": _decide(r.condition, absent)}) for r in c.rules)
    setup = tuple(r.model_copy(update={"condition": _decide(r.condition, absent)}) for r in c.setup)
    return c.model_copy(
        update={
            "name": f"{c.name}[{label}]",
            "roles": tuple(r for r in c.roles if r not in absent),
            "role_sets": tuple(sets),
            "rules": rules,
            "setup": setup,
            "table": tuple(t for t in c.table if t.role not in absent),
        }
    )


def _decide(cond: ir.Condition, absent: set[str]) -> ir.Condition:
    """``role_filled`` decided for the given absent members, and folded away."""
    if isinstance(cond, ir.RoleFilled):
        return ir.BoolConst(value=cond.role not in absent)
    if isinstance(cond, ir.Not):
        arg = _decide(cond.arg, absent)
        return (
            ir.BoolConst(value=not arg.value) if isinstance(arg, ir.BoolConst) else ir.Not(arg=arg)
        )
    if isinstance(cond, ir.And | ir.Or):
        unit = isinstance(cond, ir.And)  # the neutral value: True for and, False for or
        args = []
        for a in cond.args:
            d = _decide(a, absent)
            if isinstance(d, ir.BoolConst):
                if d.value != unit:
                    return ir.BoolConst(value=not unit)
                continue
            args.append(d)
        if not args:
            return ir.BoolConst(value=unit)
        if len(args) == 1:
            return args[0]
        return ir.And(args=tuple(args)) if unit else ir.Or(args=tuple(args))
    if isinstance(cond, ir.Barrier):
        roles = tuple(r for r in cond.roles if r not in absent)
        inner = _decide(cond.condition, absent)
        return cond.model_copy(update={"roles": roles, "condition": inner})
    return cond
