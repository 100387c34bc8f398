"""What the language server knows about one ``.rb`` document, from the compiler alone.

Every answer is a pure function of the document's text and path (and the files it
imports): diagnostics are exactly ``relbeh validate``'s (same codes, same spans),
hover and completion read the vocabulary the file uses, go-to-definition follows
``import`` and ``extends`` into other files (and into the built-in vocabulary),
formatting is ``relbeh fmt``, and code actions apply a diagnostic's did-you-mean.
Positions here are 0-based (line, character) as the protocol counts them;
:class:`relbeh_dsl.diagnostics.Location` is 1-based with an exclusive end.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from relbeh_dsl import ir
from relbeh_dsl import ir_plain as plain
from relbeh_dsl import syntax as s
from relbeh_dsl.build import build
from relbeh_dsl.compiler import CompileResult, compile_source, project_root
from relbeh_dsl.diagnostics import Diagnostic, Location
from relbeh_dsl.fmt import format_file
from relbeh_dsl.incremental import ItemParser
from relbeh_dsl.lower import PARAMS
from relbeh_dsl.parse import comments, parse
from relbeh_dsl.resolve import BUILTIN_CONDITIONS, BUILTIN_SUBJECTS, BUILTIN_VALUES, type_name
from relbeh_dsl.units import EXAMPLE_UNIT
from relbeh_dsl.vocabulary import builtin_vocabulary

_WORD = re.compile(r"[A-Za-z_][A-Za-z0-9_]*(?:\.[A-Za-z_][A-Za-z0-9_]*)*")
_DID_YOU_MEAN = re.compile(r"did you mean '([^']+)'\?")
#: how deep go-to-definition follows imports of imports
MAX_IMPORT_HOPS = 8


@dataclass(frozen=True)
class Span:
    """A 0-based range in a file: ``(line, character)`` to ``(end_line, end_character)``."""

    file: str
    line: int
    character: int
    end_line: int
    end_character: int


def span_of(loc: Location | None, file: str) -> Span:
    if loc is None:
        return Span(loc.file if loc and loc.file else file, 0, 0, 0, 0)
    return Span(
        loc.file or file, loc.line - 1, loc.column - 1, loc.end_line - 1, loc.end_column - 1
    )


def analyse(text: str, path: str, parser: ItemParser | None = None) -> CompileResult:
    """Compile the document as ``relbeh validate`` would compile the file at ``path``
    (``parser``: an editor session's :class:`ItemParser`, so that an edit reparses only
    the item it changed)."""
    return compile_source(
        text,
        path,
        base_dir=Path(path).resolve().parent,
        import_root=project_root(path),
        parser=parser,
    )


def document_diagnostics(result: CompileResult, path: str) -> list[Diagnostic]:
    """The diagnostics that belong to the document itself (an imported file's own
    problems show as the RB010 on its import line)."""
    return [d for d in result.diagnostics if d.file == path]


# --------------------------------------------------------------------------- words


def word_at(text: str, line: int, character: int) -> tuple[str, Span] | None:
    """The (dotted) name under a position, and its span."""
    lines = text.split("\n")
    if not 0 <= line < len(lines):
        return None
    for m in _WORD.finditer(lines[line]):
        if m.start() <= character <= m.end():
            return m.group(0), Span("", line, m.start(), line, m.end())
    return None


def _behaviour_at(syn: s.FileSyn | None, line: int) -> s.BehaviourSyn | None:
    if syn is None:
        return None
    for b in syn.of(s.BehaviourSyn):
        if b.loc.line - 1 <= line <= b.loc.end_line - 1:
            return b
    return None


def _contains(loc: Location, line: int, character: int) -> bool:
    return (
        (loc.line - 1, loc.column - 1)
        <= (line, character)
        <= (loc.end_line - 1, loc.end_column - 1)
    )


def _state_names(b: s.BehaviourSyn) -> list[s.Name]:
    """Every place a behaviour names one of its states (loop, switch, table header)."""
    names = [n for d in b.loop or () for n in (*d.names, *d.after)]
    for r in b.switch or ():
        names += [r.target, *(r.sources or ())]
    if b.table is not None:
        names += list(b.table.header)
    return names


def _vocabulary(result: CompileResult) -> ir.Vocabulary | plain.Vocabulary:
    return result.module.vocabulary if result.module is not None else builtin_vocabulary()


# --------------------------------------------------------------------------- hover


def _params_text(params: tuple[ir.Parameter, ...] | tuple[plain.Parameter, ...]) -> str:
    return ", ".join(f"{p.name}: {type_name(p.type)}" for p in params)


def hover(result: CompileResult, text: str, line: int, character: int) -> str | None:
    """Markdown for the name under the cursor: a vocabulary item's signature and doc, a
    communication parameter's meaning, default and unit, a state's or role's place."""
    found = word_at(text, line, character)
    if found is None:
        return None
    word, _ = found
    b = _behaviour_at(result.syntax, line)
    if b is not None and any(
        n.text == word and _contains(n.loc, line, character) for n in _state_names(b)
    ):
        return _state_hover(b, word)
    v = _vocabulary(result)
    for p in v.predicates:
        if p.name == word:
            sig = f"predicate {p.name}" + (f"({_params_text(p.params)})" if p.params else "")
            sig += " exclusive" if p.exclusive else ""
            how = (
                f"reads `{p.key}`"
                if p.key
                else "defined by a condition"
                if p.definition
                else "computed by the runtime"
            )
            return f"```\n{sig}\n```\n{p.doc or ''}\n\n{how}".strip()
    for pr in v.primitives:
        if pr.name == word:
            sig = f"primitive {pr.name}({_params_text(pr.params)})" + (
                " passive" if pr.passive else ""
            )
            return f"```\n{sig}\n```\n{pr.doc or ''}".strip()
    for q in v.quantities:
        if q.name == word:
            return f"```\nquantity {q.name}: {type_name(q.type)}\n```\n{q.doc or ''}\n\nreads `{q.key}`".strip()
    for h in v.heuristics:
        if h.name == word:
            return f"```\nheuristic {h.name}: {type_name(h.type)}\n```\n{h.doc or ''}".strip()
    for sym in v.symbols:
        if sym.name == word:
            where = f" = point({sym.point.x:g}, {sym.point.y:g})" if sym.point else ""
            return f"```\nsymbol {sym.name}{where}\n```\n{sym.group}"
    if word in PARAMS:
        field, dim, integer = PARAMS[word]
        default = ir.CommParams.model_fields[field].default
        unit = EXAMPLE_UNIT.get(dim, "") if dim is not ir.Dimension.NONE else ""
        kind = "a count" if integer else dim.value
        return (
            f"```\nparameter {word} = {default:g}{unit}\n```\n"
            f"communication parameter ({kind}{', in ' + unit if unit else ''}); "
            f"default {default:g}{unit} (thesis Table 8.1)"
        )
    if b is not None:
        if any(n.text == word for d in b.loop or () for n in d.names) or word in (
            ir.SETUP_STATES + ir.END_STATES
        ):
            return _state_hover(b, word)
        if any(r.text == word for r in b.roles or ()):
            return f"```\nrole {word}\n```\na commitment role of `{b.name.text}`"
    builtin = {
        **dict.fromkeys(BUILTIN_CONDITIONS, "built-in condition"),
        **dict.fromkeys(BUILTIN_SUBJECTS, "built-in subject"),
        **dict.fromkeys(BUILTIN_VALUES, "built-in value"),
    }
    if word in builtin:
        return f"```\n{word}\n```\n{builtin[word]}"
    return None


