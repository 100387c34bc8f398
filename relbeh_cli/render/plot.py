"""A matplotlib plot of one run, in the manner of thesis Figs 8.1-8.3.

The field with its goals; each robot's true path (start marked, heading arrow at the
end); the ball's true path and the ball as each robot observed it (dots); the
interception points the intercepting robots computed (crosses); kicks, captures and
bumps marked where they happened. The legend names every kind of marker on the plot.

User strings (robot ids, the scenario's name) are shown literally: a ``$`` would
otherwise start matplotlib's mathtext, which fails on ``$\\frac{$``.
"""

from __future__ import annotations

import io
from typing import Any

_COLOURS = (
    "tab:blue",
    "tab:red",
    "tab:green",
    "tab:purple",
    "tab:orange",
    "tab:brown",
    "tab:pink",
    "tab:olive",
)
#: ball event -> (marker, annotation, what the legend says)
_MARKS = {
    "kicked": ("*", "K", "K: ball kicked"),
    "captured": ("o", "C", "C: ball captured"),
    "bumped": ("s", "B", "B: robot bumped the ball"),
    "lost": ("v", "L", "L: ball lost"),
    "out": ("x", "out", "out: ball left the field"),
    "goal": ("P", "goal", "goal: ball in a goal"),
}

#: the tallest figure drawn, in inches (a very narrow, long field must not ask
#: matplotlib for a figure it cannot allocate)
_MAX_HEIGHT = 9.0


def literal(text: str) -> str:
    """``text`` as matplotlib shows it verbatim (no mathtext between ``$`` signs)."""
    return str(text).replace("$", r"\$")


def plot_png(result: Any, dpi: int = 110) -> bytes:
    """PNG bytes of the run's plot (``result`` must come from ``record=True``)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    world = result.world
    if world is None:
        raise ValueError("plotting needs a run recorded with record=True")
    g = world.geometry
    from matplotlib.lines import Line2D

    height = min(max(9 * g.width / g.length, 1.5), _MAX_HEIGHT) + 0.8
    fig, ax = plt.subplots(figsize=(9, height))
    ax.add_patch(
        Rectangle((-g.length / 2, -g.width / 2), g.length, g.width, fill=False, lw=1.5, color="0.3")
    )
    ax.plot([0, 0], [-g.width / 2, g.width / 2], color="0.7", lw=1)
    for s in (-1, 1):
        ax.add_patch(
            Rectangle(
                (s * g.length / 2 if s > 0 else -g.length / 2 - g.goal_depth, -g.goal_width / 2),
                g.goal_depth,
                g.goal_width,
                fill=True,
                alpha=0.15,
                color="0.3",
            )
        )
    ball = [f["ball"] for f in result.frames]
    if ball:
        ax.plot(
            [b[0] for b in ball],
            [b[1] for b in ball],
            color="0.2",
            lw=1,
            ls="--",
            label="ball (true)",
        )
    for i, rid in enumerate(world.robot_ids):
        c = _COLOURS[i % len(_COLOURS)]
        path = world.paths[rid]
        xs, ys = [p[1] for p in path], [p[2] for p in path]
        ax.plot(xs, ys, color=c, lw=2, label=literal(f"{rid} ({world.player_role(rid)})"))
        ax.plot(xs[:1], ys[:1], marker="o", color=c, ms=7, mfc="white")
        if path:
            import math

            _, x, y, h = path[-1]
            ax.annotate(
                "",
                xy=(x + 0.3 * math.cos(h), y + 0.3 * math.sin(h)),
                xytext=(x, y),
                arrowprops={"arrowstyle": "->", "color": c, "lw": 1.5},
            )
        seen = world.sensors[rid].observed or []
        if seen:
            ax.scatter([s[1] for s in seen], [s[2] for s in seen], s=4, color=c, alpha=0.35)
        pts = [p for p in world.intercepts if p.robot == rid]
        if pts:
            ax.scatter(
                [p.x for p in pts],
                [p.y for p in pts],
                marker="x",
                s=14,
                color=c,
                alpha=0.7,
                label=literal(f"{rid} interception points"),
            )
    keys = [  # the markers every robot shares, in the robot's colour on the plot
        Line2D([], [], marker="o", color="0.3", ms=7, mfc="white", ls="none", label="start"),
        Line2D(
            [],
            [],
            marker=r"$\rightarrow$",
            color="0.3",
            ms=10,
            ls="none",
            label="heading at the end",
        ),
        Line2D([], [], marker=".", color="0.3", alpha=0.5, ls="none", label="ball as observed"),
        Rectangle((0, 0), 1, 1, color="0.3", alpha=0.15, label="goals"),
    ]
    shown: dict[str, str] = {}
    for e in result.events:
        marker, text, meaning = _MARKS.get(e["kind"], ("d", e["kind"], f"{e['kind']}: ball event"))
        ax.plot([e["x"]], [e["y"]], marker=marker, color="k", ms=8, mfc="gold")
        ax.annotate(
            literal(text), (e["x"], e["y"]), xytext=(4, 4), textcoords="offset points", fontsize=8
        )
        shown.setdefault(meaning, marker)
        if e["kind"] == "kicked" and "target" in e:
            tx, ty = e["target"]
            ax.plot([tx], [ty], marker="+", color="k", ms=12)
            shown.setdefault("+: the kick's target", "+")
    for meaning, marker in shown.items():
        face = "none" if marker == "+" else "gold"
        keys.append(
            Line2D(
                [], [], marker=marker, color="k", ms=7, mfc=face, ls="none", label=literal(meaning)
            )
        )
    m = g.wall_margin
    ax.set_xlim(-g.length / 2 - m, g.length / 2 + m)
    ax.set_ylim(-g.width / 2 - m, g.width / 2 + m)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m), towards the opponent goal")
    ax.set_ylabel("y (m)")
    ax.set_title(literal(f"{result.scenario}  seed {result.seed}  t = {result.t_end:.1f} s"))
    handles, _ = ax.get_legend_handles_labels()
    ax.legend(
        handles=[*handles, *keys],
        loc="upper left",
        bbox_to_anchor=(1.01, 1.0),
        fontsize=7,
        framealpha=0.8,
    )
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, metadata={"Software": None})
    plt.close(fig)
    return buf.getvalue()
