"""The syntax tree: what a ``.rb`` file says, with a span on every node.

Built from the Lark parse tree by :mod:`relbeh_dsl.build`; names are not resolved yet.
Every node is a :class:`~relbeh_dsl.frozen.Frozen` value, so passes can share subtrees
without copying and no pass can mutate what another one reads. ``relbeh fmt`` prints this tree back as text.
"""

from __future__ import annotations

from relbeh_dsl.diagnostics import Location
from relbeh_dsl.frozen import Frozen, set_field


class Name(Frozen):
    __slots__ = ("text", "loc")
    field_names = __slots__
    text: str
    loc: Location

    def __init__(self, text: str, loc: Location) -> None:
        set_field(self, "text", text)
        set_field(self, "loc", loc)


# ----------------------------------------------------------------------- expressions


class Qty(Frozen):
    """A number with an optional unit suffix, as written (``0.4s``, ``5``, ``1.2m/s``)."""

    __slots__ = ("text", "value", "unit", "loc")
    field_names = __slots__

    text: str
    value: float
    unit: str | None
    loc: Location

    def __init__(self, text: str, value: float, unit: str | None, loc: Location) -> None:
        set_field(self, "text", text)
        set_field(self, "value", value)
        set_field(self, "unit", unit)
        set_field(self, "loc", loc)


class Call(Frozen):
    """``a.b.c`` or ``name(arg, ...)``: a reference, possibly dotted, possibly applied."""

    __slots__ = ("parts", "args", "loc")
    field_names = __slots__

    parts: tuple[Name, ...]
    args: tuple[Expr, ...] | None
    loc: Location

    def __init__(
        self, parts: tuple[Name, ...], args: tuple[Expr, ...] | None, loc: Location
    ) -> None:
        set_field(self, "parts", parts)
        set_field(self, "args", args)
        set_field(self, "loc", loc)

    @property
    def dotted(self) -> str:
        return ".".join(p.text for p in self.parts)


Expr = Qty | Call


class Comparison(Frozen):
    __slots__ = ("left", "op", "right", "loc")
    field_names = __slots__
    left: Expr
    op: str
    right: Expr
    loc: Location

    def __init__(self, left: Expr, op: str, right: Expr, loc: Location) -> None:
        set_field(self, "left", left)
        set_field(self, "op", op)
        set_field(self, "right", right)
        set_field(self, "loc", loc)


class BoolLit(Frozen):
    __slots__ = ("value", "loc")
    field_names = __slots__
    value: bool
    loc: Location

    def __init__(self, value: bool, loc: Location) -> None:
        set_field(self, "value", value)
        set_field(self, "loc", loc)


class AndCond(Frozen):
    __slots__ = ("args", "loc")
    field_names = __slots__
    args: tuple[Cond, ...]
    loc: Location

    def __init__(self, args: tuple[Cond, ...], loc: Location) -> None:
        set_field(self, "args", args)
        set_field(self, "loc", loc)


class OrCond(Frozen):
    __slots__ = ("args", "loc")
    field_names = __slots__
    args: tuple[Cond, ...]
    loc: Location

    def __init__(self, args: tuple[Cond, ...], loc: Location) -> None:
        set_field(self, "args", args)
        set_field(self, "loc", loc)


class NotCond(Frozen):
    __slots__ = ("arg", "loc")
    field_names = __slots__
    arg: Cond
    loc: Location

    def __init__(self, arg: Cond, loc: Location) -> None:
        set_field(self, "arg", arg)
        set_field(self, "loc", loc)


class BarrierCond(Frozen):
    """``all C`` / ``all[r1, r2] C``: C has held for every (named) role (a barrier)."""

    __slots__ = ("roles", "arg", "loc", "quantifier")
    field_names = __slots__

    roles: tuple[Name, ...] | None  # None: every role
    arg: Cond
    loc: Location
    #: 'any C' (since IR 1.3): the dual, some (named) role's latch of C
    quantifier: str

    def __init__(
        self, roles: tuple[Name, ...] | None, arg: Cond, loc: Location, quantifier: str = "all"
    ) -> None:
        set_field(self, "roles", roles)
        set_field(self, "arg", arg)
        set_field(self, "loc", loc)
        set_field(self, "quantifier", quantifier)


Cond = Comparison | BoolLit | AndCond | OrCond | NotCond | BarrierCond | Call | Qty


# ----------------------------------------------------------------------- behaviours


