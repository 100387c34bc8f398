"""Checked syntax -> IR for behaviours and individual policies.

``lower_behaviour`` resolves every name of one (already variant-merged) behaviour and
reports what is wrong locally: unknown or duplicate names, arity, types, units, table
shape. Whole-machine properties (the state graph, rules that can never fire, the
§9.1.1 caveat, parameter sanity) are checked afterwards on the IR by
:mod:`relbeh_dsl.check`.
"""

from __future__ import annotations

from relbeh_dsl import ir_plain as ir
from relbeh_dsl import nesting
from relbeh_dsl import syntax as s
from relbeh_dsl.diagnostics import Diagnostic, Location, error
from relbeh_dsl.resolve import Scope, did_you_mean
from relbeh_dsl.rolesets import expand_roles
from relbeh_dsl.spans import span
from relbeh_dsl.table import FIXED_STATES, lower_table
from relbeh_dsl.units import to_si

TYPE_CHECKING = False  # typing is not imported at run time: it costs a cold start
if TYPE_CHECKING:
    from typing import Literal

#: parameter name in the text -> (IR field, dimension, is integer), from the IR's table
PARAMS: dict[str, tuple[str, ir.Dimension, bool]] = {
    name: (field, ir.Dimension.NONE, True)
    if isinstance(getattr(ir.CommParams(), field), int)
    else (field, ir.Dimension.TIME, False)
    for name, field in ir.COMM_PARAMS.items()
}
#: the highest ``priority N`` of a switch rule
MAX_PRIORITY = 1000


def _forward_reach(succ: dict[str, list[str]], start: str) -> set[str]:
    """The states reachable from ``start`` by ``succ`` (``start`` itself excluded)."""
    seen: set[str] = set()
    stack = list(succ.get(start, ()))
    while stack:
        n = stack.pop()
        if n not in seen:
            seen.add(n)
            stack.extend(succ.get(n, ()))
    seen.discard(start)
    return seen


