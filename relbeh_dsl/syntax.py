"""The syntax tree: what a ``.rb`` file says, with a span on every node.

Built from the Lark parse tree by :mod:`relbeh_dsl.build`; names are not resolved yet.
Every node is a frozen dataclass, so passes can share subtrees without copying and no
pass can mutate what another one reads. ``relbeh fmt`` prints this tree back as text.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from relbeh_dsl.diagnostics import Location


@dataclass(frozen=True, slots=True)
class Name:
    text: str
    loc: Location


# ----------------------------------------------------------------------- expressions


@dataclass(frozen=True, slots=True)
class Qty:
    """A number with an optional unit suffix, as written (``0.4s``, ``5``, ``1.2m/s``)."""

    text: str
    value: float
    unit: str | None
    loc: Location


@dataclass(frozen=True, slots=True)
class Call:
    """``a.b.c`` or ``name(arg, ...)``: a reference, possibly dotted, possibly applied."""

    parts: tuple[Name, ...]
    args: tuple[Expr, ...] | None
    loc: Location

    @property
    def dotted(self) -> str:
        return ".".join(p.text for p in self.parts)


Expr = Qty | Call


@dataclass(frozen=True, slots=True)
class Comparison:
    left: Expr
    op: str
    right: Expr
    loc: Location


@dataclass(frozen=True, slots=True)
class BoolLit:
    value: bool
    loc: Location


@dataclass(frozen=True, slots=True)
class AndCond:
    args: tuple[Cond, ...]
    loc: Location


@dataclass(frozen=True, slots=True)
class OrCond:
    args: tuple[Cond, ...]
    loc: Location


@dataclass(frozen=True, slots=True)
class NotCond:
    arg: Cond
    loc: Location


@dataclass(frozen=True, slots=True)
class BarrierCond:
    """``all C`` / ``all[r1, r2] C``: C has held for every (named) role (a barrier)."""

    roles: tuple[Name, ...] | None  # None: every role
    arg: Cond
    loc: Location


Cond = Comparison | BoolLit | AndCond | OrCond | NotCond | BarrierCond | Call | Qty


# ----------------------------------------------------------------------- behaviours


@dataclass(frozen=True, slots=True)
class Param:
    key: Call
    value: Qty
    loc: Location


@dataclass(frozen=True, slots=True)
class SetupRuleSyn:
    kind: str  # "request" | "accept"
    to: Name | None
    cond: Cond
    loc: Location


@dataclass(frozen=True, slots=True)
class StateDecl:
    names: tuple[Name, ...]  # more than one: parallel alternatives
    after: tuple[Name, ...]
    loc: Location
    again: bool = False  # 'X again after Y': back edges, entering X starts a new phase


@dataclass(frozen=True, slots=True)
class SwitchRuleSyn:
    target: Name
    sources: tuple[Name, ...] | None  # None: the target's declared predecessors
    star: Location | None  # set for ``from *``
    cond: Cond
    loc: Location
    priority: Qty | None = None  # 'priority N': higher first (None: 0)


@dataclass(frozen=True, slots=True)
class NoneCell:
    loc: Location


@dataclass(frozen=True, slots=True)
class Binding:
    """``inner = outer`` in a nested cell: the inner commitment's role ``inner`` is
    played by the robot of this commitment's role ``outer``."""

    inner: Name
    outer: Name


@dataclass(frozen=True, slots=True)
class NestedCell:
    """``commit C(r = o, ...)``: the cell runs commitment ``C`` (IR 1.3)."""

    commitment: Name
    bindings: tuple[Binding, ...]
    loc: Location


Cell = Call | NoneCell | NestedCell


@dataclass(frozen=True, slots=True)
class TableRow:
    role: Name
    cells: tuple[Cell, ...]
    loc: Location


@dataclass(frozen=True, slots=True)
class TableSyn:
    header: tuple[Name, ...]
    rows: tuple[TableRow, ...]
    loc: Location


@dataclass(frozen=True, slots=True)
class BehaviourSyn:
    """One ``behaviour`` block. Sections absent from the text are None (or empty),
    which is what lets a variant (``extends``) inherit them from its base."""

    name: Name
    base: Name | None
    loc: Location
    doc: str | None = None
    roles: tuple[Name, ...] | None = None
    roles_loc: Location | None = None
    initiator: Name | None = None
    tiebreak: Name | None = None
    params: tuple[Param, ...] | None = None
    setup: tuple[SetupRuleSyn, ...] | None = None
    loop: tuple[StateDecl, ...] | None = None
    switch: tuple[SwitchRuleSyn, ...] | None = None
    table: TableSyn | None = None
    #: sections written more than once, for the duplicate diagnostic: (section, loc)
    repeated: tuple[tuple[str, Location], ...] = ()
    #: where each written section stands: (section, loc), for ``fmt``'s comment placement
    sections: tuple[tuple[str, Location], ...] = ()

    def section_loc(self, name: str) -> Location | None:
        return next((loc for key, loc in self.sections if key == name), None)


# ----------------------------------------------------------------------- individual


@dataclass(frozen=True, slots=True)
class PolicyEntrySyn:
    call: Call
    cond: Cond | None
    loc: Location


@dataclass(frozen=True, slots=True)
class PolicySyn:
    player_role: Name
    entries: tuple[PolicyEntrySyn, ...]
    loc: Location


@dataclass(frozen=True, slots=True)
class RoleChoiceSyn:
    player_role: Name
    cond: Cond | None
    loc: Location


@dataclass(frozen=True, slots=True)
class OrganisationSyn:
    """``organisation { defender when on_own_half  attacker }`` (§3.2)."""

    choices: tuple[RoleChoiceSyn, ...]
    loc: Location


# ----------------------------------------------------------------------- vocabulary


@dataclass(frozen=True, slots=True)
class ParamDecl:
    name: Name
    type: Name
    loc: Location


@dataclass(frozen=True, slots=True)
class VocabMember:
    """One vocabulary line; ``kind`` is player_roles|symbol|predicate|quantity|
    heuristic|primitive and only the fields that kind uses are set."""

    kind: str
    names: tuple[Name, ...]
    loc: Location
    params: tuple[ParamDecl, ...] | None = None
    reads: Call | None = None
    definition: Cond | None = None
    type: Name | None = None
    value: Call | None = None
    passive: bool = False
    doc: str | None = None


@dataclass(frozen=True, slots=True)
class VocabularySyn:
    name: Name
    base: Name | None
    members: tuple[VocabMember, ...]
    loc: Location


# ----------------------------------------------------------------------- file


@dataclass(frozen=True, slots=True)
class ImportSyn:
    path: str
    loc: Location


@dataclass(frozen=True, slots=True)
class UseSyn:
    name: Name
    loc: Location


@dataclass(frozen=True, slots=True)
class Comment:
    text: str  # including the leading '#'
    line: int
    column: int


Item = ImportSyn | UseSyn | BehaviourSyn | VocabularySyn | PolicySyn | OrganisationSyn


@dataclass(frozen=True, slots=True)
class FileSyn:
    path: str
    items: tuple[Item, ...]
    comments: tuple[Comment, ...] = field(default=())

    def of(self, kind: type) -> list:
        return [i for i in self.items if isinstance(i, kind)]