class Param(Frozen):
    __slots__ = ("key", "value", "loc")
    field_names = __slots__
    key: Call
    value: Qty
    loc: Location

    def __init__(self, key: Call, value: Qty, loc: Location) -> None:
        set_field(self, "key", key)
        set_field(self, "value", value)
        set_field(self, "loc", loc)


class SetupRuleSyn(Frozen):
    __slots__ = ("kind", "to", "cond", "loc")
    field_names = __slots__
    kind: str  # "request" | "accept"
    to: Name | None
    cond: Cond
    loc: Location

    def __init__(self, kind: str, to: Name | None, cond: Cond, loc: Location) -> None:
        set_field(self, "kind", kind)
        set_field(self, "to", to)
        set_field(self, "cond", cond)
        set_field(self, "loc", loc)


class StateDecl(Frozen):
    __slots__ = ("names", "after", "loc", "again")
    field_names = __slots__
    names: tuple[Name, ...]  # more than one: parallel alternatives
    after: tuple[Name, ...]
    loc: Location
    again: bool  # 'X again after Y': back edges, entering X starts a new phase

    def __init__(
        self, names: tuple[Name, ...], after: tuple[Name, ...], loc: Location, again: bool = False
    ) -> None:
        set_field(self, "names", names)
        set_field(self, "after", after)
        set_field(self, "loc", loc)
        set_field(self, "again", again)


class SwitchRuleSyn(Frozen):
    __slots__ = ("target", "sources", "star", "cond", "loc", "priority")
    field_names = __slots__
    target: Name
    sources: tuple[Name, ...] | None  # None: the target's declared predecessors
    star: Location | None  # set for ``from *``
    cond: Cond
    loc: Location
    priority: Qty | None  # 'priority N': higher first (None: 0)

    def __init__(
        self,
        target: Name,
        sources: tuple[Name, ...] | None,
        star: Location | None,
        cond: Cond,
        loc: Location,
        priority: Qty | None = None,
    ) -> None:
        set_field(self, "target", target)
        set_field(self, "sources", sources)
        set_field(self, "star", star)
        set_field(self, "cond", cond)
        set_field(self, "loc", loc)
        set_field(self, "priority", priority)


class NoneCell(Frozen):
    __slots__ = ("loc",)
    field_names = __slots__
    loc: Location

    def __init__(self, loc: Location) -> None:
        set_field(self, "loc", loc)


class Binding(Frozen):
    """``inner = outer`` in a nested cell: the inner commitment's role ``inner`` is
    played by the robot of this commitment's role ``outer``."""

    __slots__ = ("inner", "outer")
    field_names = __slots__
    inner: Name
    outer: Name

    def __init__(self, inner: Name, outer: Name) -> None:
        set_field(self, "inner", inner)
        set_field(self, "outer", outer)


class NestedCell(Frozen):
    """``commit C(r = o, ...)``: the cell runs commitment ``C`` (IR 1.3)."""

    __slots__ = ("commitment", "bindings", "loc")
    field_names = __slots__
    commitment: Name
    bindings: tuple[Binding, ...]
    loc: Location

    def __init__(self, commitment: Name, bindings: tuple[Binding, ...], loc: Location) -> None:
        set_field(self, "commitment", commitment)
        set_field(self, "bindings", bindings)
        set_field(self, "loc", loc)


Cell = Call | NoneCell | NestedCell


class TableRow(Frozen):
    __slots__ = ("role", "cells", "loc")
    field_names = __slots__
    role: Name
    cells: tuple[Cell, ...]
    loc: Location

    def __init__(self, role: Name, cells: tuple[Cell, ...], loc: Location) -> None:
        set_field(self, "role", role)
        set_field(self, "cells", cells)
        set_field(self, "loc", loc)


class TableSyn(Frozen):
    __slots__ = ("header", "rows", "loc")
    field_names = __slots__
    header: tuple[Name, ...]
    rows: tuple[TableRow, ...]
    loc: Location

    def __init__(self, header: tuple[Name, ...], rows: tuple[TableRow, ...], loc: Location) -> None:
        set_field(self, "header", header)
        set_field(self, "rows", rows)
        set_field(self, "loc", loc)


