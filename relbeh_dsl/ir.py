"""The intermediate representation (IR) of relbeh: frozen pydantic models.

The IR is the one contract between the compiler and everything downstream (runtime,
verifier, exporters). It is produced by :func:`relbeh_dsl.lower.lower` from a checked
syntax tree and is immutable. Its JSON form (``relbeh compile --format json``) is
stable and versioned by :data:`IR_VERSION`; ``relbeh schema`` prints its JSON Schema.

Vocabulary of the thesis (van der Vecht 2004) maps onto the models like this:

* a *commitment* (relational behaviour, §4.1) is a :class:`Commitment`;
* its *commitment states* (§4.1.2) are :class:`CommitmentState` objects, grouped in the
  phases setup (request, accept), loop (state1..N) and end (done, failed);
* *setup conditions* are :class:`SetupRule`, *switch conditions* :class:`SwitchRule`;
* the *lookup table* (Table 4.2) is :class:`TableCell` rows, one per role x loop state;
* the *hierarchical list* of individual behaviours (Fig 5.1) is :class:`IndividualPolicy`;
* the *vocabulary* (predicates, quantities, heuristics, primitives a file may use) is
  :class:`Vocabulary`, the one catalogue shared by the checker and the runtime registry.

Units are normalised to SI: seconds, metres, radians, metres per second.

The compiler lowers into and checks the same classes without pydantic,
:mod:`relbeh_dsl.ir_plain`, which is generated from this file: after editing a model
here, run ``python -m relbeh_dsl.generate`` (a test fails until it is run).
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field

# the constants and enums are shared with the plain classes (relbeh_dsl.ir_plain)
from relbeh_dsl.ir_common import ACCEPT as ACCEPT
from relbeh_dsl.ir_common import COMM_PARAMS as COMM_PARAMS
from relbeh_dsl.ir_common import DONE as DONE
from relbeh_dsl.ir_common import END_STATES as END_STATES
from relbeh_dsl.ir_common import FAILED as FAILED
from relbeh_dsl.ir_common import IR_VERSION as IR_VERSION
from relbeh_dsl.ir_common import REQUEST as REQUEST
from relbeh_dsl.ir_common import SETUP_STATES as SETUP_STATES
from relbeh_dsl.ir_common import Dimension as Dimension
from relbeh_dsl.ir_common import Phase as Phase
from relbeh_dsl.ir_common import ValueType as ValueType


class _Frozen(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")


class Span(_Frozen):
    """Where a construct stands in its source file (1-based lines and columns)."""

    line: int
    column: int
    end_line: int
    end_column: int
    file: str | None = None  # set when it differs from the module's source (inherited rules)


# --------------------------------------------------------------------------- types


class TypeRef(_Frozen):
    type: ValueType
    dimension: Dimension = Dimension.NONE


# --------------------------------------------------------------------------- values


class Number(_Frozen):
    """A numeric literal, already converted to SI units."""

    kind: Literal["number"] = "number"
    value: float
    dimension: Dimension = Dimension.NONE


class PointLiteral(_Frozen):
    kind: Literal["point"] = "point"
    x: float
    y: float


class SymbolRef(_Frozen):
    """A vocabulary symbol, e.g. the player role ``defender`` or the point ``goal``."""

    kind: Literal["symbol"] = "symbol"
    name: str


class QuantityRef(_Frozen):
    """A blackboard value declared by the vocabulary (read at ``key``)."""

    kind: Literal["quantity"] = "quantity"
    name: str
    key: str


class HeuristicRef(_Frozen):
    """A heuristic function of the vocabulary (§7.4), computed by the runtime."""

    kind: Literal["heuristic"] = "heuristic"
    name: str


class TimeInState(_Frozen):
    """Seconds since this robot entered its current commitment state."""

    kind: Literal["time_in_state"] = "time_in_state"


class Age(_Frozen):
    """Seconds since the blackboard value of a quantity was last written (§5.1)."""

    kind: Literal["age"] = "age"
    quantity: QuantityRef


Value = Annotated[
    Number | PointLiteral | SymbolRef | QuantityRef | HeuristicRef | TimeInState | Age,
    Field(discriminator="kind"),
]


# --------------------------------------------------------------------------- conditions


class BoolConst(_Frozen):
    kind: Literal["const"] = "const"
    value: bool


class And(_Frozen):
    kind: Literal["and"] = "and"
    args: tuple[Condition, ...]


class Or(_Frozen):
    kind: Literal["or"] = "or"
    args: tuple[Condition, ...]


class Not(_Frozen):
    kind: Literal["not"] = "not"
    arg: Condition


class PredicateCall(_Frozen):
    """A vocabulary predicate; world-decided, so free in the verifier."""

    kind: Literal["predicate"] = "predicate"
    name: str
    args: tuple[Value, ...] = ()


class Compare(_Frozen):
    """``left op right`` over numbers of one dimension, or ``==``/``!=`` on symbols."""

    kind: Literal["compare"] = "compare"
    op: Literal["==", "!=", "<", "<=", ">", ">="]
    left: Value
    right: Value


class RoleIs(_Frozen):
    """``me == kicker``: this robot's commitment role (protocol-decided)."""

    kind: Literal["role_is"] = "role_is"
    role: str


