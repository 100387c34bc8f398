"""Nested commitments (IR 1.3, docs/protocol.md "Nested commitments").

A lookup-table cell may run a commitment: ``commit pass(kicker = a, receiver = b)``.
Two passes:

* :func:`lower_cell` (per behaviour, from :mod:`relbeh_dsl.lower`) checks what one
  behaviour knows alone: the outer roles of the binding exist and are bound once, the
  row's own role is among them, and every bound role's cell in that column is the same;
* :func:`resolve` (per module, from :mod:`relbeh_dsl.compiler`) checks what needs the
  other behaviours: the inner commitment exists (did-you-mean), the binding names each
  of its roles exactly once, and nesting never cycles; it then embeds each outer's inner
  commitments (``Commitment.inner``), so the IR of an outer carries everything a robot
  needs to run it.

Both are pure: they return new values and diagnostics, and never mutate their input.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

from relbeh_dsl import ir_plain as ir
from relbeh_dsl import syntax as s
from relbeh_dsl.diagnostics import Diagnostic, Location, error
from relbeh_dsl.resolve import Scope, did_you_mean
from relbeh_dsl.rolesets import member
from relbeh_dsl.spans import location, span

__all__ = ["MAX_DEPTH", "cell_names", "lower_cell", "resolve"]

#: deepest nesting of commitments in commitments (a bound on every robot's stack)
MAX_DEPTH = 8


def cell_names(table: s.TableSyn | None) -> tuple[str, ...]:
    """The commitments the table's cells run: the names ``succeeded(C)``,
    ``failed(C)`` and ``behaviour == C`` may use in this behaviour's rules."""
    if table is None:
        return ()
    names = {
        c.commitment.text: None
        for row in table.rows
        for c in row.cells
        if isinstance(c, s.NestedCell)
    }
    return tuple(names)


def lower_cell(
    scope: Scope,
    cell: s.NestedCell,
    role: str,
    state: str,
    roles: tuple[str, ...],
    row: str | None = None,
) -> ir.TableCell | None:
    """One nested cell to IR, or None after a diagnostic (RB136, RB138). ``role`` is
    the row's role (a set's row: its first member, ``row`` the set's name); a set in
    the binding (``runners = receivers``) binds the inner set member by member."""
    seen_outer: set[str] = set()
    pairs: list[tuple[str, str]] = []
    ok = True
    for b in cell.bindings:
        outer = b.outer.text
        rs = scope.sets.get(outer)
        if rs is not None and rs.low != rs.high:
            msg = (
                f"role set '{outer}[{rs.low}..{rs.high}]' has no fixed size: it cannot be "
                "bound in a nested cell"
            )
            ok = False
            if any(d.code == "RB138" and d.message == msg for d in scope.diags):
                continue  # said once per behaviour, at its first cell
            scope.err(
                "RB138",
                msg,
                b.outer.loc,
                "note: an optional member may be absent, and the inner commitment's "
                "member it binds would then never be filled",
                f"help: give the set a fixed size (e.g. '{outer}[{rs.high}]') to bind it "
                f"member by member",
            )
            continue
        if rs is None and outer not in roles:
            scope.err(
                "RB136",
                f"'{outer}' in the binding of '{cell.commitment.text}' is not a role of this behaviour",
                b.outer.loc,
                *did_you_mean(outer, [*roles, *scope.sets]),
            )
            ok = False
        elif outer in seen_outer:
            scope.err(
                "RB136",
                f"role '{outer}' is bound twice: one robot plays one role of '{cell.commitment.text}'",
                b.outer.loc,
            )
            ok = False
        seen_outer.add(outer)
        if rs is None:
            pairs.append((b.inner.text, outer))
        else:  # a set binds a set of the inner commitment, member by member (resolve)
            for k, m in enumerate(rs.members, 1):
                seen_outer.add(m)
                pairs.append((member(b.inner.text, k), m))
    if ok and role not in seen_outer:
        role = row or role
        scope.err(
            "RB136",
            f"role '{role}' runs '{cell.commitment.text}' in '{state}' but the binding gives it no role there",
            cell.loc,
            f"help: bind one of '{cell.commitment.text}'s roles to '{role}', or write a primitive or 'none'",
        )
        ok = False
    if not ok:
        return None
    return ir.TableCell(
        role=role,
        state=state,
        primitive=ir.PrimitiveCall(name=cell.commitment.text),
        span=span(cell.loc),
        commit=ir.NestedCommit(commitment=cell.commitment.text, binding=tuple(pairs)),
    )


