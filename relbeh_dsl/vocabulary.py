"""Vocabularies: the built-in soccer catalogue and file-declared ones.

A vocabulary lists the player roles, symbols, predicates, quantities, heuristics and
primitives a behaviour may use, with parameter types. The built-in one is itself a
``.rb`` file (``vocabularies/soccer.rb``); a file may declare another, optionally
``extends soccer``, and select it with ``use NAME`` (a file that declares exactly one
vocabulary uses it without saying so).
"""

from __future__ import annotations

import os
from functools import lru_cache

from relbeh_dsl import ir_plain as ir
from relbeh_dsl import syntax as s
from relbeh_dsl.diagnostics import Diagnostic, error
from relbeh_dsl.resolve import (
    BUILTIN_CONDITIONS,
    BUILTIN_SUBJECTS,
    BUILTIN_VALUES,
    Scope,
    did_you_mean,
)
from relbeh_dsl.units import DIMENSION_TYPES

BUILTIN_VOCABULARY = "soccer"

_VALUE_TYPES = {
    "bool": ir.ValueType.BOOL,
    "point": ir.ValueType.POINT,
    "pose": ir.ValueType.POSE,
    "robot": ir.ValueType.ROBOT,
    "symbol": ir.ValueType.SYMBOL,
}
TYPE_NAMES = tuple(_VALUE_TYPES) + tuple(DIMENSION_TYPES)
_RESERVED = set(BUILTIN_CONDITIONS) | set(BUILTIN_SUBJECTS) | set(BUILTIN_VALUES) | {"any", "none"}


def type_ref(name: s.Name, file: str, diags: list[Diagnostic]) -> ir.TypeRef:
    if name.text in _VALUE_TYPES:
        return ir.TypeRef(type=_VALUE_TYPES[name.text])
    if name.text in DIMENSION_TYPES:
        return ir.TypeRef(type=ir.ValueType.NUMBER, dimension=DIMENSION_TYPES[name.text])
    diags.append(
        error(
            "RB100",
            f"unknown type '{name.text}'",
            file,
            name.loc,
            *did_you_mean(name.text, TYPE_NAMES),
            "note: types are " + ", ".join(TYPE_NAMES),
        )
    )
    return ir.TypeRef(type=ir.ValueType.BOOL)


def lower_vocabulary(
    syn: s.VocabularySyn, base: ir.Vocabulary | None, file: str
) -> tuple[ir.Vocabulary, list[Diagnostic]]:
    """Lower one vocabulary block on top of ``base`` (its ``extends``)."""
    diags: list[Diagnostic] = []
    player_roles = list(base.player_roles) if base else []
    symbols = {x.name: x for x in base.symbols} if base else {}
    predicates = {x.name: x for x in base.predicates} if base else {}
    quantities = {x.name: x for x in base.quantities} if base else {}
    heuristics = {x.name: x for x in base.heuristics} if base else {}
    primitives = {x.name: x for x in base.primitives} if base else {}
    seen: dict[str, s.Name] = {}

    def declare(n: s.Name) -> bool:
        if n.text in _RESERVED:
            diags.append(
                error("RB121", f"'{n.text}' is a built-in name and cannot be declared", file, n.loc)
            )
            return False
        if n.text in seen:
            first = seen[n.text].loc
            diags.append(
                error(
                    "RB120",
                    f"'{n.text}' is declared twice in this vocabulary",
                    file,
                    n.loc,
                    f"note: first declared at line {first.line}",
                )
            )
            return False
        seen[n.text] = n
        return True

    def params(decls: tuple[s.ParamDecl, ...] | None) -> tuple[ir.Parameter, ...]:
        out = []
        names: set[str] = set()
        for d in decls or ():
            if d.name.text in names:
                diags.append(
                    error("RB120", f"parameter '{d.name.text}' declared twice", file, d.name.loc)
                )
            names.add(d.name.text)
            out.append(ir.Parameter(name=d.name.text, type=type_ref(d.type, file, diags)))
        return tuple(out)

    pending_defs: list[tuple[s.VocabMember, s.Name]] = []
    for m in syn.members:
        if m.kind == "player_roles":
            for n in m.names:
                if declare(n) and n.text not in player_roles:
                    player_roles.append(n.text)
            continue
        n = m.names[0]
        if not declare(n):
            continue
        doc = m.doc or ""
        if m.kind == "symbol":
            call = m.value
            assert call is not None
            point = _point_value(call, file, diags)
            symbols[n.text] = ir.SymbolDef(
                name=n.text, type=ir.TypeRef(type=ir.ValueType.POINT), group="point", point=point
            )
        elif m.kind == "predicate":
            if m.definition is not None:
                if m.params:
                    diags.append(
                        error(
                            "RB122",
                            "a predicate defined by '=' cannot take parameters",
                            file,
                            m.loc,
                        )
                    )
                pending_defs.append((m, n))
                predicates[n.text] = ir.PredicateDef(name=n.text, exclusive=m.exclusive, doc=doc)
            else:
                predicates[n.text] = ir.PredicateDef(
                    name=n.text,
                    params=params(m.params),
                    key=m.reads.dotted if m.reads else None,
                    exclusive=m.exclusive,
                    doc=doc,
                )
        elif m.kind == "quantity":
            assert m.type is not None and m.reads is not None
            quantities[n.text] = ir.QuantityDef(
                name=n.text, type=type_ref(m.type, file, diags), key=m.reads.dotted, doc=doc
            )
        elif m.kind == "heuristic":
            assert m.type is not None
            heuristics[n.text] = ir.HeuristicDef(
                name=n.text, type=type_ref(m.type, file, diags), doc=doc
            )
        elif m.kind == "primitive":
            primitives[n.text] = ir.PrimitiveDef(
                name=n.text, params=params(m.params), passive=m.passive, doc=doc
            )

    vocab = ir.Vocabulary(
        name=syn.name.text,
        player_roles=tuple(player_roles),
        symbols=tuple(symbols.values()),
        predicates=tuple(predicates.values()),
        quantities=tuple(quantities.values()),
        heuristics=tuple(heuristics.values()),
        primitives=tuple(primitives.values()),
    )
    if pending_defs:
        vocab, more = _lower_definitions(vocab, pending_defs, file)
        diags += more
    return vocab, diags


