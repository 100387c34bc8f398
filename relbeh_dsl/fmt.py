"""``relbeh fmt``: the canonical layout of a ``.rb`` file, comments kept.

The syntax tree is printed back with two-space indentation, one blank line between
sections, minimal parentheses (``or`` < ``and`` < ``not``), and the lookup table
aligned in columns. Comments are re-attached by source line: a comment on a line of
its own goes before the construct that followed it, a trailing comment stays at the end
of its construct's line. Formatting is idempotent: ``fmt(fmt(x)) == fmt(x)``.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass

from relbeh_dsl import syntax as s

TYPE_CHECKING = False  # typing is not imported at run time: it costs a cold start
if TYPE_CHECKING:
    from collections.abc import Callable
    from typing import Any

INDENT = "  "


@dataclass
class _Line:
    text: str
    src: int  # source line of the construct (0: synthetic, e.g. a blank line)
    depth: int


# ------------------------------------------------------------------ conditions

_PREC = {s.OrCond: 1, s.AndCond: 2, s.NotCond: 3, s.BarrierCond: 3}


def expr(e: s.Expr) -> str:
    if isinstance(e, s.Qty):
        return e.text
    text = e.dotted
    if e.args is not None:
        text += "(" + ", ".join(expr(a) for a in e.args) + ")"
    return text


def cond(c: s.Cond, parent: int = 0) -> str:
    prec = _PREC.get(type(c), 4)
    if isinstance(c, s.OrCond):
        text = " or ".join(cond(a, prec) for a in c.args)
    elif isinstance(c, s.AndCond):
        text = " and ".join(cond(a, prec) for a in c.args)
    elif isinstance(c, s.NotCond):
        text = "not " + cond(c.arg, prec)
    elif isinstance(c, s.BarrierCond):
        roles = "[" + ", ".join(r.text for r in c.roles) + "]" if c.roles is not None else ""
        text = f"{c.quantifier}{roles} " + cond(c.arg, prec)
    elif isinstance(c, s.BoolLit):
        text = "true" if c.value else "false"
    elif isinstance(c, s.Comparison):
        text = f"{expr(c.left)} {c.op} {expr(c.right)}"
    else:
        text = expr(c)
    # grouping the author wrote between and/or is kept ('a or (b and c)' reads better
    # than relying on precedence); anything binding looser than its parent needs it
    needs = prec < parent or (prec < 3 and parent in (1, 2))
    return f"({text})" if needs else text


def _set_size(d: s.SetDecl) -> str:
    """``[2]`` / ``[1..3]``: a role set's bounds in canonical form."""
    return f"[{d.low}]" if d.low == d.high else f"[{d.low}..{d.high}]"


def _cell(c: s.Cell) -> str:
    if isinstance(c, s.NestedCell):
        binds = ", ".join(f"{b.inner.text} = {b.outer.text}" for b in c.bindings)
        return f"commit {c.commitment.text}({binds})"
    return "none" if isinstance(c, s.NoneCell) else expr(c)


# ------------------------------------------------------------------ items