def _state_hover(b: s.BehaviourSyn, word: str) -> str:
    for decl in b.loop or ():
        if any(n.text == word for n in decl.names):
            after = ", ".join(n.text for n in decl.after) or "-"
            return f"```\nstate {word}\n```\ncommitment state of `{b.name.text}`, after {after}"
    if word in ir.SETUP_STATES + ir.END_STATES:
        return f"```\nstate {word}\n```\na fixed commitment state (setup: request, accept; end: done, failed)"
    return f"```\nstate {word}\n```\ncommitment state of `{b.name.text}` (inherited)"


# --------------------------------------------------------------------------- completion

#: completion kinds (the protocol's CompletionItemKind names)
STATE, ROLE, PREDICATE, PRIMITIVE, HEURISTIC, QUANTITY, SYMBOL, PARAMETER, KEYWORD = (
    "EnumMember",
    "Field",
    "Function",
    "Method",
    "Variable",
    "Property",
    "Constant",
    "Property",
    "Keyword",
)


def completions(
    result: CompileResult, text: str, line: int, character: int
) -> list[tuple[str, str, str]]:
    """``(label, kind, detail)`` for every name that fits at the cursor: the states and
    roles of the behaviour it is in, the vocabulary's predicates, primitives,
    heuristics, quantities and symbols, the built-in words, and parameter keys."""
    v = _vocabulary(result)
    out: dict[str, tuple[str, str, str]] = {}

    def add(label: str, kind: str, detail: str) -> None:
        out.setdefault(label, (label, kind, detail))

    b = _behaviour_at(result.syntax, line)
    if b is not None:
        module_c = next(
            (
                c
                for c in (result.module.commitments if result.module else ())
                if c.name == b.name.text
            ),
            None,
        )
        states = (
            [st.name for st in module_c.states]
            if module_c
            else [n.text for d in b.loop or () for n in d.names]
        )
        for st in [*states, *ir.SETUP_STATES, *ir.END_STATES]:
            add(st, STATE, f"state of {b.name.text}")
        roles = list(module_c.roles) if module_c else [r.text for r in b.roles or ()]
        for r in roles:
            add(r, ROLE, f"role of {b.name.text}")
        for key in PARAMS:
            add(key, PARAMETER, "communication parameter")
    for p in v.predicates:
        add(p.name, PREDICATE, "predicate" + (f"({_params_text(p.params)})" if p.params else ""))
    for pr in v.primitives:
        add(pr.name, PRIMITIVE, f"primitive({_params_text(pr.params)})")
    for h in v.heuristics:
        add(h.name, HEURISTIC, f"heuristic: {type_name(h.type)}")
    for q in v.quantities:
        add(q.name, QUANTITY, f"quantity: {type_name(q.type)}")
    for sym in v.symbols:
        add(sym.name, SYMBOL, sym.group)
    for w in (*BUILTIN_CONDITIONS, *BUILTIN_SUBJECTS, *BUILTIN_VALUES):
        add(w, KEYWORD, "built-in")
    return list(out.values())


