"""A self-contained HTML replay of one run: scrub tick by tick with a slider.

One file, no network: the frames (robots' true poses, the ball, each robot's
commitment, role, state and primitive) are embedded as JSON and drawn on a canvas by a
few lines of inline JavaScript. Ball events and interception points are overlaid.
"""

from __future__ import annotations

import html
import json
from typing import Any

_PAGE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>relbeh replay: __TITLE__</title>
<style>
body{font-family:system-ui,sans-serif;margin:12px;background:#fafafa}
#bar{display:flex;gap:8px;align-items:center;margin:6px 0}
#t{width:60%}
table{border-collapse:collapse;font-size:13px}td,th{padding:2px 8px;border-bottom:1px solid #ddd;text-align:left}
canvas{background:#3a7d3a;border-radius:4px}
</style></head><body>
<h3>__TITLE__</h3>
<canvas id="c" width="__W__" height="__H__"></canvas>
<div id="bar"><button id="play">play</button>
<input id="t" type="range" min="0" max="0" value="0" step="1"><span id="clock"></span></div>
<table id="tab"><thead><tr><th>robot</th><th>commitment</th><th>role</th><th>state</th>
<th>primitive</th><th>status</th></tr></thead><tbody></tbody></table>
<div id="ev" style="font-size:13px;margin-top:8px"></div>
<script>
const D = __DATA__;
const cv = document.getElementById('c'), cx = cv.getContext('2d');
const S = __SCALE__, M = D.field.margin, L = D.field.length, W = D.field.width;
const X = x => (x + L / 2 + M) * S, Y = y => (W / 2 + M - y) * S;
const colours = ['#1f77b4','#d62728','#2ca02c','#9467bd','#ff7f0e','#8c564b','#e377c2','#bcbd22'];
const slider = document.getElementById('t');
slider.max = D.frames.length - 1;
function field() {
  cx.fillStyle = '#3a7d3a'; cx.fillRect(0, 0, cv.width, cv.height);
  cx.strokeStyle = '#fff'; cx.lineWidth = 2;
  cx.strokeRect(X(-L / 2), Y(W / 2), L * S, W * S);
  cx.beginPath(); cx.moveTo(X(0), Y(W / 2)); cx.lineTo(X(0), Y(-W / 2)); cx.stroke();
  cx.fillStyle = 'rgba(255,255,255,0.35)';
  const gw = D.field.goal_width, gd = D.field.goal_depth;
  cx.fillRect(X(L / 2), Y(gw / 2), gd * S, gw * S); cx.fillRect(X(-L / 2 - gd), Y(gw / 2), gd * S, gw * S);
}
function draw(k) {
  const f = D.frames[k]; field();
  D.robots.forEach((rid, i) => {
    cx.strokeStyle = colours[i % 8]; cx.lineWidth = 1.5; cx.beginPath();
    for (let j = 0; j <= k; j++) { const r = D.frames[j].robots[i]; j ? cx.lineTo(X(r[1]), Y(r[2])) : cx.moveTo(X(r[1]), Y(r[2])); }
    cx.stroke();
  });
  cx.fillStyle = 'rgba(255,255,0,0.8)';
  D.intercepts.filter(p => p[0] <= f.t).forEach(p => cx.fillRect(X(p[2]) - 2, Y(p[3]) - 2, 4, 4));
  f.robots.forEach((r, i) => {
    const [rid, x, y, h] = r; cx.fillStyle = colours[i % 8];
    cx.beginPath(); cx.arc(X(x), Y(y), D.robot_radius * S, 0, 7); cx.fill();
    cx.strokeStyle = '#fff'; cx.beginPath(); cx.moveTo(X(x), Y(y));
    cx.lineTo(X(x + D.robot_radius * Math.cos(h)), Y(y + D.robot_radius * Math.sin(h))); cx.stroke();
    cx.fillStyle = '#fff'; cx.font = '11px sans-serif'; cx.fillText(rid + (r[6] ? ' ' + r[6] : ''), X(x) + 10, Y(y) - 12);
  });
  cx.fillStyle = '#ff8c00'; cx.beginPath(); cx.arc(X(f.ball[0]), Y(f.ball[1]), Math.max(3, D.ball_radius * S), 0, 7); cx.fill();
  document.getElementById('clock').textContent = 't = ' + f.t.toFixed(2) + ' s' + (f.holder ? '  (ball: ' + f.holder + ')' : '');
  document.querySelector('#tab tbody').innerHTML = f.robots.map(r =>
    '<tr><td>' + [r[0], r[4], r[5], r[6], r[7], r[8]].map(v => v === null ? '-' : String(v)).join('</td><td>') + '</td></tr>').join('');
  document.getElementById('ev').textContent = D.events.filter(e => e.t <= f.t).map(e => e.t.toFixed(2) + ' ' + e.kind + (e.robot ? ' ' + e.robot : '')).join(' | ');
}
slider.oninput = () => draw(+slider.value);
let timer = null;
document.getElementById('play').onclick = () => {
  if (timer) { clearInterval(timer); timer = null; return; }
  timer = setInterval(() => { if (+slider.value >= +slider.max) { clearInterval(timer); timer = null; return; }
    slider.value = +slider.value + 1; draw(+slider.value); }, 1000 * D.period);
};
draw(0);
</script></body></html>
"""


def replay_html(result: Any, pixels_per_metre: int = 70) -> str:
    """The replay page of a run recorded with ``record=True``."""
    world = result.world
    if world is None or not result.frames:
        raise ValueError("a replay needs a run recorded with record=True")
    g = world.geometry
    data = {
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
        "period": round(result.frames[1]["t"] - result.frames[0]["t"], 4)
        if len(result.frames) > 1
        else 0.1,
        "frames": result.frames,
        "events": result.events,
        "intercepts": [
            [round(p.t, 3), p.robot, round(p.x, 3), round(p.y, 3)] for p in world.intercepts
        ],
    }
    blob = json.dumps(data, separators=(",", ":")).replace("</", "<\\/")
    width = int((g.length + 2 * g.wall_margin) * pixels_per_metre)
    height = int((g.width + 2 * g.wall_margin) * pixels_per_metre)
    title = html.escape(f"{result.scenario} (seed {result.seed})")
    return (
        _PAGE.replace("__TITLE__", title)
        .replace("__W__", str(width))
        .replace("__H__", str(height))
        .replace("__SCALE__", str(pixels_per_metre))
        .replace("__DATA__", blob)
    )
