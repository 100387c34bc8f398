"""Lark parse tree -> syntax tree (:mod:`relbeh_dsl.syntax`), spans on every node.

A pure function of the parse tree. Nothing is resolved here; the only diagnostics are
structural ones that the grammar cannot express (a section written twice, a condition
nested too deep).
"""

from __future__ import annotations

from relbeh_dsl import syntax as s
from relbeh_dsl.diagnostics import Diagnostic, Location, error
from relbeh_dsl.frozen import Frozen
from relbeh_dsl.lalr import Token, Tree
from relbeh_dsl.parse import MAX_NESTING
from relbeh_dsl.rolesets import set_decls
from relbeh_dsl.units import MAX_LITERAL, split_quantity

TYPE_CHECKING = False  # typing is not imported at run time: it costs a cold start
if TYPE_CHECKING:
    from typing import Any


class _TooDeep(Exception):
    def __init__(self, loc: Location) -> None:
        self.loc = loc


def _string(tok: Token) -> str:
    body = str(tok)[1:-1]
    return body.replace('\\"', '"').replace("\\\\", "\\")


class _Builder:
    def __init__(self, file: str) -> None:
        self.file = file
        self.diags: list[Diagnostic] = []

    def _loc(self, node: Tree | Token) -> Location:
        if isinstance(node, Token):
            end_col = node.end_column if node.end_column is not None else node.column + len(node)
            end_line = node.end_line if node.end_line is not None else node.line
            return Location(node.line, node.column, end_line, end_col, self.file)
        m = node.meta
        if getattr(m, "empty", True):
            return Location(1, 1, 1, 2, self.file)
        return Location(m.line, m.column, m.end_line, m.end_column, self.file)

    def _name(self, tok: Token) -> s.Name:
        return s.Name(str(tok), self._loc(tok))

    # ------------------------------------------------------------- expressions
    def qty(self, tok: Token) -> s.Qty:
        value, unit = split_quantity(str(tok))
        return s.Qty(str(tok), value, unit, self._loc(tok))

    def call(self, tree: Tree, depth: int) -> s.Call:
        ref, args = tree.children
        parts = tuple(self._name(t) for t in ref.children)
        built_args = None
        if args is not None:
            built_args = tuple(self.expr(a, depth + 1) for a in args.children if a is not None)
        return s.Call(parts, built_args, self._loc(tree))

    def expr(self, node: Tree | Token, depth: int) -> s.Expr:
        if depth > MAX_NESTING:
            raise _TooDeep(self._loc(node))
        if isinstance(node, Token):
            return self.qty(node)
        if node.data == "qty":
            return self.qty(node.children[0])
        if node.data == "call":
            return self.call(node, depth)
        raise AssertionError(f"unexpected expression node {node.data}")

    def cond(self, node: Tree | Token, depth: int = 0) -> s.Cond:
        if depth > MAX_NESTING:
            raise _TooDeep(self._loc(node))
        if isinstance(node, Token):
            return self.qty(node)
        kind = node.data
        if kind == "and_":
            return s.AndCond(tuple(self.cond(c, depth + 1) for c in node.children), self._loc(node))
        if kind == "or_":
            return s.OrCond(tuple(self.cond(c, depth + 1) for c in node.children), self._loc(node))
        if kind == "negation":
            return s.NotCond(self.cond(node.children[0], depth + 1), self._loc(node))
        if kind in ("barrier", "any_barrier"):
            _all, roles, arg = node.children
            names = tuple(self._name(t) for t in roles.children) if roles is not None else None
            quant = "all" if kind == "barrier" else "any"
            return s.BarrierCond(names, self.cond(arg, depth + 1), self._loc(node), quant)
        if kind == "true":
            return s.BoolLit(True, self._loc(node))
        if kind == "false":
            return s.BoolLit(False, self._loc(node))
        if kind == "comparison":
            left, op, right = node.children
            return s.Comparison(
                self.expr(left, depth + 1), str(op), self.expr(right, depth + 1), self._loc(node)
            )
        if kind in ("call", "qty"):
            return self.expr(node, depth)
        raise AssertionError(f"unexpected condition node {kind}")

    # ------------------------------------------------------------- behaviour
    def behaviour(self, tree: Tree) -> s.BehaviourSyn:
        name_tok, ext, *members = tree.children
        fields: dict[str, Any] = {}  # section -> its syntax, as BehaviourSyn takes it
        repeated: list[tuple[str, Location]] = []

        sections: list[tuple[str, Location]] = []

        def put(key: str, value: object, loc: Location) -> None:
            sections.append((key, loc))
            if key in fields:
                # reported here, not when lowering, so that 'relbeh fmt' (which only
                # builds) refuses the file instead of dropping the second copy
                repeated.append((key, loc))
                self.diags.append(
                    error("RB120", f"section '{key}' is written twice", self.file, loc)
                )
                return
            fields[key] = value

        for m in members:
            loc = self._loc(m)
            kind = m.data
            if kind == "doc":
                put("doc", _string(m.children[0]), loc)
            elif kind == "roles":
                put("roles", tuple(self._name(d.children[0]) for d in m.children), loc)
                fields.setdefault("roles_loc", loc)
                fields.setdefault("sets", set_decls(self.file, self._name, self._loc, m))
            elif kind == "initiator":
                put("initiator", self._name(m.children[0]), loc)
            elif kind == "tiebreak":
                put("tiebreak", self._name(m.children[0]), loc)
            elif kind == "params":
                put("params", tuple(self.param(p) for p in m.children), loc)
            elif kind == "setup":
                put("setup", tuple(self.setup_rule(r) for r in m.children), loc)
            elif kind == "loop":
                put("loop", tuple(self.state_decl(d) for d in m.children), loc)
            elif kind == "switch":
                put("switch", tuple(self.switch_rule(r) for r in m.children), loc)
            elif kind == "table":
                put("table", self.table(m), loc)
        base = self._name(ext.children[0]) if ext is not None else None
        return s.BehaviourSyn(
            name=self._name(name_tok),
            base=base,
            loc=self._loc(tree),
            repeated=tuple(repeated),
            sections=tuple(sections),
            **fields,
        )

    def param(self, tree: Tree) -> s.Param:
        ref, value = tree.children
        key = s.Call(tuple(self._name(t) for t in ref.children), None, self._loc(ref))
        return s.Param(key, self.qty(value), self._loc(tree))

    def setup_rule(self, tree: Tree) -> s.SetupRuleSyn:
        kind, to, cond = tree.children
        return s.SetupRuleSyn(
            str(kind),
            self._name(to.children[0]) if to is not None else None,
            self.cond(cond),
            self._loc(tree),
        )

    def state_decl(self, tree: Tree) -> s.StateDecl:
        names, again, preds = tree.children
        return s.StateDecl(
            tuple(self._name(t) for t in names.children),
            tuple(self._name(t) for t in preds.children),
            self._loc(tree),
            again=again is not None,
        )

    def switch_rule(self, tree: Tree) -> s.SwitchRuleSyn:
        target, sources, prio, cond = tree.children
        srcs: tuple[s.Name, ...] | None = None
        star = None
        if sources is not None:
            toks = sources.children
            if len(toks) == 1 and toks[0].type == "STAR":
                star = self._loc(toks[0])
                srcs = ()
            else:
                srcs = tuple(self._name(t) for t in toks)
        return s.SwitchRuleSyn(
            self._name(target),
            srcs,
            star,
            self.cond(cond),
            self._loc(tree),
            priority=self.qty(prio.children[0]) if prio is not None else None,
        )

    def table(self, tree: Tree) -> s.TableSyn:
        header, *rows = tree.children
        built_rows = []
        for row in rows:
            role, *cells = row.children
            built_cells: list[s.Cell] = []
            for c in cells:
                if isinstance(c, Token):  # NONE
                    built_cells.append(s.NoneCell(self._loc(c)))
                elif c.data == "nested":
                    built_cells.append(self.nested(c))
                else:
                    built_cells.append(self.call(c, 0))
            built_rows.append(s.TableRow(self._name(role), tuple(built_cells), self._loc(row)))
        return s.TableSyn(
            tuple(self._name(t) for t in header.children), tuple(built_rows), self._loc(tree)
        )

    def nested(self, tree: Tree) -> s.NestedCell:
        _kw, name, *binds = tree.children
        return s.NestedCell(
            self._name(name),
            tuple(
                s.Binding(self._name(b.children[0]), self._name(b.children[1]))
                for b in binds
                if b is not None
            ),
            self._loc(tree),
        )

    # ------------------------------------------------------------- others
    def policy(self, tree: Tree) -> s.PolicySyn:
        role, *entries = tree.children
        built = []
        for e in entries:
            call, cond = e.children
            built.append(
                s.PolicyEntrySyn(
                    self.call(call, 0), self.cond(cond) if cond is not None else None, self._loc(e)
                )
            )
        return s.PolicySyn(self._name(role), tuple(built), self._loc(tree))

    def organisation(self, tree: Tree) -> s.OrganisationSyn:
        choices = []
        for c in tree.children:
            role, cond = c.children
            choices.append(
                s.RoleChoiceSyn(
                    self._name(role), self.cond(cond) if cond is not None else None, self._loc(c)
                )
            )
        return s.OrganisationSyn(tuple(choices), self._loc(tree))

    def vocabulary(self, tree: Tree) -> s.VocabularySyn:
        name, ext, *members = tree.children
        return s.VocabularySyn(
            self._name(name),
            self._name(ext.children[0]) if ext is not None else None,
            tuple(self.vmember(m) for m in members),
            self._loc(tree),
        )

    def _param_decls(self, node: Tree | None) -> tuple[s.ParamDecl, ...] | None:
        if node is None:
            return None
        out = []
        for p in node.children:
            if p is None:
                continue
            n, t = p.children
            out.append(s.ParamDecl(self._name(n), self._name(t), self._loc(p)))
        return tuple(out)

    def vmember(self, m: Tree) -> s.VocabMember:
        loc = self._loc(m)
        kind = m.data[2:]
        ch = m.children
        if kind == "player_roles":
            return s.VocabMember(kind, tuple(self._name(t) for t in ch), loc)
        if kind == "symbol":
            return s.VocabMember(kind, (self._name(ch[0]),), loc, value=self.call(ch[1], 0))
        if kind == "predicate":
            name, params, body, exclusive, doc = ch
            reads = definition = None
            if body is not None and body.data == "v_reads":
                ref = body.children[0]
                reads = s.Call(tuple(self._name(t) for t in ref.children), None, self._loc(ref))
            elif body is not None:
                definition = self.cond(body.children[0])
            return s.VocabMember(
                kind,
                (self._name(name),),
                loc,
                params=self._param_decls(params),
                reads=reads,
                definition=definition,
                exclusive=exclusive is not None,
                doc=_string(doc) if doc is not None else None,
            )
        if kind == "quantity":
            name, typ, ref, doc = ch
            reads = s.Call(tuple(self._name(t) for t in ref.children), None, self._loc(ref))
            return s.VocabMember(
                kind,
                (self._name(name),),
                loc,
                type=self._name(typ),
                reads=reads,
                doc=_string(doc) if doc is not None else None,
            )
        if kind == "heuristic":
            name, typ, doc = ch
            return s.VocabMember(
                kind,
                (self._name(name),),
                loc,
                type=self._name(typ),
                doc=_string(doc) if doc is not None else None,
            )
        if kind == "primitive":
            name, params, passive, doc = ch
            return s.VocabMember(
                kind,
                (self._name(name),),
                loc,
                params=self._param_decls(params),
                passive=passive is not None,
                doc=_string(doc) if doc is not None else None,
            )
        raise AssertionError(kind)

    def build_file(self, tree: Tree, path: str, comments: tuple[s.Comment, ...]) -> s.FileSyn:
        items: list[s.Item] = []
        for node in tree.children:
            kind = node.data
            try:
                if kind == "import_":
                    items.append(s.ImportSyn(_string(node.children[0]), self._loc(node)))
                elif kind == "use":
                    items.append(s.UseSyn(self._name(node.children[0]), self._loc(node)))
                elif kind == "behaviour":
                    items.append(self.behaviour(node))
                elif kind == "vocabulary":
                    items.append(self.vocabulary(node))
                elif kind == "organisation":
                    items.append(self.organisation(node))
                elif kind == "policy":
                    items.append(self.policy(node))
            except _TooDeep as deep:
                self.diags.append(
                    error(
                        "RB005",
                        f"condition nested deeper than {MAX_NESTING} levels",
                        self.file,
                        deep.loc,
                        "help: split the condition into named predicates",
                    )
                )
        return s.FileSyn(path, tuple(items), comments)