def check_columns(
    scope: Scope,
    cells: Mapping[tuple[str, str], ir.TableCell],
    locs: Mapping[tuple[str, str], Location],
    broken: set[str],
) -> None:
    """Every role a nested cell binds has that same cell in its column (RB136);
    ``broken``: columns with a nested cell already reported."""
    for (role, state), cell in cells.items():
        if cell.commit is None or state in broken:
            continue
        for _, outer in cell.commit.binding:
            if outer == role:
                continue
            other = cells.get((outer, state))
            if other is None or other.commit != cell.commit:
                if other is not None and other.commit is not None and role > outer:
                    continue  # two different nested cells: reported once, on the first row
                scope.err(
                    "RB136",
                    f"'{role}' binds '{outer}' to '{cell.commit.commitment}' in '{state}', "
                    f"but the cell of '{outer}' there is not the same 'commit'",
                    locs.get((role, state)),
                    "help: every role a binding names runs the same nested cell in that column",
                )


def resolve(
    commitments: list[ir.Commitment],
    syntax: Mapping[str, s.BehaviourSyn],
    lower_other: Callable[[str], ir.Commitment | None],
    other_names: tuple[str, ...],
    file: str,
) -> tuple[list[ir.Commitment], list[Diagnostic]]:
    """Check every nested cell against its inner commitment and embed the inner ones.

    ``syntax``: this file's behaviours (for the binding's locations); ``lower_other``
    lowers an imported behaviour by name (None: unknown); ``other_names`` are those
    names, for did-you-mean. Returns the commitments with ``inner`` filled and the
    diagnostics (RB134 unknown, RB135 binding arity, RB137 cycle or too deep).
    """
    diags: list[Diagnostic] = []
    own = {c.name: c for c in commitments}
    if not any(cell.commit for c in commitments for cell in c.table):
        return commitments, diags
    found: dict[str, ir.Commitment | None] = dict(own)

    def lookup(name: str) -> ir.Commitment | None:
        if name not in found:
            found[name] = lower_other(name)
        return found[name]

    bad: set[str] = set()  # outer commitments with a wrong nested cell
    for c in commitments:
        seen: set[tuple[str, tuple]] = set()
        for cell in c.table:
            nc = cell.commit
            if nc is None or (nc.commitment, nc.binding) in seen:
                continue
            seen.add((nc.commitment, nc.binding))
            syn = _syn_cell(syntax.get(c.name), cell)
            inner = lookup(nc.commitment)
            if inner is None:
                at = syn.commitment.loc if syn is not None else location(cell.span)
                diags.append(
                    error(
                        "RB134",
                        f"unknown commitment '{nc.commitment}' in a nested cell",
                        file,
                        at,
                        *did_you_mean(nc.commitment, [*own, *other_names]),
                        "help: define it in this file, or import the file that does",
                    )
                )
                bad.add(c.name)
                continue
            if _binding_problems(c, cell, inner, syn, file, diags):
                bad.add(c.name)
    diags += _cycles(commitments, lookup, syntax, file)
    if diags:
        return commitments, diags

    done: dict[str, ir.Commitment] = {}

    def embed(c: ir.Commitment) -> ir.Commitment:
        if c.name in done:
            return done[c.name]
        names = dict.fromkeys(cell.commit.commitment for cell in c.table if cell.commit)
        inner = tuple(embed(lookup(n)) for n in names)  # type: ignore[arg-type]
        out = c.model_copy(update={"inner": inner}) if inner else c
        done[c.name] = out
        return out

    return [embed(c) for c in commitments], diags


def _syn_cell(b: s.BehaviourSyn | None, cell: ir.TableCell) -> s.NestedCell | None:
    if b is None or b.table is None:
        return None
    for row in b.table.rows:
        if row.role.text != cell.role:
            continue
        for h, c in zip(b.table.header, row.cells, strict=False):
            if h.text == cell.state and isinstance(c, s.NestedCell):
                return c
    return None


def _base(role: str) -> str:
    """The set a member role belongs to (``runners[2]`` -> ``runners``), else the role."""
    return role.split("[", 1)[0]


def _set_problems(
    outer: ir.Commitment,
    nc: ir.NestedCommit,
    inner: ir.Commitment,
    where: Mapping[str, Location | None],
    at: Location | None,
    file: str,
    diags: list[Diagnostic],
) -> None:
    """RB138: an outer set binds an inner set of the same fixed size, member by member
    (docs/protocol.md, "Nested commitments"; a set of varying size is refused where the
    binding is lowered)."""
    outer_sets = {m: rs for rs in outer.role_sets for m in rs.members}
    inner_sets = {rs.name: rs for rs in inner.role_sets}
    told: set[str] = set()
    for i, o in nc.binding:
        rs = outer_sets.get(o)
        if rs is None:
            continue
        name = _base(i)
        if name in told:
            continue
        target = inner_sets.get(name)
        if target is not None and target.low == target.high == len(rs.members):
            continue
        told.add(name)
        if target is None:
            what = (
                f"'{name}' is a single role of '{nc.commitment}'"
                if name in inner.roles
                else f"'{nc.commitment}' has no role set '{name}'"
            )
        else:
            what = f"'{name}' is '{name}[{target.low}..{target.high}]' there"
        diags.append(
            error(
                "RB138",
                f"role set '{rs.name}' of {len(rs.members)} binds '{name}' of "
                f"'{nc.commitment}' member by member, but {what}",
                file,
                where.get(name, at),
                f"help: bind '{rs.name}' to a role set of '{nc.commitment}' with exactly "
                f"{len(rs.members)} members",
            )
        )


