"""Drawings of a commitment (like thesis Figs 4.1 and 6.1-6.3) in DOT and Mermaid.

One node per commitment state, clustered by phase (setup, loop, end); one edge per
switch rule source, labelled with the rule's roles and the primitives each role runs;
parallel alternatives drawn side by side. Output is deterministic.
"""

from __future__ import annotations

from relbeh_dsl import ir
from relbeh_dsl.check import firing_roles


def _cell_label(c: ir.Commitment, state: str) -> str:
    parts = []
    for role in c.roles:
        call = c.cell(role, state)
        parts.append(f"{role}: {_call(call)}")
    return "\\n".join(parts)


def _call(call: ir.PrimitiveCall | None) -> str:
    if call is None:
        return "—"
    if not call.args:
        return call.name
    return f"{call.name}({', '.join(_value(a) for a in call.args)})"


def _value(v: object) -> str:
    if isinstance(v, ir.PointLiteral):
        return f"({v.x:g}, {v.y:g})"
    if isinstance(v, ir.Number):
        return f"{v.value:g}"
    return getattr(v, "name", type(v).__name__)


def _edges(c: ir.Commitment) -> list[tuple[str, str, str]]:
    edges = [(ir.REQUEST, ir.ACCEPT, c.initiator + " requests")]
    for r in c.rules:
        for src in r.sources:
            roles = firing_roles(c, r, src)
            edges.append((src, r.target, "/".join(roles) if roles else "never"))
    # several 'failed from *' edges are drawn once per source; keep order stable
    seen, out = set(), []
    for e in edges:
        if e not in seen:
            seen.add(e)
            out.append(e)
    return out


def to_dot(c: ir.Commitment) -> str:
    lines = [
        f'digraph "{c.name}" {{',
        "  rankdir=LR;",
        '  node [shape=box, style=rounded, fontname="Helvetica"];',
        '  edge [fontname="Helvetica", fontsize=10];',
    ]
    for phase in ir.Phase:
        states = [st for st in c.states if st.phase is phase]
        lines.append(f"  subgraph cluster_{phase.value} {{")
        lines.append(f'    label="{phase.value}"; style=dashed;')
        for st in states:
            if phase is ir.Phase.LOOP:
                label = f"{st.name}\\n{_cell_label(c, st.name)}"
                lines.append(f'    "{st.name}" [label="{label}"];')
            else:
                shape = "doublecircle" if phase is ir.Phase.END else "ellipse"
                lines.append(f'    "{st.name}" [shape={shape}];')
        lines.append("  }")
    for st in c.states:
        if st.alternatives:
            group = sorted([st.name, *st.alternatives])
            if st.name == group[0]:
                lines.append("  { rank=same; " + " ".join(f'"{n}";' for n in group) + " }")
    for src, dst, label in _edges(c):
        style = ", style=dashed" if dst == ir.FAILED else ""
        lines.append(f'  "{src}" -> "{dst}" [label="{label}"{style}];')
    lines.append("}")
    return "\n".join(lines) + "\n"


def to_mermaid(c: ir.Commitment) -> str:
    lines = ["stateDiagram-v2", f"    %% commitment {c.name}"]
    for st in c.states:
        if st.phase is ir.Phase.LOOP:
            cells = _cell_label(c, st.name).replace("\\n", "<br/>")
            lines.append(f'    state "{st.name}<br/>{cells}" as {st.name}')
    lines.append(f"    [*] --> {ir.REQUEST}")
    for src, dst, label in _edges(c):
        lines.append(f"    {src} --> {dst} : {label}")
    lines.append(f"    {ir.DONE} --> [*]")
    lines.append(f"    {ir.FAILED} --> [*]")
    return "\n".join(lines) + "\n"
