"""The per-role lookup table (thesis Table 4.2), lowered: which primitive, or which
inner commitment, each role runs in each loop state."""

from __future__ import annotations

from relbeh_dsl import ir_plain as ir
from relbeh_dsl import nesting
from relbeh_dsl import syntax as s
from relbeh_dsl.diagnostics import Location
from relbeh_dsl.resolve import Scope, did_you_mean
from relbeh_dsl.rolesets import table_rows
from relbeh_dsl.spans import span

#: the states no table column may name: setup and end states select no primitive
FIXED_STATES = (*ir.SETUP_STATES, *ir.END_STATES)


def lower_table(
    syn: s.BehaviourSyn, scope: Scope, roles: tuple[str, ...], loop_states: tuple[str, ...]
) -> tuple[ir.TableCell, ...]:
    """The lookup table's cells, one per role and loop state (a role set's row is every
    member's; a nested cell runs a commitment), with what is wrong reported to scope."""
    t = syn.table
    if t is None and not loop_states:  # RB167 already reported: nothing to tabulate
        return ()
    if t is None:
        scope.err(
            "RB130",
            f"behaviour '{syn.name.text}' has no lookup table",
            syn.name.loc,
            "help: add 'table { states: ... }' with a row per role",
        )
        return ()
    columns: list[str | None] = []
    taken: set[str] = set()
    loop_set = set(loop_states)
    for h in t.header:
        if h.text in taken:
            scope.err("RB120", f"state '{h.text}' has two columns", h.loc)
            columns.append(None)
        elif h.text not in loop_set:
            note = (
                "note: only loop states select primitives (Table 4.2)"
                if h.text in FIXED_STATES
                else did_you_mean(h.text, loop_states)[0]
                if did_you_mean(h.text, loop_states)
                else ""
            )
            scope.err(
                "RB131",
                f"the table has a column for '{h.text}', which is not a loop state",
                h.loc,
                note,
            )
            columns.append(None)
        else:
            columns.append(h.text)
            taken.add(h.text)
    cells: dict[tuple[str, str], ir.TableCell] = {}
    nested_at: dict[tuple[str, str], Location] = {}
    broken: set[str] = set()
    rows_seen: set[str] = set()
    for row in t.rows:
        role = row.role.text
        if role in rows_seen:
            scope.err("RB120", f"role '{role}' has two rows", row.role.loc)
            continue
        rows_seen.add(role)
        row_roles = table_rows(scope.sets, role)
        if row_roles[0] not in roles:
            scope.err(
                "RB132",
                f"the table has a row for '{role}', which is not a role",
                row.role.loc,
                *did_you_mean(role, roles),
            )
            continue
        if len(row.cells) != len(t.header):
            scope.err(
                "RB133",
                f"row '{role}' has {len(row.cells)} cells for {len(t.header)} columns",
                row.loc,
            )
        for col, cell in zip(columns, row.cells, strict=False):
            if col is None:
                continue
            if isinstance(cell, s.NoneCell):
                if cell.loc is None:  # a gap left by a variant's table merge
                    continue
                call = None
            elif isinstance(cell, s.NestedCell):
                # a set's row: the binding names the whole set, so every member's cell
                # is the first member's with its own role (reported once)
                nested = nesting.lower_cell(scope, cell, row_roles[0], col, roles, role)
                for r in row_roles:
                    cells[(r, col)] = (
                        nested.model_copy(update={"role": r})
                        if nested is not None
                        else ir.TableCell(role=r, state=col, primitive=None, span=span(cell.loc))
                    )
                    nested_at[(r, col)] = cell.loc
                if nested is None:  # reported: no cascade from its column
                    broken.add(col)
                continue
            else:
                call = scope.primitive_call(cell)
            for r in row_roles:  # a set's row is every member's
                cells[(r, col)] = ir.TableCell(
                    role=r, state=col, primitive=call, span=span(cell.loc)
                )
    if nested_at:
        nesting.check_columns(scope, cells, nested_at, broken)
    out: list[ir.TableCell] = []
    row_of = {m: rs.name for rs in scope.sets.values() for m in rs.members}
    missing: set[tuple[str, str]] = set()
    for role in roles:
        for st in loop_states:
            tc = cells.get((role, st))
            if tc is None:
                row_name = row_of.get(role, role)
                if (row_name, st) in missing:
                    continue
                missing.add((row_name, st))
                scope.err(
                    "RB130",
                    f"the table has no cell for role '{row_name}' in state '{st}'",
                    t.loc,
                    "help: write 'none' if the role runs no primitive of this commitment there",
                )
                continue
            out.append(tc)
    return tuple(out)