def _binding_problems(
    outer: ir.Commitment,
    cell: ir.TableCell,
    inner: ir.Commitment,
    syn: s.NestedCell | None,
    file: str,
    diags: list[Diagnostic],
) -> bool:
    """RB135: the binding names each role of ``inner`` exactly once."""
    nc = cell.commit
    assert nc is not None
    n0 = len(diags)
    where = {b.inner.text: b.inner.loc for b in syn.bindings} if syn is not None else {}
    counts: dict[str, int] = {}
    from_set = {m for rs in outer.role_sets for m in rs.members}
    inner_sets = {rs.name for rs in inner.role_sets}
    for r, o in nc.binding:
        counts[r] = counts.get(r, 0) + 1
        if o in from_set:
            continue  # a member of a bound set: _set_problems
        if r not in inner.roles:
            if r in inner_sets:
                diags.append(
                    error(
                        "RB138",
                        f"'{r}' is a role set of '{nc.commitment}': it is bound from a role "
                        "set of this behaviour, member by member",
                        file,
                        where.get(r, location(cell.span)),
                        f"help: bind it to a set of the same fixed size: '{r} = S'",
                    )
                )
                continue
            diags.append(
                error(
                    "RB135",
                    f"'{nc.commitment}' has no role '{r}'",
                    file,
                    where.get(r, location(cell.span)),
                    *did_you_mean(r, inner.roles),
                    f"note: its roles are {', '.join(inner.roles)}",
                )
            )
    n1 = len(diags)
    _set_problems(outer, nc, inner, where, location(cell.span), file, diags)
    if len(diags) > n1:
        return True
    for r, k in counts.items():
        if k > 1 and r in inner.roles:
            diags.append(
                error(
                    "RB135",
                    f"role '{r}' of '{nc.commitment}' is bound {k} times",
                    file,
                    where.get(r, location(cell.span)),
                )
            )
    # a set is named by its name (it is bound whole, from a set)
    shown = list(dict.fromkeys(_base(r) if _base(r) in inner_sets else r for r in inner.roles))
    bound = {_base(r) if _base(r) in inner_sets else r for r in counts}
    missing = [r for r in shown if r not in bound]
    if missing and len(diags) == n0:
        diags.append(
            error(
                "RB135",
                f"'{nc.commitment}' takes {len(shown)} roles; the binding leaves "
                f"{', '.join(repr(r) for r in missing)} unbound",
                file,
                syn.loc if syn is not None else location(cell.span),
                f"help: bind every role of '{nc.commitment}': "
                + ", ".join(f"{r} = ..." for r in shown),
            )
        )
    return len(diags) > n0


def _cycles(
    commitments: list[ir.Commitment],
    lookup: Callable[[str], ir.Commitment | None],
    syntax: Mapping[str, s.BehaviourSyn],
    file: str,
) -> list[Diagnostic]:
    """RB137: a commitment that runs itself (through any chain of cells), or a chain
    deeper than :data:`MAX_DEPTH`; reported once, at the cell of this file that
    starts it."""
    diags: list[Diagnostic] = []
    for c in commitments:
        path = _deep_path(c, lookup, [c.name])
        if path is None:
            continue
        first = next(cell for cell in c.table if cell.commit and cell.commit.commitment == path[1])
        syn = _syn_cell(syntax.get(c.name), first)
        cyc = path[-1] in path[:-1]
        diags.append(
            error(
                "RB137",
                f"commitment '{c.name}' runs itself: {' -> '.join(path)}"
                if cyc
                else f"commitments nested deeper than {MAX_DEPTH}: {' -> '.join(path)}",
                file,
                syn.loc if syn is not None else location(first.span),
                "note: a robot runs a stack of commitments, so nesting must end",
            )
        )
    return diags


def _deep_path(
    c: ir.Commitment, lookup: Callable[[str], ir.Commitment | None], path: list[str]
) -> list[str] | None:
    """A chain of nested cells from ``c`` that cycles or is too deep, or None."""
    for name in dict.fromkeys(cell.commit.commitment for cell in c.table if cell.commit):
        if name in path or len(path) > MAX_DEPTH:
            return [*path, name]
        inner = lookup(name)
        if inner is None:
            continue
        deeper = _deep_path(inner, lookup, [*path, name])
        if deeper is not None:
            return deeper
    return None
