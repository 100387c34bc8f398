"""A self-contained HTML replay of one run: scrub tick by tick with a slider.

One file, no network: the frames (robots' true poses, the ball, each robot's
commitment, role, state and primitive) are embedded as JSON and drawn on a canvas by
the drawing code the live view uses too (``assets/field.js``). Ball events and
interception points are overlaid; a timeline shows each robot's states.

Every name in the page comes from a user file, so: the data sits in a
``<script type="application/json">`` block with ``<``, ``>`` and ``&`` written as
``\\u003c``..., the script puts names in the page with ``textContent`` only, and the
template's placeholders are filled in one pass (a name that looks like a placeholder
stays a name).
"""

from __future__ import annotations

import base64
import hashlib
import html
import json
import re
from importlib import resources
from typing import Any

_PAGE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>relbeh replay: __TITLE__</title>
<meta http-equiv="Content-Security-Policy" content="default-src 'none'; script-src '__HASH__'; style-src 'unsafe-inline'; img-src 'none'">
<style>
body{font-family:system-ui,sans-serif;margin:12px;background:#fafafa}
#bar{display:flex;gap:8px;align-items:center;margin:6px 0}
#t{width:60%}
table{border-collapse:collapse;font-size:13px}td,th{padding:2px 8px;border-bottom:1px solid #ddd;text-align:left}
canvas{border-radius:4px}
</style></head><body>
<h3 id="heading">__TITLE__</h3>
<canvas id="c"></canvas>
<div id="bar"><button id="play">play</button>
<input id="t" type="range" min="0" max="0" value="0" step="1"><span id="clock"></span></div>
<table id="tab"><thead><tr><th>robot</th><th>commitment</th><th>role</th><th>state</th>
<th>primitive</th><th>status</th></tr></thead><tbody></tbody></table>
<canvas id="timeline" width="900" height="40"></canvas>
<div id="ev" style="font-size:13px;margin-top:8px"></div>
<script type="application/json" id="relbeh-data">__DATA__</script>
<script>__SCRIPT__</script></body></html>
"""

_PLACEHOLDER = re.compile(r"__(TITLE|DATA|SCRIPT|HASH)__")
_SCRIPT_UNSAFE = str.maketrans(
    {"<": "\\u003c", ">": "\\u003e", "&": "\\u0026", "\u2028": "\\u2028", "\u2029": "\\u2029"}
)


def asset(name: str) -> str:
    """The text of a file shipped in ``relbeh_cli/render/assets`` (JS, HTML, CSS)."""
    return resources.files("relbeh_cli.render").joinpath("assets", name).read_text("utf-8")


def script_json(data: Any) -> str:
    """``data`` as JSON that is safe inside a ``<script>`` element: no ``<``, ``>`` or
    ``&`` (written as ``\\u003c``...; they can only occur inside JSON strings), no NaN."""
    return json.dumps(data, separators=(",", ":"), allow_nan=False).translate(_SCRIPT_UNSAFE)


def script_hash(script: str) -> str:
    """The Content-Security-Policy source that lets exactly this inline script run (and
    no injected one, nor any inline event handler)."""
    digest = hashlib.sha256(script.encode("utf-8")).digest()
    return "sha256-" + base64.b64encode(digest).decode("ascii")


def fill(template: str, values: dict[str, str]) -> str:
    """Replace every ``__NAME__`` placeholder of ``template`` in one pass, so text put in
    by one placeholder is never read as another."""
    return _PLACEHOLDER.sub(lambda m: values[m.group(1)], template)


def replay_html(result: Any, pixels_per_metre: int = 70) -> str:
    """The replay page of a run recorded with ``record=True``."""
    world = result.world
    if world is None or not result.frames:
        raise ValueError("a replay needs a run recorded with record=True")
    data = {
        **field_meta(world),
        "title": f"{result.scenario} (seed {result.seed})",
        "scale": pixels_per_metre,
        "period": round(result.frames[1]["t"] - result.frames[0]["t"], 4)
        if len(result.frames) > 1
        else 0.1,
        "frames": result.frames,
        "events": result.events,
        "intercepts": [
            [round(p.t, 3), p.robot, round(p.x, 3), round(p.y, 3)] for p in world.intercepts
        ],
    }
    script = asset("field.js") + "\n" + asset("replay.js")
    return fill(
        _PAGE,
        {
            "TITLE": html.escape(data["title"]),
            "DATA": script_json(data),
            "SCRIPT": script,
            "HASH": script_hash(script),
        },
    )


def field_meta(world: Any) -> dict[str, Any]:
    """What the drawing code needs to know of a field world: its geometry, robot ids and
    the robot and ball radii."""
    g = world.geometry
    return {
        "field": {
            "length": g.length,
            "width": g.width,
            "margin": g.wall_margin,
            "goal_width": g.goal_width,
            "goal_depth": g.goal_depth,
        },
        "robots": list(world.robot_ids),
        "robot_radius": world.physics_config.robot.radius,
        "ball_radius": world.physics_config.ball.radius,
    }