class _Lowering:
    def __init__(self, syn: s.BehaviourSyn, vocabulary: ir.Vocabulary, file: str) -> None:
        self.syn = syn
        self.file = file
        self.vocabulary = vocabulary
        self.diags: list[Diagnostic] = []
        self.sets: tuple[ir.RoleSet, ...] = ()

    def err(self, code: str, message: str, loc: Location | None, *notes: str) -> None:
        self.diags.append(error(code, message, self.file, loc, *notes))

    # -------------------------------------------------------------- sections
    def roles(self) -> tuple[str, ...]:
        syn = self.syn
        if not syn.roles:
            self.err(
                "RB192",
                f"behaviour '{syn.name.text}' declares no roles",
                syn.name.loc,
                "help: add e.g. 'roles kicker, receiver'",
            )
            return ()
        seen: dict[str, None] = {}  # ordered, O(1) membership: a file may list many
        for r in syn.roles:
            if r.text in seen:
                self.err("RB120", f"role '{r.text}' is declared twice", r.loc)
            elif r.text in FIXED_STATES or r.text in ("me", "any", "none"):
                self.err("RB121", f"'{r.text}' cannot be a role name", r.loc)
            else:
                seen[r.text] = None
        roles, self.sets = expand_roles(syn, tuple(seen), self.file, self.diags)
        if len(roles) < 2:
            self.err(
                "RB190", "a commitment needs at least two roles", syn.roles_loc or syn.name.loc
            )
        return roles

    def initiator(self, roles: tuple[str, ...]) -> str:
        syn = self.syn
        if syn.initiator is None:
            self.err(
                "RB192",
                f"behaviour '{syn.name.text}' declares no initiator",
                syn.name.loc,
                "help: add e.g. 'initiator kicker' (the role that sends the request)",
            )
            return roles[0] if roles else ""
        if syn.initiator.text not in roles:
            if any(rs.name == syn.initiator.text for rs in self.sets):
                return roles[0]  # RB195, reported with the roles
            self.err(
                "RB191",
                f"initiator '{syn.initiator.text}' is not one of the roles",
                syn.initiator.loc,
                *did_you_mean(syn.initiator.text, roles),
            )
            return roles[0] if roles else ""
        return syn.initiator.text

    def params(self) -> ir.CommParams:
        values: dict[str, float | int] = {}
        seen: dict[str, s.Param] = {}
        for p in self.syn.params or ():
            key = p.key.dotted
            if key in seen:
                self.err("RB120", f"parameter '{key}' is set twice", p.loc)
                continue
            seen[key] = p
            if key not in PARAMS:
                self.err(
                    "RB107",
                    f"unknown parameter '{key}'",
                    p.key.loc,
                    *did_you_mean(key, list(PARAMS)),
                )
                continue
            field, dim, integer = PARAMS[key]
            converted = to_si(p.value.value, p.value.unit)
            if converted is None:
                self.err("RB150", f"unknown unit '{p.value.unit}' in '{p.value.text}'", p.value.loc)
                continue
            value, got = converted
            if got is not dim:
                want = "a time, e.g. 0.4s" if dim is ir.Dimension.TIME else "a plain count, e.g. 5"
                self.err("RB151", f"'{key}' is {want}; found '{p.value.text}'", p.value.loc)
                continue
            if value < 0 or value != value:
                self.err("RB181", f"'{key}' must not be negative", p.value.loc)
                continue
            if integer:
                if value != int(value):
                    self.err("RB181", f"'{key}' is a whole number of repetitions", p.value.loc)
                    continue
                value = int(value)
            values[field] = value
        # each field got its own type: int for the repetitions (checked above), else float
        return ir.CommParams(**values)  # type: ignore[arg-type]

    def states(self) -> tuple[list[ir.CommitmentState], dict[str, s.StateDecl]]:
        syn = self.syn
        decls: dict[str, s.StateDecl] = {}
        names: dict[str, s.Name] = {}
        if not syn.loop:
            self.err(
                "RB167",
                f"behaviour '{syn.name.text}' has no loop states",
                syn.name.loc,
                "help: add e.g. 'loop { preparing after accept }'",
            )
        again: dict[str, s.StateDecl] = {}
        for d in syn.loop or ():
            if d.again:
                self._again_decl(d, again)
                continue
            for n in d.names:
                if n.text in FIXED_STATES:
                    self.err(
                        "RB124",
                        f"'{n.text}' is a fixed state of every commitment; it cannot be declared",
                        n.loc,
                    )
                elif n.text in names:
                    self.err(
                        "RB120",
                        f"state '{n.text}' is declared twice",
                        n.loc,
                        f"note: first declared at line {names[n.text].loc.line}",
                    )
                else:
                    names[n.text] = n
                    decls[n.text] = d
        known = set(names) | set(FIXED_STATES)
        states = [
            ir.CommitmentState(name=ir.REQUEST, phase=ir.Phase.SETUP),
            ir.CommitmentState(name=ir.ACCEPT, phase=ir.Phase.SETUP, predecessors=(ir.REQUEST,)),
        ]
        for name, d in decls.items():
            preds = []
            for p in d.after:
                if p.text not in known:
                    self.err(
                        "RB102",
                        f"unknown state '{p.text}'",
                        p.loc,
                        *did_you_mean(p.text, sorted(known)),
                    )
                elif p.text in ir.END_STATES or p.text == ir.REQUEST:
                    self.err(
                        "RB166",
                        f"a loop state cannot come after '{p.text}'",
                        p.loc,
                        "note: loop states follow 'accept' or other loop states",
                    )
                elif p.text in [n.text for n in d.names]:
                    self.err(
                        "RB162",
                        f"state '{p.text}' cannot come after itself",
                        p.loc,
                        f"help: to repeat it, declare '{p.text} again after {p.text}' (a new phase)",
                    )
                elif p.text not in preds:
                    preds.append(p.text)
            alternatives = tuple(n.text for n in d.names if n.text != name)
            states.append(
                ir.CommitmentState(
                    name=name,
                    phase=ir.Phase.LOOP,
                    predecessors=tuple(preds),
                    alternatives=alternatives,
                    span=span(names[name].loc),
                )
            )
        if again:
            states = self._back_edges(states, again)
        return states, decls

    def _again_decl(self, d: s.StateDecl, again: dict[str, s.StateDecl]) -> None:
        if len(d.names) != 1:
            self.err(
                "RB172",
                "'again' declares the back edges of one state, not of parallel alternatives",
                d.names[1].loc,
            )
            return
        n = d.names[0]
        if n.text in FIXED_STATES:
            self.err("RB124", f"'{n.text}' is a fixed state; it cannot be repeated", n.loc)
        elif n.text in again:
            self.err(
                "RB120",
                f"the back edges of '{n.text}' are declared twice",
                n.loc,
                f"note: first declared at line {again[n.text].loc.line}",
            )
        else:
            again[n.text] = d

    def _back_edges(
        self, states: list[ir.CommitmentState], again: dict[str, s.StateDecl]
    ) -> list[ir.CommitmentState]:
        """Attach ``X again after Y`` edges; each must close a cycle of forward edges."""
        by_name = {st.name: st for st in states}
        succ: dict[str, list[str]] = {}
        for state in states:
            for pred in state.predecessors:
                succ.setdefault(pred, []).append(state.name)
        out = {st.name: st for st in states}
        for name, d in again.items():
            st = by_name.get(name)
            if st is None or st.phase is not ir.Phase.LOOP:
                self.err(
                    "RB172",
                    f"'{name}' is declared only with 'again'",
                    d.names[0].loc,
                    f"help: declare '{name} after ...' first; 'again' adds edges back into it",
                )
                continue
            ahead = _forward_reach(succ, name)
            preds: list[str] = []
            for p in d.after:
                src = by_name.get(p.text)
                if src is None and p.text not in FIXED_STATES:
                    self.err(
                        "RB102",
                        f"unknown state '{p.text}'",
                        p.loc,
                        *did_you_mean(p.text, sorted(by_name)),
                    )
                elif src is None or src.phase is not ir.Phase.LOOP:
                    self.err(
                        "RB172",
                        f"a back edge comes from a loop state, not from '{p.text}'",
                        p.loc,
                    )
                elif p.text in st.predecessors:
                    self.err(
                        "RB172",
                        f"'{name}' is declared both after and again after '{p.text}'",
                        p.loc,
                        f"help: keep one: '{name} again after {p.text}' if it starts a new round",
                    )
                elif p.text != name and p.text not in ahead:
                    self.err(
                        "RB172",
                        f"'{name} again after {p.text}' closes no cycle: "
                        f"'{p.text}' does not come after '{name}'",
                        p.loc,
                        f"help: write '{name} after {', '.join((*st.predecessors, p.text))}'",
                    )
                elif p.text not in preds:
                    preds.append(p.text)
            out[name] = st.model_copy(update={"again": tuple(preds)})
        return [out[st.name] for st in states]

    def setup(self, scope: Scope, roles: tuple[str, ...]) -> tuple[ir.SetupRule, ...]:
        out = []
        counts = {"request": 0, "accept": 0}
        for r in self.syn.setup or ():
            counts[r.kind] += 1
            cond = scope.condition(r.cond)
            to = None
            if r.to is not None:
                if r.kind == "accept":
                    self.err(
                        "RB125",
                        "only a request is addressed ('to'); an accept answers it",
                        r.to.loc,
                    )
                else:
                    h = self.vocabulary.heuristic(r.to.text)
                    if h is None:
                        self.err(
                            "RB106",
                            f"unknown heuristic '{r.to.text}'",
                            r.to.loc,
                            *did_you_mean(r.to.text, [x.name for x in self.vocabulary.heuristics]),
                        )
                    elif h.type.type is not ir.ValueType.ROBOT:
                        self.err(
                            "RB141",
                            f"heuristic '{h.name}' gives a {h.type.type.value}, not a robot",
                            r.to.loc,
                        )
                    else:
                        to = h.name
            rid = f"{self.syn.name.text}.{r.kind}.{counts[r.kind]}"
            kind: Literal["request", "accept"] = "request" if r.kind == "request" else "accept"
            out.append(ir.SetupRule(id=rid, kind=kind, condition=cond, to=to, span=span(r.loc)))
        if not any(r.kind == "request" for r in out):
            self.err(
                "RB168",
                f"behaviour '{self.syn.name.text}' has no request rule, so it can never start",
                self.syn.name.loc,
            )
        if not any(r.kind == "accept" for r in out):
            self.err(
                "RB168",
                f"behaviour '{self.syn.name.text}' has no accept rule, so no partner can join",
                self.syn.name.loc,
            )
        return tuple(out)

    def rules(self, scope: Scope, states: list[ir.CommitmentState]) -> tuple[ir.SwitchRule, ...]:
        by_name = {st.name: st for st in states}
        loop_states = tuple(st.name for st in states if st.phase is ir.Phase.LOOP)
        out = []
        counts: dict[str, int] = {}
        for r in self.syn.switch or ():
            target = r.target.text
            cond = scope.condition(r.cond)
            if target in ir.SETUP_STATES:
                self.err(
                    "RB163",
                    f"nothing may switch into '{target}': it belongs to the setup phase",
                    r.target.loc,
                    "note: setup rules ('setup { request when ... }') start a commitment",
                )
                continue
            st = by_name.get(target)
            if st is None:
                self.err(
                    "RB102",
                    f"unknown state '{target}'",
                    r.target.loc,
                    *did_you_mean(target, list(by_name)),
                    f"help: declare it in 'loop {{ {target} after ... }}'",
                )
                continue
            if st.phase is ir.Phase.LOOP:
                sources = self._loop_sources(r, st)
            else:
                sources = self._end_sources(r, by_name, loop_states)
            if sources is None:
                continue
            counts[target] = counts.get(target, 0) + 1
            rid = f"{self.syn.name.text}.{target}.{counts[target]}"
            out.append(
                ir.SwitchRule(
                    id=rid,
                    target=target,
                    sources=sources,
                    condition=cond,
                    span=span(r.loc),
                    priority=self._priority(r.priority),
                )
            )
        return tuple(out)

    def _priority(self, q: s.Qty | None) -> int:
        if q is None:
            return 0
        if q.unit is not None or q.value != int(q.value) or not 0 <= q.value <= MAX_PRIORITY:
            self.err(
                "RB174",
                f"a priority is a whole number from 0 to {MAX_PRIORITY}, not '{q.text}'",
                q.loc,
                "note: higher first; rules without one have priority 0",
            )
            return 0
        return int(q.value)

    def _loop_sources(self, r: s.SwitchRuleSyn, st: ir.CommitmentState) -> tuple[str, ...] | None:
        if not r.sources:  # none given, or '*': the declared predecessors
            return st.predecessors + st.again
        out = []
        for src in r.sources:
            if src.text not in st.predecessors and src.text not in st.again:
                if src.text == st.name or st.name in self._before(src.text):
                    help_ = (
                        f"help: '{src.text}' comes after '{st.name}', so 'after' would make a "
                        f"cycle; to repeat, declare '{st.name} again after {src.text}' "
                        "(a new phase)"
                    )
                else:
                    help_ = (
                        f"help: declare '{st.name} after {', '.join((*st.predecessors, src.text))}'"
                    )
                self.err(
                    "RB164",
                    f"no edge {src.text} -> {st.name}: '{st.name}' is not declared after '{src.text}'",
                    src.loc,
                    help_,
                )
                return None
            out.append(src.text)
        return tuple(out)

    def _before(self, name: str) -> set[str]:
        """The states that come before ``name`` by declared forward edges (lazy: RB164 only)."""
        back: dict[str, list[str]] = {}
        for d in self.syn.loop or ():
            if not d.again:
                for n in d.names:
                    back.setdefault(n.text, []).extend(p.text for p in d.after)
        return _forward_reach(back, name)

    def _end_sources(self, r: s.SwitchRuleSyn, by_name, loop_states) -> tuple[str, ...] | None:
        if not r.sources:  # none given or '*': every loop state
            return loop_states
        out = []
        for src in r.sources:
            st = by_name.get(src.text)
            if st is None:
                self.err(
                    "RB102",
                    f"unknown state '{src.text}'",
                    src.loc,
                    *did_you_mean(src.text, list(by_name)),
                )
                return None
            if st.phase is not ir.Phase.LOOP:
                self.err(
                    "RB166",
                    f"'{r.target.text}' is entered from loop states, not from '{src.text}'",
                    src.loc,
                )
                return None
            out.append(src.text)
        return tuple(out)

    def tiebreak(self) -> Literal["done", "failed"] | None:
        t = self.syn.tiebreak
        if t is None or t.text == "none":  # 'tiebreak none': a variant drops its base's
            return None
        if t.text == "done":
            return "done"
        if t.text == "failed":
            return "failed"
        self.err("RB102", f"a tiebreak is 'done', 'failed' or 'none', not '{t.text}'", t.loc)
        return None

    def run(self) -> ir.Commitment:
        roles = self.roles()
        initiator = self.initiator(roles)
        params = self.params()
        states, _ = self.states()
        states += [
            ir.CommitmentState(name=ir.DONE, phase=ir.Phase.END),
            ir.CommitmentState(name=ir.FAILED, phase=ir.Phase.END),
        ]
        state_names = tuple(st.name for st in states)
        loop_states = tuple(st.name for st in states if st.phase is ir.Phase.LOOP)
        scope = Scope(
            file=self.file,
            vocabulary=self.vocabulary,
            roles=roles,
            states=state_names,
            in_commitment=True,
            diags=self.diags,
            sets={rs.name: rs for rs in self.sets},
            nested=nesting.cell_names(self.syn.table),
        )
        setup = self.setup(scope, roles)
        rules = self.rules(scope.with_barriers(), states)
        # end states' predecessors are the sources of the rules into them
        ends = {}
        for end in ir.END_STATES:
            preds: dict[str, None] = {}  # ordered set: 'from *' lists every loop state
            for r in rules:
                if r.target == end:
                    preds.update(dict.fromkeys(r.sources))
            ends[end] = tuple(preds)
        states = [
            st.model_copy(update={"predecessors": ends[st.name]})
            if st.phase is ir.Phase.END
            else st
            for st in states
        ]
        table = lower_table(self.syn, scope, roles, loop_states)
        return ir.Commitment(
            name=self.syn.name.text,
            base=self.syn.base.text if self.syn.base else None,
            roles=roles,
            initiator=initiator,
            params=params,
            states=tuple(states),
            setup=setup,
            rules=rules,
            table=table,
            tiebreak=self.tiebreak(),
            doc=self.syn.doc or "",
            span=span(self.syn.name.loc),
            role_sets=self.sets,
        )