def build(
    tree: Tree, path: str, comments: tuple[s.Comment, ...] = ()
) -> tuple[s.FileSyn, list[Diagnostic]]:
    """Build the syntax tree of one parsed file."""
    b = _Builder(path)
    result = b.build_file(tree, path, comments)
    return result, b.diags


def numbers_out_of_range(syn: s.FileSyn) -> list[Diagnostic]:
    """RB153 for each number larger than :data:`~relbeh_dsl.units.MAX_LITERAL` as
    written, or one that reads as infinity (``1e400``): the IR holds only finite,
    bounded numbers. A check of values, not of structure: ``fmt`` formats such a file."""
    out = []
    stack: list[object] = [syn]
    while stack:
        node = stack.pop()
        if isinstance(node, s.Qty):
            if not abs(node.value) <= MAX_LITERAL:  # NaN too
                limit = f"{MAX_LITERAL:.0e}".replace("e+0", "e")
                out.append(
                    error(
                        "RB153",
                        f"the number '{node.text}' is out of range: a number may be at most "
                        f"{limit} in size as written",
                        syn.path,
                        node.loc,
                        "help: write it in a larger unit, or use a smaller value",
                    )
                )
        elif isinstance(node, Frozen):
            stack.extend(getattr(node, f) for f in node.field_names)
        elif isinstance(node, tuple):
            stack.extend(node)
    return out