class PlayerRoleIs(_Frozen):
    """``player_role == defender``: the organisational layer's role (§3.2)."""

    kind: Literal["player_role_is"] = "player_role_is"
    player_role: str


class StateIs(_Frozen):
    """``receiver.state == accept``: the last known commitment state of a role.

    ``role`` may be this robot's own role; for a partner it is the state last heard
    over the radio (§5.3), which is what the thesis' rules test.
    """

    kind: Literal["state_is"] = "state_is"
    role: str
    states: tuple[str, ...]


class BehaviourIs(_Frozen):
    """``behaviour == aimAndPass``: the primitive this robot is running now."""

    kind: Literal["behaviour_is"] = "behaviour_is"
    primitive: str


class BehaviourEnded(_Frozen):
    """``succeeded(intercept)`` / ``failed(any)``: a primitive's last Status.

    ``primitive`` None means the primitive currently selected for this robot.
    """

    kind: Literal["behaviour_ended"] = "behaviour_ended"
    status: Literal["success", "failure"]
    primitive: str | None = None


class AddressedToMe(_Frozen):
    """True when the pending request names this robot as its partner (Table 6.4)."""

    kind: Literal["addressed_to_me"] = "addressed_to_me"


class Barrier(_Frozen):
    """``all C`` / ``all[r1, r2] C`` (since IR 1.2): ``condition`` has held for every
    role in ``roles`` (empty: every role) since each entered the current position, as
    far as this robot knows (docs/protocol.md, "Barriers")."""

    kind: Literal["barrier"] = "barrier"
    roles: tuple[str, ...] = ()
    condition: Condition
    #: ``any`` (since IR 1.3): the dual, some named role has latched ``condition``
    quantifier: Literal["all", "any"] = "all"


class RoleFilled(_Frozen):
    """An optional member of a role set is present in this instance (since IR 1.3;
    docs/protocol.md, "Role sets"); quantifiers over a set use it to skip the absent."""

    kind: Literal["role_filled"] = "role_filled"
    role: str


Condition = Annotated[
    BoolConst
    | And
    | Or
    | Not
    | PredicateCall
    | Compare
    | RoleIs
    | PlayerRoleIs
    | StateIs
    | BehaviourIs
    | BehaviourEnded
    | AddressedToMe
    | Barrier
    | RoleFilled,
    Field(discriminator="kind"),
]

And.model_rebuild()
Barrier.model_rebuild()
Or.model_rebuild()
Not.model_rebuild()


# --------------------------------------------------------------------------- vocabulary


class Parameter(_Frozen):
    name: str
    type: TypeRef