def lower_behaviour(
    syn: s.BehaviourSyn, vocabulary: ir.Vocabulary, file: str
) -> tuple[ir.Commitment, list[Diagnostic]]:
    """Lower one effective behaviour; the Commitment is only trustworthy without errors."""
    low = _Lowering(syn, vocabulary, file)
    commitment = low.run()
    return commitment, low.diags


def lower_policy(
    syn: s.PolicySyn, vocabulary: ir.Vocabulary, file: str
) -> tuple[ir.IndividualPolicy, list[Diagnostic]]:
    """Lower an individual policy (Fig 5.1): the ordered list of primitives."""
    scope = Scope(file=file, vocabulary=vocabulary)
    if syn.player_role.text not in vocabulary.player_roles:
        scope.err(
            "RB105",
            f"unknown player role '{syn.player_role.text}'",
            syn.player_role.loc,
            *did_you_mean(syn.player_role.text, vocabulary.player_roles),
        )
    entries = []
    for e in syn.entries:
        call = scope.primitive_call(e.call)
        cond = scope.condition(e.cond) if e.cond is not None else ir.BoolConst(value=True)
        if call is not None:
            entries.append(ir.PolicyEntry(primitive=call, condition=cond, span=span(e.loc)))
    if not syn.entries:
        scope.err(
            "RB169", f"individual policy '{syn.player_role.text}' lists no primitive", syn.loc
        )
    return ir.IndividualPolicy(
        player_role=syn.player_role.text, entries=tuple(entries), span=span(syn.loc)
    ), scope.diags


def lower_organisation(
    syn: s.OrganisationSyn, vocabulary: ir.Vocabulary, file: str
) -> tuple[tuple[ir.RoleChoice, ...], list[Diagnostic]]:
    """Lower the organisational layer (§3.2): ordered player-role rules."""
    scope = Scope(file=file, vocabulary=vocabulary)
    out = []
    for c in syn.choices:
        role = c.player_role
        if role.text not in vocabulary.player_roles:
            scope.err(
                "RB105",
                f"unknown player role '{role.text}'",
                role.loc,
                *did_you_mean(role.text, vocabulary.player_roles),
            )
            continue
        cond = scope.condition(c.cond) if c.cond is not None else ir.BoolConst(value=True)
        out.append(ir.RoleChoice(player_role=role.text, condition=cond, span=span(c.loc)))
    return tuple(out), scope.diags
