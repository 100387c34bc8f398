"""A state timeline: one lane per robot, its commitment states and primitives over time.

For worlds with no field to draw (scripted and plug-in worlds) this is the picture of a
run; it works for field runs too. Built from :attr:`runtime.running.RunResult.changes`
(the (t, commitment, state, primitive) of every change), so it needs no recording.
:func:`timeline_png` draws it with matplotlib; :func:`timeline_html` is a self-contained
page with the same lanes as SVG and a slider that names every robot's state at a time.
"""

from __future__ import annotations

import html
import io
import json
from typing import Any

_COLOURS = (
    "#4e79a7",
    "#f28e2b",
    "#59a14f",
    "#e15759",
    "#76b7b2",
    "#edc948",
    "#b07aa1",
    "#ff9da7",
    "#9c755f",
    "#bab0ac",
)


def spans(result: Any) -> dict[str, list[tuple[float, float, str, str]]]:
    """Per robot: ``(start, end, state label, primitive)`` spans covering the run,
    the state label ``commitment.state`` (``-`` outside a commitment)."""
    out: dict[str, list[tuple[float, float, str, str]]] = {}
    t_end = float(result.t_end)
    for rid, changes in result.changes.items():
        lane = []
        for i, (t, commitment, state, primitive) in enumerate(changes):
            end = changes[i + 1][0] if i + 1 < len(changes) else t_end
            label = f"{commitment}.{state}" if commitment else "-"
            lane.append((float(t), float(end), label, primitive or "-"))
        out[rid] = lane
    return out


def _colour_of(labels: list[str]) -> dict[str, str]:
    return {s: _COLOURS[i % len(_COLOURS)] for i, s in enumerate(labels)}


def timeline_png(result: Any, dpi: int = 110) -> bytes:
    """PNG bytes: per robot a lane of coloured state spans, primitives written inside,
    commitment ends marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    lanes = spans(result)
    labels = sorted({s for lane in lanes.values() for _, _, s, _ in lane})
    colour = _colour_of(labels)
    n = max(1, len(lanes))
    fig, ax = plt.subplots(figsize=(11, 1.4 + 0.8 * n))
    for row, (rid, lane) in enumerate(lanes.items()):
        y = n - 1 - row
        for t0, t1, state, prim in lane:
            ax.barh(y, max(t1 - t0, 1e-3), left=t0, height=0.6, color=colour[state], ec="white")
            if t1 - t0 > 0.04 * max(result.t_end, 1e-9):
                ax.text((t0 + t1) / 2, y, prim, ha="center", va="center", fontsize=7)
        for e in result.ends:
            if e["robot"] == rid:
                ax.plot([e["t"]], [y + 0.38], marker="v", color="black", ms=6)
                ax.text(e["t"], y + 0.42, f"{e['outcome']} ({e['reason']})", fontsize=7)
    ax.set_yticks(range(n))
    ax.set_yticklabels(list(lanes)[::-1])
    ax.set_xlabel("time (s)")
    ax.set_xlim(0, max(result.t_end, 1e-3))
    ax.set_title(f"{result.scenario} (seed {result.seed}): commitment states and primitives")
    ax.legend(
        handles=[Patch(color=colour[s], label=s) for s in labels],
        loc="upper left",
        bbox_to_anchor=(1.01, 1.0),
        fontsize=8,
        frameon=False,
    )
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    plt.close(fig)
    return buf.getvalue()


def timeline_html(result: Any, width: int = 900) -> str:
    """A self-contained page: the timeline as SVG and a slider naming each robot's
    state and primitive at the chosen time. Every user string is escaped."""
    lanes = spans(result)
    labels = sorted({s for lane in lanes.values() for _, _, s, _ in lane})
    colour = _colour_of(labels)
    t_end = max(float(result.t_end), 1e-3)
    left, lane_h = 120, 28
    scale = (width - left - 10) / t_end
    parts = []
    for row, (rid, lane) in enumerate(lanes.items()):
        y = 10 + row * lane_h
        parts.append(f'<text x="4" y="{y + 17}" font-size="12">{html.escape(rid)}</text>')
        for t0, t1, state, prim in lane:
            x, w = left + t0 * scale, max((t1 - t0) * scale, 0.5)
            tip = html.escape(f"{rid} {t0:.2f}-{t1:.2f} s: {state} / {prim}")
            parts.append(
                f'<rect x="{x:.1f}" y="{y}" width="{w:.1f}" height="{lane_h - 6}" '
                f'fill="{colour[state]}"><title>{tip}</title></rect>'
            )
    height = 20 + len(lanes) * lane_h
    data = {rid: [[t0, t1, s, p] for t0, t1, s, p in lane] for rid, lane in lanes.items()}
    blob = json.dumps(data, separators=(",", ":")).replace("</", "<\\/")
    legend = " ".join(
        f'<span style="background:{colour[s]};padding:0 6px">{html.escape(s)}</span>'
        for s in labels
    )
    title = html.escape(f"{result.scenario} (seed {result.seed})")
    return f"""<!doctype html>
<html><head><meta charset="utf-8"><title>{title}</title></head>
<body style="font-family:sans-serif">
<h3>{title}</h3>
<svg width="{width}" height="{height}" id="lanes">{"".join(parts)}
<line id="cursor" x1="{left}" x2="{left}" y1="0" y2="{height}" stroke="black"/></svg>
<div>{legend}</div>
<p><input type="range" id="t" min="0" max="{t_end}" step="0.01" value="0" style="width:{width}px"></p>
<pre id="now"></pre>
<script>
const lanes = {blob};
const left = {left}, scale = {scale};
const slider = document.getElementById("t"), out = document.getElementById("now");
function show() {{
  const t = parseFloat(slider.value);
  document.getElementById("cursor").setAttribute("x1", left + t * scale);
  document.getElementById("cursor").setAttribute("x2", left + t * scale);
  const lines = ["t = " + t.toFixed(2) + " s"];
  for (const [rid, lane] of Object.entries(lanes)) {{
    const s = lane.find(x => x[0] <= t && t < x[1]) || lane[lane.length - 1];
    lines.push(rid + ": " + (s ? s[2] + " / " + s[3] : "-"));
  }}
  out.textContent = lines.join("\\n");
}}
slider.addEventListener("input", show);
show();
</script>
</body></html>
"""