class PredicateDef(_Frozen):
    """A predicate the rules may test.

    Exactly one of: ``key`` (a boolean blackboard value, written by sensing),
    ``definition`` (a condition over other vocabulary items, a macro), or neither
    (``native``: the runtime's registry must implement it, e.g. with parameters).
    """

    name: str
    params: tuple[Parameter, ...] = ()
    key: str | None = None
    definition: Condition | None = None
    #: at most one robot of a team holds it at a time (``has_ball``): the verifier's
    #: progress check never gives it to two robots at once (docs/verification.md)
    exclusive: bool = False
    doc: str = ""


class QuantityDef(_Frozen):
    """A typed blackboard value, e.g. ``ball_distance: length reads ball.distance``."""

    name: str
    type: TypeRef
    key: str
    doc: str = ""


class HeuristicDef(_Frozen):
    """A heuristic function (§7.4) provided by the runtime, e.g. ``pass_target: point``."""

    name: str
    type: TypeRef
    doc: str = ""


class PrimitiveDef(_Frozen):
    """A primitive (basic) behaviour (§7) with typed parameters."""

    name: str
    params: tuple[Parameter, ...] = ()
    passive: bool = False  # does not act on the world (standBy, none): §9.1.1 caveat check
    doc: str = ""


class SymbolDef(_Frozen):
    """A named constant: a player role, or a fixed point such as ``goal``."""

    name: str
    type: TypeRef
    group: str  # "player_role" or "point" or a user group
    point: PointLiteral | None = None


class Vocabulary(_Frozen):
    """The catalogue of names a behaviour file may use (source of truth for both
    the checker and the runtime's registry)."""

    name: str
    player_roles: tuple[str, ...] = ()
    symbols: tuple[SymbolDef, ...] = ()
    predicates: tuple[PredicateDef, ...] = ()
    quantities: tuple[QuantityDef, ...] = ()
    heuristics: tuple[HeuristicDef, ...] = ()
    primitives: tuple[PrimitiveDef, ...] = ()

    def primitive(self, name: str) -> PrimitiveDef | None:
        return next((p for p in self.primitives if p.name == name), None)

    def predicate(self, name: str) -> PredicateDef | None:
        return next((p for p in self.predicates if p.name == name), None)

    def heuristic(self, name: str) -> HeuristicDef | None:
        return next((h for h in self.heuristics if h.name == name), None)

    def quantity(self, name: str) -> QuantityDef | None:
        return next((q for q in self.quantities if q.name == name), None)


# --------------------------------------------------------------------------- commitment


class CommitmentState(_Frozen):
    """One commitment state. ``predecessors`` are the explicit DAG edges into it;
    ``alternatives`` names the parallel states it excludes (FirstHome's
    waiting1 | waiting2, §6.3). ``again`` (since IR 1.2) are the predecessors by a back
    edge (``X again after Y``): entering this state from them starts a new phase."""

    name: str
    phase: Phase
    predecessors: tuple[str, ...] = ()
    alternatives: tuple[str, ...] = ()
    span: Span | None = None
    again: tuple[str, ...] = ()


class CommParams(_Frozen):
    """Communication parameters of §5.4 (Table 5.1), defaults from Table 8.1."""

    contact_repeat: float = 0.4
    contact_timeout: float = 1.5
    repeat_max: int = 5
    request_timeout: float = 1.2
    setup_min_time_diff: float = 0.4


class PrimitiveCall(_Frozen):
    name: str
    args: tuple[Value, ...] = ()


class SetupRule(_Frozen):
    """``request when C`` (initiator) or ``accept when C`` (any other role).

    ``to`` names a ``robot`` heuristic choosing the partner the request is
    addressed to (Table 6.4); None broadcasts the request to every team mate.
    """

    id: str
    kind: Literal["request", "accept"]
    condition: Condition
    to: str | None = None
    span: Span | None = None


class SwitchRule(_Frozen):
    """Switch to ``target`` from any of ``sources`` when ``condition`` holds.

    ``priority`` (since IR 1.2): among rules from one state that hold at once, only
    those of the highest priority count (docs/protocol.md, "Rule priority")."""

    id: str
    target: str
    sources: tuple[str, ...]
    condition: Condition
    span: Span | None = None
    priority: int = 0