class SetDecl(Frozen):
    """``receivers[1..3]`` in ``roles``: a role set of ``low`` to ``high`` robots
    (``text`` as written, for ``fmt``)."""

    __slots__ = ("name", "low", "high", "text", "loc")
    field_names = __slots__

    name: Name
    low: int
    high: int
    text: str
    loc: Location

    def __init__(self, name: Name, low: int, high: int, text: str, loc: Location) -> None:
        set_field(self, "name", name)
        set_field(self, "low", low)
        set_field(self, "high", high)
        set_field(self, "text", text)
        set_field(self, "loc", loc)


class BehaviourSyn(Frozen):
    """One ``behaviour`` block. Sections absent from the text are None (or empty),
    which is what lets a variant (``extends``) inherit them from its base."""

    __slots__ = (
        "name",
        "base",
        "loc",
        "doc",
        "roles",
        "roles_loc",
        "sets",
        "initiator",
        "tiebreak",
        "params",
        "setup",
        "loop",
        "switch",
        "table",
        "repeated",
        "sections",
    )
    field_names = __slots__

    name: Name
    base: Name | None
    loc: Location
    doc: str | None
    roles: tuple[Name, ...] | None
    roles_loc: Location | None
    #: the roles that are sets (IR 1.3), each also named in ``roles``
    sets: tuple[SetDecl, ...]
    initiator: Name | None
    tiebreak: Name | None
    params: tuple[Param, ...] | None
    setup: tuple[SetupRuleSyn, ...] | None
    loop: tuple[StateDecl, ...] | None
    switch: tuple[SwitchRuleSyn, ...] | None
    table: TableSyn | None
    #: sections written more than once, for the duplicate diagnostic: (section, loc)
    repeated: tuple[tuple[str, Location], ...]
    #: where each written section stands: (section, loc), for ``fmt``'s comment placement
    sections: tuple[tuple[str, Location], ...]

    def __init__(
        self,
        name: Name,
        base: Name | None,
        loc: Location,
        doc: str | None = None,
        roles: tuple[Name, ...] | None = None,
        roles_loc: Location | None = None,
        sets: tuple[SetDecl, ...] = (),
        initiator: Name | None = None,
        tiebreak: Name | None = None,
        params: tuple[Param, ...] | None = None,
        setup: tuple[SetupRuleSyn, ...] | None = None,
        loop: tuple[StateDecl, ...] | None = None,
        switch: tuple[SwitchRuleSyn, ...] | None = None,
        table: TableSyn | None = None,
        repeated: tuple[tuple[str, Location], ...] = (),
        sections: tuple[tuple[str, Location], ...] = (),
    ) -> None:
        set_field(self, "name", name)
        set_field(self, "base", base)
        set_field(self, "loc", loc)
        set_field(self, "doc", doc)
        set_field(self, "roles", roles)
        set_field(self, "roles_loc", roles_loc)
        set_field(self, "sets", sets)
        set_field(self, "initiator", initiator)
        set_field(self, "tiebreak", tiebreak)
        set_field(self, "params", params)
        set_field(self, "setup", setup)
        set_field(self, "loop", loop)
        set_field(self, "switch", switch)
        set_field(self, "table", table)
        set_field(self, "repeated", repeated)
        set_field(self, "sections", sections)

    def section_loc(self, name: str) -> Location | None:
        return next((loc for key, loc in self.sections if key == name), None)


# ----------------------------------------------------------------------- individual


class PolicyEntrySyn(Frozen):
    __slots__ = ("call", "cond", "loc")
    field_names = __slots__
    call: Call
    cond: Cond | None
    loc: Location

    def __init__(self, call: Call, cond: Cond | None, loc: Location) -> None:
        set_field(self, "call", call)
        set_field(self, "cond", cond)
        set_field(self, "loc", loc)


class PolicySyn(Frozen):
    __slots__ = ("player_role", "entries", "loc")
    field_names = __slots__
    player_role: Name
    entries: tuple[PolicyEntrySyn, ...]
    loc: Location

    def __init__(
        self, player_role: Name, entries: tuple[PolicyEntrySyn, ...], loc: Location
    ) -> None:
        set_field(self, "player_role", player_role)
        set_field(self, "entries", entries)
        set_field(self, "loc", loc)


class RoleChoiceSyn(Frozen):
    __slots__ = ("player_role", "cond", "loc")
    field_names = __slots__
    player_role: Name
    cond: Cond | None
    loc: Location

    def __init__(self, player_role: Name, cond: Cond | None, loc: Location) -> None:
        set_field(self, "player_role", player_role)
        set_field(self, "cond", cond)
        set_field(self, "loc", loc)