def _point_value(call: s.Call, file: str, diags: list[Diagnostic]) -> ir.PointLiteral | None:
    scope = Scope(file=file, vocabulary=ir.Vocabulary(name="_"))
    value, _ = scope.value(call)
    diags += scope.diags
    if isinstance(value, ir.PointLiteral):
        return value
    if not scope.diags:
        diags.append(error("RB141", "a symbol is defined as point(x, y)", file, call.loc))
    return None


def _lower_definitions(
    vocab: ir.Vocabulary, pending: list[tuple[s.VocabMember, s.Name]], file: str
) -> tuple[ir.Vocabulary, list[Diagnostic]]:
    scope = Scope(file=file, vocabulary=vocab)
    defined = {}
    for m, n in pending:
        assert m.definition is not None
        defined[n.text] = (scope.condition(m.definition), n)
    diags = list(scope.diags)
    # a definition may use other defined predicates, but not itself (directly or not)
    graph = {name: _predicates_used(cond) for name, (cond, _) in defined.items()}
    for name, (_, n) in defined.items():
        if _reaches(graph, name, name):
            diags.append(
                error("RB123", f"predicate '{name}' is defined in terms of itself", file, n.loc)
            )
    preds = tuple(
        p.model_copy(update={"definition": defined[p.name][0]}) if p.name in defined else p
        for p in vocab.predicates
    )
    return vocab.model_copy(update={"predicates": preds}), diags


def _predicates_used(cond: ir.Condition) -> set[str]:
    out: set[str] = set()
    stack: list[ir.Condition] = [cond]
    while stack:
        c = stack.pop()
        if isinstance(c, ir.PredicateCall):
            out.add(c.name)
        elif isinstance(c, ir.And | ir.Or):
            stack.extend(c.args)
        elif isinstance(c, ir.Not):
            stack.append(c.arg)
    return out


def _reaches(graph: dict[str, set[str]], start: str, goal: str) -> bool:
    seen: set[str] = set()
    stack = list(graph.get(start, ()))
    while stack:
        x = stack.pop()
        if x == goal:
            return True
        if x in seen:
            continue
        seen.add(x)
        stack.extend(graph.get(x, ()))
    return False


@lru_cache(maxsize=1)
def builtin_vocabulary() -> ir.Vocabulary:
    """The soccer vocabulary, compiled once per process from its ``.rb`` source."""
    from relbeh_dsl.build import build
    from relbeh_dsl.parse import parse

    # beside this module (a wheel installs it there); not importlib.resources, whose
    # import costs a cold start more than reading the file
    path = os.path.join(os.path.dirname(__file__), "vocabularies", "soccer.rb")
    with open(path, encoding="utf-8") as fh:
        text = fh.read()
    tree, diags = parse(text, "<builtin soccer>")
    if tree is None:
        raise RuntimeError(f"built-in vocabulary does not parse: {diags}")
    syn, diags = build(tree, "<builtin soccer>")
    (vsyn,) = syn.of(s.VocabularySyn)
    vocab, diags = lower_vocabulary(vsyn, None, "<builtin soccer>")
    if diags:
        raise RuntimeError(f"built-in vocabulary has errors: {diags}")
    return vocab