class NestedCommit(_Frozen):
    """A cell that runs a commitment (since IR 1.3, docs/protocol.md "Nested
    commitments"): ``binding`` pairs each role of ``commitment`` with the role of the
    outer commitment whose robot plays it, in the inner commitment's role order."""

    commitment: str
    binding: tuple[tuple[str, str], ...]  # (inner role, outer role)

    def inner_role(self, outer_role: str) -> str | None:
        """The inner role the robot of ``outer_role`` plays, or None."""
        return next((i for i, o in self.binding if o == outer_role), None)


class TableCell(_Frozen):
    """The lookup table entry: the primitive ``role`` runs in loop state ``state``;
    ``primitive`` None is the thesis' "—" (no behaviour from this commitment).

    ``commit`` (since IR 1.3): the cell runs that commitment instead; ``primitive`` is
    then the call ``C()`` so that ``behaviour == C`` and ``succeeded(C)`` read the inner
    commitment's outcome wherever a primitive's is read (the verifier's abstraction)."""

    role: str
    state: str
    primitive: PrimitiveCall | None
    span: Span | None = None
    commit: NestedCommit | None = None


class RoleSet(_Frozen):
    """``receivers[1..3]`` (since IR 1.3): a role of ``low`` to ``high`` robots, listed
    in :attr:`Commitment.roles` as its members ``receivers[1]`` .. ``receivers[3]``; the
    first ``low`` are required, the rest optional (docs/protocol.md, "Role sets")."""

    name: str
    low: int
    high: int
    members: tuple[str, ...]


class Commitment(_Frozen):
    """A relational behaviour (§4.3): states, setup and switch conditions, table."""

    name: str
    base: str | None = None  # the behaviour this one is a variant of
    roles: tuple[str, ...]
    initiator: str
    params: CommParams = CommParams()
    states: tuple[CommitmentState, ...]
    setup: tuple[SetupRule, ...]
    rules: tuple[SwitchRule, ...]
    table: tuple[TableCell, ...]
    tiebreak: Literal["done", "failed"] | None = None
    doc: str = ""
    span: Span | None = None
    #: the roles that are sets (IR 1.3); their members are in ``roles``
    role_sets: tuple[RoleSet, ...] = ()
    #: the commitments this one's cells run (since IR 1.3), each with its own inner
    #: ones: an outer commitment carries everything a robot needs to run it
    inner: tuple[Commitment, ...] = ()

    def nested(self) -> dict[tuple[str, str], NestedCommit]:
        """``(role, state) -> NestedCommit`` for every cell that runs a commitment."""
        return {(c.role, c.state): c.commit for c in self.table if c.commit is not None}

    def inner_commitment(self, name: str) -> Commitment | None:
        return next((c for c in self.inner if c.name == name), None)

    @property
    def loop_states(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.states if s.phase is Phase.LOOP)

    def back_edges(self) -> frozenset[tuple[str, str]]:
        """The ``(source, target)`` edges declared with ``again`` (new phase)."""
        return frozenset((p, s.name) for s in self.states for p in s.again)

    def barriers(self) -> tuple[Barrier, ...]:
        """The distinct barriers of the rules, in rule order: their latch numbers."""
        out: dict[Barrier, None] = {}
        for r in self.rules:
            _collect_barriers(r.condition, out)
        return tuple(out)

    def state(self, name: str) -> CommitmentState | None:
        return next((s for s in self.states if s.name == name), None)

    def cell(self, role: str, state: str) -> PrimitiveCall | None:
        for c in self.table:
            if c.role == role and c.state == state:
                return c.primitive
        return None


Commitment.model_rebuild()


def _collect_barriers(cond: Condition, out: dict[Barrier, None]) -> None:
    if isinstance(cond, Barrier):
        out[cond] = None
    elif isinstance(cond, And | Or):
        for a in cond.args:
            _collect_barriers(a, out)
    elif isinstance(cond, Not):
        _collect_barriers(cond.arg, out)