class _Printer:
    def __init__(self) -> None:
        self.lines: list[_Line] = []

    def emit(self, text: str, src: int, depth: int) -> None:
        self.lines.append(_Line(text, src, depth))

    def blank(self) -> None:
        if self.lines and self.lines[-1].text != "" and not self.lines[-1].text.endswith("{"):
            self.lines.append(_Line("", 0, 0))

    def block(self, header: str, src: int, end: int, depth: int, body) -> None:
        self.emit(header + " {", src, depth)
        body()
        self.emit("}", end, depth)

    def behaviour(self, b: s.BehaviourSyn) -> None:
        header = f"behaviour {b.name.text}" + (f" extends {b.base.text}" if b.base else "")

        def body() -> None:
            d = 1
            head = []
            if b.doc is not None:
                head.append(("doc " + _quote(b.doc), b.name.loc.line))
            if b.roles is not None:
                sizes = {d.name.text: _set_size(d) for d in b.sets}
                names = ", ".join(r.text + sizes.get(r.text, "") for r in b.roles)
                head.append(("roles " + names, b.roles[0].loc.line))
            if b.initiator is not None:
                head.append((f"initiator {b.initiator.text}", b.initiator.loc.line))
            for text, line in head:
                self.emit(text, line, d)
            # (section, its items, how one item is shown: text and where it stands)
            sections: list[tuple[str, tuple[Any, ...], Callable[[Any], tuple[str, Any]]]] = []
            if b.params is not None:
                sections.append(
                    ("params", b.params, lambda p: (f"{p.key.dotted} = {p.value.text}", p.loc))
                )
            if b.setup is not None:
                sections.append(
                    (
                        "setup",
                        b.setup,
                        lambda r: (
                            r.kind + (f" to {r.to.text}" if r.to else "") + " when " + cond(r.cond),
                            r.loc,
                        ),
                    )
                )
            if b.loop is not None:
                sections.append(
                    (
                        "loop",
                        b.loop,
                        lambda st: (
                            " | ".join(n.text for n in st.names)
                            + (" again" if st.again else "")
                            + " after "
                            + ", ".join(n.text for n in st.after),
                            st.loc,
                        ),
                    )
                )
            if b.switch is not None:
                sections.append(("switch", b.switch, _switch_line))
            for name, items, show in sections:
                self.blank()
                loc = b.section_loc(name)
                self.emit(f"{name} {{", loc.line if loc else 0, d)
                for it in items:
                    text, iloc = show(it)
                    self.emit(text, iloc.line, d + 1)
                self.emit("}", loc.end_line if loc else 0, d)
            if b.tiebreak is not None:  # how the End phase resolves: next to its rules
                self.blank()
                self.emit(f"tiebreak {b.tiebreak.text}", b.tiebreak.loc.line, d)
            if b.table is not None:
                self.blank()
                self.table(b.table, d)

        self.block(header, b.name.loc.line, b.loc.end_line, 0, body)

    def table(self, t: s.TableSyn, depth: int) -> None:
        rows = [
            (
                "states:",
                [h.text for h in t.header],
                t.header[0].loc.line if t.header else t.loc.line,
            )
        ]
        rows += [(f"{r.role.text}:", [_cell(c) for c in r.cells], r.loc.line) for r in t.rows]
        ncols = max(len(cells) for _, cells, _ in rows)
        label_w = max(len(label) for label, _, _ in rows)
        widths = [0] * ncols
        for _, cells, _ in rows:
            for i, c in enumerate(cells):
                widths[i] = max(widths[i], len(c) + (1 if i < len(cells) - 1 else 0))
        self.emit("table {", t.loc.line, depth)
        for label, cells, line in rows:
            parts = []
            for i, c in enumerate(cells):
                piece = c + ("," if i < len(cells) - 1 else "")
                parts.append(piece.ljust(widths[i]) if i < len(cells) - 1 else piece)
            self.emit(f"{label.ljust(label_w)} " + " ".join(parts), line, depth + 1)
        self.emit("}", t.loc.end_line, depth)

    def policy(self, p: s.PolicySyn) -> None:
        def body() -> None:
            for e in p.entries:
                text = expr(e.call) + (f" when {cond(e.cond)}" if e.cond is not None else "")
                self.emit(text, e.loc.line, 1)

        self.block(f"individual {p.player_role.text}", p.loc.line, p.loc.end_line, 0, body)

    def organisation(self, o: s.OrganisationSyn) -> None:
        def body() -> None:
            for c in o.choices:
                text = c.player_role.text + (f" when {cond(c.cond)}" if c.cond is not None else "")
                self.emit(text, c.loc.line, 1)

        self.block("organisation", o.loc.line, o.loc.end_line, 0, body)

    def vocabulary(self, v: s.VocabularySyn) -> None:
        def body() -> None:
            for m in v.members:
                self.emit(_vmember(m), m.loc.line, 1)

        header = f"vocabulary {v.name.text}" + (f" extends {v.base.text}" if v.base else "")
        self.block(header, v.loc.line, v.loc.end_line, 0, body)


def _switch_line(r: s.SwitchRuleSyn) -> tuple[str, object]:
    text = r.target.text
    if r.star is not None:
        text += " from *"
    elif r.sources:
        text += " from " + ", ".join(n.text for n in r.sources)
    if r.priority is not None:
        text += f" priority {r.priority.text}"
    return text + " when " + cond(r.cond), r.loc


