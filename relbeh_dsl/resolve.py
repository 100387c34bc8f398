"""Name resolution and typing of conditions, values and primitive calls.

Turns syntax expressions into typed IR against a :class:`Scope` (the vocabulary, and
for a commitment its roles and states), reporting unknown names with a did-you-mean,
wrong arity, wrong argument types and unit errors. On an error it still returns a
placeholder node so that checking can go on and report everything in one run.
"""

from __future__ import annotations

from relbeh_dsl import ir_plain as ir
from relbeh_dsl import rolesets
from relbeh_dsl import syntax as s
from relbeh_dsl.diagnostics import Diagnostic, Location, error
from relbeh_dsl.units import EXAMPLE_UNIT, UNITS, to_si

TYPE_CHECKING = False  # typing is not imported at run time: it costs a cold start
if TYPE_CHECKING:
    from typing import Literal

    from relbeh_dsl import ir as pydantic_ir

#: names the language itself gives meaning to in conditions
BUILTIN_CONDITIONS = ("addressed_to_me", "succeeded", "failed", "true", "false")
BUILTIN_SUBJECTS = ("me", "player_role", "behaviour")
BUILTIN_VALUES = ("time_in_state", "age", "point")

POINT_T = ir.TypeRef(type=ir.ValueType.POINT)
TIME_T = ir.TypeRef(type=ir.ValueType.NUMBER, dimension=ir.Dimension.TIME)


def did_you_mean(name: str, candidates: list[str] | tuple[str, ...]) -> tuple[str, ...]:
    import difflib  # only when a name is unknown: it costs a cold start

    close = difflib.get_close_matches(name, list(candidates), n=1, cutoff=0.6)
    if not close:
        lowered = {c.lower(): c for c in candidates}
        if name.lower() in lowered:
            close = [lowered[name.lower()]]
    return (f"help: did you mean '{close[0]}'?",) if close else ()


def type_name(t: ir.TypeRef | pydantic_ir.TypeRef) -> str:
    """A value type as the language writes it (``number``, a dimension, ``bool``, ...);
    of the plain or the pydantic IR (the language server reads both)."""
    if t.type is ir.ValueType.NUMBER:
        return "number" if t.dimension is ir.Dimension.NONE else t.dimension.value
    return t.type.value