# --------------------------------------------------------------------------- definition


@dataclass(frozen=True)
class _FileIndex:
    path: str
    syntax: s.FileSyn


def _syntax_of(path: Path) -> s.FileSyn | None:
    """The syntax tree of a file on disk (None when it cannot be read or parsed)."""
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError, ValueError):
        return None
    tree, _ = parse(text, str(path))
    if tree is None:
        return None
    syn, _ = build(tree, str(path), comments(text))
    return syn


def _reachable(syntax: s.FileSyn, path: str) -> list[_FileIndex]:
    """This file, the files it imports (transitively, bounded) and the built-in
    vocabulary's source, in that order."""
    out = [_FileIndex(path, syntax)]
    seen = {Path(path).resolve()}
    frontier = [(syntax, Path(path).resolve().parent)]
    for _ in range(MAX_IMPORT_HOPS):
        nxt = []
        for syn, base in frontier:
            for imp in syn.of(s.ImportSyn):
                try:
                    target = (base / imp.path).resolve()
                except (OSError, ValueError):
                    continue
                if target in seen or not target.is_file():
                    continue
                seen.add(target)
                got = _syntax_of(target)
                if got is not None:
                    out.append(_FileIndex(str(target), got))
                    nxt.append((got, target.parent))
        frontier = nxt
    builtin = resources.files("relbeh_dsl") / "vocabularies" / "soccer.rb"
    try:
        got = _syntax_of(Path(str(builtin)))
    except (OSError, TypeError):
        got = None
    if got is not None:
        out.append(_FileIndex(str(builtin), got))
    return out


def _behaviours(files: list[_FileIndex]) -> dict[str, tuple[str, s.BehaviourSyn]]:
    found: dict[str, tuple[str, s.BehaviourSyn]] = {}
    for f in files:
        for b in f.syntax.of(s.BehaviourSyn):
            found.setdefault(b.name.text, (f.path, b))
    return found


def definition(
    result: CompileResult, text: str, path: str, line: int, character: int
) -> Span | None:
    """Where the name under the cursor is defined: a state or role (in this behaviour or
    up its ``extends`` chain, across imports), a behaviour, a vocabulary or a
    vocabulary item (in this file, an imported one or the built-in vocabulary), or the
    file an ``import`` names."""
    syn = result.syntax
    if syn is None:
        return None
    for imp in syn.of(s.ImportSyn):
        if imp.loc.line - 1 == line:
            target = (Path(path).resolve().parent / imp.path).resolve()
            return Span(str(target), 0, 0, 0, 0) if target.is_file() else None
    found = word_at(text, line, character)
    if found is None:
        return None
    word = found[0]
    files = _reachable(syn, path)
    behaviours = _behaviours(files)
    b = _behaviour_at(syn, line)
    hops = 0
    here: tuple[str, s.BehaviourSyn] | None = (path, b) if b is not None else None
    while here is not None and hops <= MAX_IMPORT_HOPS:  # the state/role, up `extends`
        file, beh = here
        for decl in beh.loop or ():
            for n in decl.names:
                if n.text == word:
                    return span_of(n.loc, file)
        for r in beh.roles or ():
            if r.text == word:
                return span_of(r.loc, file)
        here = behaviours.get(beh.base.text) if beh.base is not None else None
        hops += 1
    if word in behaviours:
        file, beh = behaviours[word]
        return span_of(beh.name.loc, file)
    for f in files:
        for voc in f.syntax.of(s.VocabularySyn):
            if voc.name.text == word:
                return span_of(voc.name.loc, f.path)
            for m in voc.members:
                for n in m.names:
                    if n.text == word:
                        return span_of(n.loc, f.path)
    return None


# --------------------------------------------------------------------------- edits


def formatted(text: str, path: str) -> str | None:
    """The document as ``relbeh fmt`` writes it, or None when it does not parse or
    build (fmt leaves such a file alone too)."""
    tree, diags = parse(text, path)
    if tree is None:
        return None
    syn, diags = build(tree, path, comments(text))
    if diags:
        return None
    return format_file(syn, text)


def quick_fixes(diags: list[Diagnostic], path: str) -> list[tuple[str, Span, str, Diagnostic]]:
    """``(title, span, new text, diagnostic)`` for each did-you-mean of ``diags``."""
    out = []
    for d in diags:
        if d.location is None:
            continue
        for note in d.notes:
            m = _DID_YOU_MEAN.search(note)
            if m:
                out.append(
                    (f"Replace with '{m.group(1)}'", span_of(d.location, path), m.group(1), d)
                )
    return out