def _quote(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _params(decls: tuple[s.ParamDecl, ...] | None) -> str:
    if decls is None:
        return ""
    return "(" + ", ".join(f"{d.name.text}: {d.type.text}" for d in decls) + ")"


def _vmember(m: s.VocabMember) -> str:
    doc = f" {_quote(m.doc)}" if m.doc is not None else ""
    name = m.names[0].text
    if m.kind == "player_roles":
        return "player_roles " + ", ".join(n.text for n in m.names)
    if m.kind == "symbol":
        assert m.value is not None
        return f"symbol {name} = {expr(m.value)}"
    if m.kind == "predicate":
        body = ""
        if m.reads is not None:
            body = f" reads {m.reads.dotted}"
        elif m.definition is not None:
            body = f" = {cond(m.definition)}"
        excl = " exclusive" if m.exclusive else ""
        return f"predicate {name}{_params(m.params)}{body}{excl}{doc}"
    if m.kind == "quantity":
        assert m.type is not None and m.reads is not None
        return f"quantity {name}: {m.type.text} reads {m.reads.dotted}{doc}"
    if m.kind == "heuristic":
        assert m.type is not None
        return f"heuristic {name}: {m.type.text}{doc}"
    return f"primitive {name}{_params(m.params)}{' passive' if m.passive else ''}{doc}"


# ------------------------------------------------------------------ comments


def _with_comments(
    lines: list[_Line], comments: tuple[s.Comment, ...], source_lines: list[str]
) -> list[str]:
    out_text = [INDENT * ln.depth + ln.text if ln.text else "" for ln in lines]
    before: dict[int, list[str]] = {}
    trailing: dict[int, list[str]] = {}
    tail: list[str] = []
    # Output lines by source line: the printer may emit a construct earlier than it
    # was written (e.g. 'tiebreak' goes with the head), so "the next construct" is
    # searched in source order, not output order.
    order = sorted((ln.src, i) for i, ln in enumerate(lines) if ln.src > 0)
    srcs = [src for src, _ in order]
    for c in comments:
        src = source_lines[c.line - 1] if 0 < c.line <= len(source_lines) else ""
        is_trailing = src[: c.column - 1].strip() != ""
        k = bisect.bisect_right(srcs, c.line)  # order[k]: first construct after the comment
        if is_trailing:
            idx = order[k - 1][1] if k > 0 else None  # the construct the comment ends
            if idx is not None:
                trailing.setdefault(idx, []).append(c.text)
                continue
        idx = order[k][1] if k < len(order) else None
        if idx is None:
            tail.append(c.text)
        else:
            before.setdefault(idx, []).append(c.text)
            if c.line < len(source_lines) and not source_lines[c.line].strip():
                before[idx].append("")  # the author's blank line after this comment
    result: list[str] = []
    for i, text in enumerate(out_text):
        if i in before:
            ln = lines[i]
            depth = ln.depth + (1 if ln.text == "}" else 0)
            # a comment group directly before a block keeps one blank line above it
            for ctext in before[i]:
                result.append(INDENT * depth + ctext if ctext else "")
        if i in trailing:
            text = text + "  " + " ".join(trailing[i])
        result.append(text)
    if tail:
        if result and result[-1] != "":
            result.append("")
        result += tail
    return result


def format_file(syn: s.FileSyn, source: str) -> str:
    """The canonical text of a parsed file (``source`` locates its comments)."""
    p = _Printer()
    kinds = (s.ImportSyn, s.UseSyn)
    for i, item in enumerate(syn.items):
        prev = syn.items[i - 1] if i else None
        if prev is not None and not (isinstance(item, kinds) and isinstance(prev, kinds)):
            p.blank()
        if isinstance(item, s.ImportSyn):
            p.emit(f"import {_quote(item.path)}", item.loc.line, 0)
        elif isinstance(item, s.UseSyn):
            p.emit(f"use {item.name.text}", item.loc.line, 0)
        elif isinstance(item, s.BehaviourSyn):
            p.behaviour(item)
        elif isinstance(item, s.PolicySyn):
            p.policy(item)
        elif isinstance(item, s.OrganisationSyn):
            p.organisation(item)
        elif isinstance(item, s.VocabularySyn):
            p.vocabulary(item)
    lines = _with_comments(p.lines, syn.comments, source.split("\n"))
    # a blank line between a comment block and the item above it, as authors write it
    final: list[str] = []
    for ln in lines:
        if (
            ln.lstrip().startswith("#")
            and final
            and final[-1].strip() == "}"
            and not ln.startswith(INDENT)
        ):
            final.append("")
        final.append(ln)
    text = "\n".join(final).rstrip("\n") + "\n"
    return text
