"""Variants: ``behaviour integrated_pass extends pass { ... }`` (thesis §4.3: "other
versions of commitments can be created ... by redefining one or more" of its parts).

A variant inherits every section of its base and overrides by key, so the base is
never copied:

* ``doc``, ``roles``, ``initiator``, ``tiebreak``: replaced when written;
* ``params``: per parameter;
* ``setup``: per kind — writing any ``request`` rule replaces all of the base's request
  rules, likewise ``accept``;
* ``loop``: states are added; a redeclared state replaces the base's declaration (its
  ``again`` declaration separately from its forward one);
* ``switch``: per target state — the variant's rules into a state replace all of the
  base's rules into that state;
* ``table``: per cell (role x state).

The merge is a pure function on syntax trees; inherited nodes keep the spans (and file)
of the base, so a diagnostic always points where the text really is.
"""

from __future__ import annotations

from relbeh_dsl import syntax as s


def merge(base: s.BehaviourSyn, variant: s.BehaviourSyn) -> s.BehaviourSyn:
    """The effective behaviour of ``variant`` over its (already merged) ``base``."""
    merged: s.BehaviourSyn = variant.model_copy(
        update=dict(
            doc=variant.doc if variant.doc is not None else base.doc,
            roles=variant.roles if variant.roles is not None else base.roles,
            roles_loc=variant.roles_loc if variant.roles is not None else base.roles_loc,
            sets=variant.sets if variant.roles is not None else base.sets,
            initiator=variant.initiator or base.initiator,
            tiebreak=variant.tiebreak or base.tiebreak,
            params=_merge_params(base.params, variant.params),
            setup=_merge_setup(base.setup, variant.setup),
            loop=_merge_loop(base.loop, variant.loop),
            switch=_merge_switch(base.switch, variant.switch),
            table=_merge_table(base.table, variant.table),
        )
    )
    return merged


def _merge_params(base: tuple[s.Param, ...] | None, new: tuple[s.Param, ...] | None):
    if new is None:
        return base
    if base is None:
        return new
    overridden = {p.key.dotted for p in new}
    return tuple(p for p in base if p.key.dotted not in overridden) + new


def _merge_setup(base: tuple[s.SetupRuleSyn, ...] | None, new: tuple[s.SetupRuleSyn, ...] | None):
    if new is None:
        return base
    if base is None:
        return new
    kinds = {r.kind for r in new}
    return tuple(r for r in base if r.kind not in kinds) + new


def _merge_loop(base: tuple[s.StateDecl, ...] | None, new: tuple[s.StateDecl, ...] | None):
    if new is None:
        return base
    if base is None:
        return new
    redeclared = {(n.text, d.again) for d in new for n in d.names}
    kept = []
    for d in base:
        names = tuple(n for n in d.names if (n.text, d.again) not in redeclared)
        if names:
            kept.append(d if len(names) == len(d.names) else d.model_copy(update={"names": names}))
    return tuple(kept) + new


def _merge_switch(
    base: tuple[s.SwitchRuleSyn, ...] | None, new: tuple[s.SwitchRuleSyn, ...] | None
):
    if new is None:
        return base
    if base is None:
        return new
    targets = {r.target.text for r in new}
    return tuple(r for r in base if r.target.text not in targets) + new


def _merge_table(base: s.TableSyn | None, new: s.TableSyn | None) -> s.TableSyn | None:
    if new is None:
        return base
    if base is None:
        return new
    header = list(base.header)
    for h in new.header:
        if h.text not in {x.text for x in header}:
            header.append(h)
    cells: dict[tuple[str, str], s.Cell] = {}
    roles: dict[str, s.Name] = {}
    row_locs: dict[str, object] = {}
    for table in (base, new):
        for row in table.rows:
            roles.setdefault(row.role.text, row.role)
            row_locs[row.role.text] = row.loc
            for col, cell in zip(table.header, row.cells, strict=False):
                cells[(row.role.text, col.text)] = cell
    rows = []
    for role, name in roles.items():
        row_cells = tuple(cells[(role, h.text)] for h in header if (role, h.text) in cells)
        rows.append(s.TableRow(name, row_cells, row_locs[role]))  # type: ignore[arg-type]
    # rows may now lack a cell for some column: keep the header aligned by dropping
    # nothing and letting the checker report the missing cell on the variant's table.
    return s.TableSyn(tuple(header), tuple(_align(rows, header, cells)), new.loc)


def _align(rows: list[s.TableRow], header: list[s.Name], cells: dict[tuple[str, str], s.Cell]):
    for row in rows:
        if len(row.cells) == len(header):
            yield row
        else:  # a missing cell: represent it as an explicit gap the checker reports
            yield s.TableRow(
                row.role, tuple(cells.get((row.role.text, h.text), _GAP) for h in header), row.loc
            )


#: placeholder for a cell neither the base nor the variant defines
_GAP = s.NoneCell(loc=None)  # type: ignore[arg-type]