class OrganisationSyn(Frozen):
    """``organisation { defender when on_own_half  attacker }`` (§3.2)."""

    __slots__ = ("choices", "loc")
    field_names = __slots__

    choices: tuple[RoleChoiceSyn, ...]
    loc: Location

    def __init__(self, choices: tuple[RoleChoiceSyn, ...], loc: Location) -> None:
        set_field(self, "choices", choices)
        set_field(self, "loc", loc)


# ----------------------------------------------------------------------- vocabulary


class ParamDecl(Frozen):
    __slots__ = ("name", "type", "loc")
    field_names = __slots__
    name: Name
    type: Name
    loc: Location

    def __init__(self, name: Name, type: Name, loc: Location) -> None:
        set_field(self, "name", name)
        set_field(self, "type", type)
        set_field(self, "loc", loc)


class VocabMember(Frozen):
    """One vocabulary line; ``kind`` is player_roles|symbol|predicate|quantity|
    heuristic|primitive and only the fields that kind uses are set."""

    __slots__ = (
        "kind",
        "names",
        "loc",
        "params",
        "reads",
        "definition",
        "type",
        "value",
        "passive",
        "exclusive",
        "doc",
    )
    field_names = __slots__

    kind: str
    names: tuple[Name, ...]
    loc: Location
    params: tuple[ParamDecl, ...] | None
    reads: Call | None
    definition: Cond | None
    type: Name | None
    value: Call | None
    passive: bool
    #: a predicate that at most one robot of a team holds at a time
    exclusive: bool
    doc: str | None

    def __init__(
        self,
        kind: str,
        names: tuple[Name, ...],
        loc: Location,
        params: tuple[ParamDecl, ...] | None = None,
        reads: Call | None = None,
        definition: Cond | None = None,
        type: Name | None = None,
        value: Call | None = None,
        passive: bool = False,
        doc: str | None = None,
        exclusive: bool = False,
    ) -> None:
        set_field(self, "kind", kind)
        set_field(self, "names", names)
        set_field(self, "loc", loc)
        set_field(self, "params", params)
        set_field(self, "reads", reads)
        set_field(self, "definition", definition)
        set_field(self, "type", type)
        set_field(self, "value", value)
        set_field(self, "passive", passive)
        set_field(self, "exclusive", exclusive)
        set_field(self, "doc", doc)


class VocabularySyn(Frozen):
    __slots__ = ("name", "base", "members", "loc")
    field_names = __slots__
    name: Name
    base: Name | None
    members: tuple[VocabMember, ...]
    loc: Location

    def __init__(
        self, name: Name, base: Name | None, members: tuple[VocabMember, ...], loc: Location
    ) -> None:
        set_field(self, "name", name)
        set_field(self, "base", base)
        set_field(self, "members", members)
        set_field(self, "loc", loc)


# ----------------------------------------------------------------------- file


class ImportSyn(Frozen):
    __slots__ = ("path", "loc")
    field_names = __slots__
    path: str
    loc: Location

    def __init__(self, path: str, loc: Location) -> None:
        set_field(self, "path", path)
        set_field(self, "loc", loc)


class UseSyn(Frozen):
    __slots__ = ("name", "loc")
    field_names = __slots__
    name: Name
    loc: Location

    def __init__(self, name: Name, loc: Location) -> None:
        set_field(self, "name", name)
        set_field(self, "loc", loc)


class Comment(Frozen):
    __slots__ = ("text", "line", "column")
    field_names = __slots__
    text: str  # including the leading '#'
    line: int
    column: int

    def __init__(self, text: str, line: int, column: int) -> None:
        set_field(self, "text", text)
        set_field(self, "line", line)
        set_field(self, "column", column)


Item = ImportSyn | UseSyn | BehaviourSyn | VocabularySyn | PolicySyn | OrganisationSyn


class FileSyn(Frozen):
    __slots__ = ("path", "items", "comments")
    field_names = __slots__
    path: str
    items: tuple[Item, ...]
    comments: tuple[Comment, ...]

    def __init__(
        self, path: str, items: tuple[Item, ...], comments: tuple[Comment, ...] = ()
    ) -> None:
        set_field(self, "path", path)
        set_field(self, "items", items)
        set_field(self, "comments", comments)

    def of(self, kind: type) -> list:
        return [i for i in self.items if isinstance(i, kind)]