class Scope:
    """What names mean where a condition stands. ``diags`` collects what resolving
    found (shared by the scopes of one commitment); ``barriers``: a switch rule's
    condition, where ``all C`` (a barrier) is meaningful."""

    __slots__ = (
        "barriers",
        "diags",
        "file",
        "in_commitment",
        "nested",
        "roles",
        "sets",
        "states",
        "vocabulary",
    )

    def __init__(
        self,
        file: str,
        vocabulary: ir.Vocabulary,
        roles: tuple[str, ...] = (),
        states: tuple[str, ...] = (),
        in_commitment: bool = False,
        diags: list[Diagnostic] | None = None,
        barriers: bool = False,
        sets: dict[str, ir.RoleSet] | None = None,
        nested: tuple[str, ...] = (),
    ) -> None:
        self.file = file
        self.vocabulary = vocabulary
        self.roles = roles
        self.states = states
        self.in_commitment = in_commitment
        self.diags: list[Diagnostic] = [] if diags is None else diags
        self.barriers = barriers
        #: the commitment's role sets by name (IR 1.3); ``roles`` lists their members
        self.sets: dict[str, ir.RoleSet] = {} if sets is None else sets
        #: commitments the table's cells run (IR 1.3): ``succeeded(C)``, ``behaviour == C``
        self.nested = nested

    def with_barriers(self) -> Scope:
        """This scope for a switch rule's condition (the diagnostics are shared)."""
        return Scope(
            self.file,
            self.vocabulary,
            self.roles,
            self.states,
            self.in_commitment,
            self.diags,
            True,
            self.sets,
            self.nested,
        )

    def err(self, code: str, message: str, loc: Location | None, *notes: str) -> None:
        self.diags.append(error(code, message, self.file, loc, *notes))

    # ------------------------------------------------------------------ helpers
    def _symbols(self) -> dict[str, ir.SymbolDef]:
        return {sym.name: sym for sym in self.vocabulary.symbols}

    def _value_names(self) -> list[str]:
        v = self.vocabulary
        names = [q.name for q in v.quantities] + [h.name for h in v.heuristics]
        names += [sym.name for sym in v.symbols] + list(BUILTIN_VALUES)
        return names

    def _condition_names(self) -> list[str]:
        names = [p.name for p in self.vocabulary.predicates] + list(BUILTIN_CONDITIONS)
        return names

    # ------------------------------------------------------------------ values
    def number(self, q: s.Qty) -> ir.Number:
        converted = to_si(q.value, q.unit)
        if converted is None:
            self.err(
                "RB150",
                f"unknown unit '{q.unit}' in '{q.text}'",
                q.loc,
                *did_you_mean(q.unit or "", list(UNITS)),
                "note: units are " + ", ".join(UNITS),
            )
            return ir.Number(value=q.value)
        value, dim = converted
        return ir.Number(value=value, dimension=dim)

    def value(self, e: s.Expr) -> tuple[ir.Value | None, ir.TypeRef | None]:
        """Resolve an expression in value position; (None, None) after an error."""
        if isinstance(e, s.Qty):
            n = self.number(e)
            if to_si(e.value, e.unit) is None:  # unknown unit, already reported
                return None, None
            return n, ir.TypeRef(type=ir.ValueType.NUMBER, dimension=n.dimension)
        name = e.dotted
        if len(e.parts) > 1:
            self.err(
                "RB100",
                f"'{name}' is not a value",
                e.loc,
                "note: a dotted name is only valid as '<role>.state'",
            )
            return None, None
        if name == "point":
            return self._point(e)
        if name == "age":
            return self._age(e)
        if name == "time_in_state":
            if not self.in_commitment:
                self.err("RB100", "'time_in_state' is only meaningful inside a behaviour", e.loc)
            self._no_args(e)
            return ir.TimeInState(), TIME_T
        v = self.vocabulary
        q = v.quantity(name)
        if q is not None:
            self._no_args(e)
            return ir.QuantityRef(name=q.name, key=q.key), q.type
        h = v.heuristic(name)
        if h is not None:
            self._no_args(e)
            return ir.HeuristicRef(name=h.name), h.type
        sym = self._symbols().get(name)
        if sym is not None:
            self._no_args(e)
            return ir.SymbolRef(name=sym.name), sym.type
        if v.predicate(name) is not None:
            self.err("RB142", f"'{name}' is a predicate (true/false), not a value", e.loc)
            return None, None
        self.err(
            "RB100",
            f"unknown name '{name}'",
            e.parts[0].loc,
            *did_you_mean(name, self._value_names()),
        )
        return None, None

    def _no_args(self, e: s.Call) -> None:
        if e.args:
            self.err("RB140", f"'{e.dotted}' takes no arguments", e.loc)

    def _point(self, e: s.Call) -> tuple[ir.Value | None, ir.TypeRef | None]:
        args = e.args or ()
        if len(args) != 2 or not all(isinstance(a, s.Qty) for a in args):
            self.err("RB140", "point(x, y) takes two numbers (metres)", e.loc)
            return None, None
        xs = []
        for a in args:
            n = self.number(a)  # type: ignore[arg-type]
            if n.dimension not in (ir.Dimension.NONE, ir.Dimension.LENGTH):
                self.err("RB151", f"a point coordinate is a length, not {n.dimension.value}", a.loc)
            xs.append(n.value)
        return ir.PointLiteral(x=xs[0], y=xs[1]), POINT_T

    def _age(self, e: s.Call) -> tuple[ir.Value | None, ir.TypeRef | None]:
        args = e.args or ()
        if len(args) != 1 or not isinstance(args[0], s.Call):
            self.err("RB140", "age(q) takes one quantity", e.loc)
            return None, None
        ref, _ = self.value(args[0])
        if ref is None:
            return None, None
        if not isinstance(ref, ir.QuantityRef):
            self.err("RB141", "age(q) needs a blackboard quantity", args[0].loc)
            return None, None
        return ir.Age(quantity=ref), TIME_T

    def args(self, e: s.Call, params: tuple[ir.Parameter, ...], what: str) -> tuple[ir.Value, ...]:
        """Resolve and type-check call arguments against declared parameters."""
        given = e.args or ()
        if len(given) != len(params):
            sig = ", ".join(f"{p.name}: {type_name(p.type)}" for p in params)
            self.err(
                "RB140",
                f"{what} '{e.dotted}' takes {len(params)} argument{'s' if len(params) != 1 else ''}, "
                f"{len(given)} given",
                e.loc,
                f"note: signature is {e.dotted}({sig})",
            )
            return ()
        out = []
        for arg, param in zip(given, params, strict=True):
            value, typ = self.value(arg)
            if value is None or typ is None:
                continue
            if not self._assignable(typ, param.type, arg):
                continue
            out.append(value)
        return tuple(out) if len(out) == len(params) else ()

    def _assignable(self, got: ir.TypeRef, want: ir.TypeRef, arg: s.Expr) -> bool:
        if got == want:
            return True
        if got.type is ir.ValueType.NUMBER and want.type is ir.ValueType.NUMBER:
            if got.dimension is ir.Dimension.NONE and isinstance(arg, s.Qty):
                unit = EXAMPLE_UNIT[want.dimension]
                self.err(
                    "RB151",
                    f"'{arg.text}' has no unit; a {want.dimension.value} is expected",
                    arg.loc,
                    f"help: write '{arg.text}{unit}'",
                )
            else:
                self.err(
                    "RB151", f"expected a {type_name(want)}, found a {type_name(got)}", arg.loc
                )
            return False
        self.err("RB141", f"expected a {type_name(want)}, found a {type_name(got)}", arg.loc)
        return False

    # ------------------------------------------------------------------ conditions
    def condition(self, c: s.Cond, negated: bool = False) -> ir.Condition:
        if isinstance(c, s.BoolLit):
            return ir.BoolConst(value=c.value)
        if isinstance(c, s.AndCond):
            return ir.And(args=tuple(self.condition(a, negated) for a in c.args))
        if isinstance(c, s.OrCond):
            return ir.Or(args=tuple(self.condition(a, negated) for a in c.args))
        if isinstance(c, s.NotCond):
            return ir.Not(arg=self.condition(c.arg, True))
        if isinstance(c, s.BarrierCond):
            return self.barrier(c, negated)
        if isinstance(c, s.Qty):
            self.err(
                "RB142",
                f"the number '{c.text}' is not a condition",
                c.loc,
                "help: compare it, e.g. 'ball_distance < 0.5m'",
            )
            return ir.BoolConst(value=True)
        if isinstance(c, s.Comparison):
            return self.comparison(c)
        return self.predicate(c)

    def barrier(self, c: s.BarrierCond, negated: bool) -> ir.Condition:
        """``all[roles] C``: only in a switch rule, never negated or nested (RB173);
        ``any[roles] C`` its dual; over a role set, :func:`rolesets.quantified`."""
        q = rolesets.quantified(self, c, negated)
        if q is not None:
            return q
        inner = self.condition(c.arg, negated)
        placeholder = ir.BoolConst(value=True)
        if not self.barriers:
            self.err(
                "RB173",
                f"'{c.quantifier}' (a barrier) is only meaningful in a switch rule",
                c.loc,
                "note: a barrier waits for the partners of a commitment",
            )
            return placeholder
        if negated:
            self.err(
                "RB173",
                f"a barrier cannot be negated: '{c.quantifier}' waits until a latch is set",
                c.loc,
                f"help: negate inside it, e.g. '{c.quantifier} not holding'",
            )
            return placeholder
        for sub in _walk(inner):
            if isinstance(sub, ir.Barrier):
                self.err("RB173", "a barrier cannot contain another barrier", c.loc)
                return placeholder
            if isinstance(sub, ir.StateIs):
                self.err(
                    "RB173",
                    f"a barrier's condition is what each robot knows of itself; "
                    f"'{sub.role}.state' is not",
                    c.arg.loc,
                    "help: test the partner's state outside the barrier",
                )
                return placeholder
        roles: list[str] = []
        for r in c.roles or ():
            members = rolesets.barrier_roles(self.sets, r.text)
            if members is not None:
                roles.extend(m for m in members if m not in roles)
                continue
            if r.text not in self.roles:
                self.err(
                    "RB101", f"unknown role '{r.text}'", r.loc, *did_you_mean(r.text, self.roles)
                )
                return placeholder
            if r.text in roles:
                self.err("RB120", f"role '{r.text}' is named twice in the barrier", r.loc)
                return placeholder
            roles.append(r.text)
        if c.roles is not None and len(roles) == len(self.roles):
            roles = []  # every role, written out: one barrier, one latch
        return ir.Barrier(
            roles=tuple(r for r in self.roles if r in roles),
            condition=inner,
            quantifier="any" if c.quantifier == "any" else "all",
        )

    def predicate(self, c: s.Call) -> ir.Condition:
        name = c.dotted
        placeholder = ir.BoolConst(value=True)
        if len(c.parts) > 1:
            in_set = rolesets.set_call(self, c)
            if in_set is not None:
                return in_set
            self.err(
                "RB142",
                f"'{name}' is not a condition",
                c.loc,
                f"help: compare it, e.g. '{name} == accept'" if c.parts[-1].text == "state" else "",
            )
            return placeholder
        if name in ("succeeded", "failed"):
            status: Literal["success", "failure"] = "success" if name == "succeeded" else "failure"
            if not c.args:
                return ir.BehaviourEnded(status=status)
            if len(c.args) != 1 or not isinstance(c.args[0], s.Call) or c.args[0].args:
                self.err("RB140", f"{name}(P) takes one primitive name", c.loc)
                return placeholder
            prim = c.args[0].dotted
            if prim == "any":
                return ir.BehaviourEnded(status=status)
            if self.vocabulary.primitive(prim) is None and prim not in self.nested:
                self.unknown_primitive(prim, c.args[0].loc)
                return placeholder
            return ir.BehaviourEnded(status=status, primitive=prim)
        if name == "addressed_to_me":
            self._no_args(c)
            return ir.AddressedToMe()
        if name in BUILTIN_SUBJECTS or name == "time_in_state":
            self.err(
                "RB142",
                f"'{name}' is not a condition on its own",
                c.loc,
                f"help: compare it, e.g. '{name} == ...'",
            )
            return placeholder
        pred = self.vocabulary.predicate(name)
        if pred is None:
            v = self.vocabulary
            if v.quantity(name) or v.heuristic(name) or any(x.name == name for x in v.symbols):
                self.err(
                    "RB142",
                    f"'{name}' is a value, not a condition",
                    c.loc,
                    "help: compare it with something",
                )
            else:
                self.err(
                    "RB104",
                    f"unknown predicate '{name}'",
                    c.parts[0].loc,
                    *did_you_mean(name, self._condition_names()),
                )
            return placeholder
        args = self.args(c, pred.params, "predicate") if (pred.params or c.args) else ()
        return ir.PredicateCall(name=pred.name, args=args)

    def unknown_primitive(self, name: str, loc: Location) -> None:
        self.err(
            "RB103",
            f"unknown primitive '{name}'",
            loc,
            *did_you_mean(name, [p.name for p in self.vocabulary.primitives]),
        )

    def comparison(self, c: s.Comparison) -> ir.Condition:
        left, right, op = c.left, c.right, c.op
        if _subject(right) and not _subject(left):
            left, right = right, left
            op = {"<": ">", ">": "<", "<=": ">=", ">=": "<="}.get(op, op)
        subject = _subject(left)
        if subject:
            assert isinstance(left, s.Call)  # a subject is always a reference
            return self._subject_test(subject, left, op, right, c)
        lv, lt = self.value(left)
        rv, rt = self.value(right)
        if lv is None or rv is None or lt is None or rt is None:
            return ir.BoolConst(value=True)
        if lt.type is ir.ValueType.NUMBER and rt.type is ir.ValueType.NUMBER:
            if lt.dimension is not rt.dimension:
                lit = (
                    right if isinstance(right, s.Qty) else left if isinstance(left, s.Qty) else None
                )
                other = lt if lit is right else rt
                if lit is not None and to_si(lit.value, lit.unit) and lit.unit is None:
                    unit = EXAMPLE_UNIT[other.dimension]
                    self.err(
                        "RB151",
                        f"'{lit.text}' has no unit; it is compared with a {type_name(other)}",
                        lit.loc,
                        f"help: write '{lit.text}{unit}'",
                    )
                else:
                    self.err(
                        "RB151", f"cannot compare a {type_name(lt)} with a {type_name(rt)}", c.loc
                    )
                return ir.BoolConst(value=True)
        elif op not in ("==", "!="):
            self.err(
                "RB152",
                f"'{op}' needs numbers; found a {type_name(lt)} and a {type_name(rt)}",
                c.loc,
            )
            return ir.BoolConst(value=True)
        elif lt.type is not rt.type:
            self.err("RB152", f"cannot compare a {type_name(lt)} with a {type_name(rt)}", c.loc)
            return ir.BoolConst(value=True)
        return ir.Compare(op=op, left=lv, right=rv)  # type: ignore[arg-type]  # COMP_OP

    def _subject_test(
        self, subject: str, left: s.Call, op: str, right: s.Expr, c: s.Comparison
    ) -> ir.Condition:
        placeholder = ir.BoolConst(value=True)
        if op not in ("==", "!="):
            self.err("RB152", f"'{left.dotted}' can only be tested with == or !=", c.loc)
            return placeholder
        if not isinstance(right, s.Call) or len(right.parts) != 1 or right.args:
            self.err("RB152", f"'{left.dotted}' is compared with a name", right.loc)
            return placeholder
        value = right.dotted
        test: ir.Condition | None = None
        if subject == "me":
            if not self.in_commitment:
                self.err(
                    "RB100",
                    "'me' (the commitment role) is only meaningful inside a behaviour",
                    left.loc,
                )
                return placeholder
            member_of = rolesets.set_subject(self, "me", value, right.loc)
            if member_of is not None:
                return member_of if op == "==" else ir.Not(arg=member_of)
            if value not in self.roles:
                self.err(
                    "RB101", f"unknown role '{value}'", right.loc, *did_you_mean(value, self.roles)
                )
                return placeholder
            test = ir.RoleIs(role=value)
        elif subject == "player_role":
            if value not in self.vocabulary.player_roles:
                self.err(
                    "RB105",
                    f"unknown player role '{value}'",
                    right.loc,
                    *did_you_mean(value, self.vocabulary.player_roles),
                )
                return placeholder
            test = ir.PlayerRoleIs(player_role=value)
        elif subject == "behaviour":
            if self.vocabulary.primitive(value) is None and value not in self.nested:
                self.unknown_primitive(value, right.loc)
                return placeholder
            test = ir.BehaviourIs(primitive=value)
        else:  # <role>.state
            role = left.parts[0].text
            if not self.in_commitment:
                self.err(
                    "RB100", f"'{left.dotted}' is only meaningful inside a behaviour", left.loc
                )
                return placeholder
            if rolesets.set_subject(self, "state", role, left.loc) is not None:
                return placeholder
            if role not in self.roles:
                self.err(
                    "RB101",
                    f"unknown role '{role}'",
                    left.parts[0].loc,
                    *did_you_mean(role, self.roles),
                )
                return placeholder
            if value not in self.states:
                self.err(
                    "RB102",
                    f"unknown state '{value}'",
                    right.loc,
                    *did_you_mean(value, self.states),
                )
                return placeholder
            test = ir.StateIs(role=role, states=(value,))
        return test if op == "==" else ir.Not(arg=test)

    def primitive_call(self, e: s.Call) -> ir.PrimitiveCall | None:
        name = e.dotted
        prim = self.vocabulary.primitive(name) if len(e.parts) == 1 else None
        if prim is None:
            self.unknown_primitive(name, e.loc)
            return None
        args = self.args(e, prim.params, "primitive") if (prim.params or e.args) else ()
        if len(args) != len(prim.params):
            return None
        return ir.PrimitiveCall(name=name, args=args)


def _walk(cond: ir.Condition):
    """Every node of a condition tree, the root first."""
    yield cond
    if isinstance(cond, ir.And | ir.Or):
        for a in cond.args:
            yield from _walk(a)
    elif isinstance(cond, ir.Not):
        yield from _walk(cond.arg)
    elif isinstance(cond, ir.Barrier):
        yield from _walk(cond.condition)


def _subject(e: s.Expr) -> str | None:
    """'me' | 'player_role' | 'behaviour' | 'state' (for ``<role>.state``) or None."""
    if not isinstance(e, s.Call) or e.args:
        return None
    if len(e.parts) == 1 and e.parts[0].text in BUILTIN_SUBJECTS:
        return e.parts[0].text
    if len(e.parts) == 2 and e.parts[1].text == "state":
        return "state"
    return None