# --------------------------------------------------------------------------- individual


class PolicyEntry(_Frozen):
    """One line of the hierarchical list (Fig 5.1): run ``primitive`` if ``condition``."""

    primitive: PrimitiveCall
    condition: Condition = BoolConst(value=True)
    span: Span | None = None


class IndividualPolicy(_Frozen):
    """The individual layer for one player role: first entry whose condition holds."""

    player_role: str
    entries: tuple[PolicyEntry, ...]
    span: Span | None = None


class RoleChoice(_Frozen):
    """One organisational rule (§3.2): take ``player_role`` when ``condition`` holds.

    The first rule whose condition holds decides; with none, a robot keeps the player
    role its scenario gives it."""

    player_role: str
    condition: Condition = BoolConst(value=True)
    span: Span | None = None


# --------------------------------------------------------------------------- module


class Module(_Frozen):
    """Everything one ``.rb`` file defines, with the vocabulary it was checked against."""

    ir_version: str = IR_VERSION
    source: str  # the file name as given to the compiler
    vocabulary: Vocabulary
    commitments: tuple[Commitment, ...] = ()
    policies: tuple[IndividualPolicy, ...] = ()
    #: the organisational layer (since IR 1.1): how a robot chooses its player role
    organisation: tuple[RoleChoice, ...] = ()

    def commitment(self, name: str) -> Commitment | None:
        return next((c for c in self.commitments if c.name == name), None)

    def policy(self, player_role: str) -> IndividualPolicy | None:
        return next((p for p in self.policies if p.player_role == player_role), None)


def name_problem(module: Module) -> str | None:
    """What a module read from JSON names without declaring it, or None.

    The compiler's output of a file without errors never does; a hand-edited IR file
    may (a bad ``initiator``), and the runtime must refuse it rather than fail mid-run."""
    todo = list(module.commitments)
    depth = {c.name: 0 for c in todo}
    while todo:
        c = todo.pop()
        problem = _nested_problem(c, depth.get(c.name, 0))
        if problem is not None:
            return problem
        for i in c.inner:
            depth[i.name] = depth.get(c.name, 0) + 1
        todo.extend(c.inner)
        if len(set(c.roles)) < 2 or c.initiator not in c.roles:
            return f"commitment {c.name!r}: initiator {c.initiator!r} is not one of its roles"
        states = {s.name for s in c.states}
        for cell in c.table:
            if cell.role not in c.roles or cell.state not in states:
                return f"commitment {c.name!r}: table cell ({cell.role}, {cell.state}) names no role or state"
        for s in c.states:
            unknown = set(s.predecessors) - states
            if unknown:
                return f"commitment {c.name!r}: state {s.name!r} follows unknown {sorted(unknown)}"
    return None


def _nested_problem(c: Commitment, depth: int, limit: int = 8) -> str | None:
    """What a hand-edited IR's nested cells get wrong (IR 1.3), or None: nesting deeper
    than ``limit`` (relbeh_dsl.nesting.MAX_DEPTH), a commitment a cell runs that is not
    embedded, a binding that is not one role each way."""
    if depth > limit:
        return f"commitment {c.name!r}: nested deeper than {limit}"
    for cell in c.table:
        nc = cell.commit
        if nc is None:
            continue
        inner = c.inner_commitment(nc.commitment)
        where = f"commitment {c.name!r}: cell ({cell.role}, {cell.state})"
        if inner is None:
            return f"{where} runs {nc.commitment!r}, which it does not embed"
        inner_roles = [i for i, _ in nc.binding]
        outer_roles = [o for _, o in nc.binding]
        if sorted(inner_roles) != sorted(inner.roles) or len(set(outer_roles)) != len(outer_roles):
            return (
                f"{where}: the binding is not one role of each for every role of {nc.commitment!r}"
            )
        if not set(outer_roles) <= set(c.roles) or cell.role not in outer_roles:
            return f"{where}: the binding names roles {c.name!r} does not give this row"
    return None
