"""A matplotlib plot of one run, in the manner of thesis Figs 8.1-8.3.

The field with its goals; each robot's true path (start marked, heading arrow at the
end); the ball's true path and the ball as each robot observed it (dots); the
interception points the intercepting robots computed (crosses); kicks, captures and
bumps marked where they happened.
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
_MARKS = {
    "kicked": ("*", "K"),
    "captured": ("o", "C"),
    "bumped": ("s", "B"),
    "lost": ("v", "L"),
    "out": ("x", "out"),
    "goal": ("P", "goal"),
}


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
    fig, ax = plt.subplots(figsize=(9, 4.5 * g.width / 4.5 * 9 / g.length + 0.8))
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
        ax.plot(xs, ys, color=c, lw=2, label=f"{rid} ({world.player_role(rid)})")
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
                label=f"{rid} interception points",
            )
    for e in result.events:
        marker, text = _MARKS.get(e["kind"], ("d", e["kind"]))
        ax.plot([e["x"]], [e["y"]], marker=marker, color="k", ms=8, mfc="gold")
        ax.annotate(text, (e["x"], e["y"]), xytext=(4, 4), textcoords="offset points", fontsize=8)
        if e["kind"] == "kicked" and "target" in e:
            tx, ty = e["target"]
            ax.plot([tx], [ty], marker="+", color="k", ms=12)
    m = g.wall_margin
    ax.set_xlim(-g.length / 2 - m, g.length / 2 + m)
    ax.set_ylim(-g.width / 2 - m, g.width / 2 + m)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m), towards the opponent goal")
    ax.set_ylabel("y (m)")
    ax.set_title(f"{result.scenario}  seed {result.seed}  t = {result.t_end:.1f} s")
    ax.legend(loc="upper left", fontsize=7, framealpha=0.8)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, metadata={"Software": None})
    plt.close(fig)
    return buf.getvalue()
