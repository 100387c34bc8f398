// The HTML replay: scrub a recorded run tick by tick (drawing code in field.js).
'use strict';
(() => {
  const D = JSON.parse(document.getElementById('relbeh-data').textContent);
  const view = RB.fieldView(document.getElementById('c'), D, D.scale);
  const slider = document.getElementById('t');
  const tl = document.getElementById('timeline');
  tl.width = document.getElementById('c').width;
  const changes = RB.changesOf(D.frames, D.robots.length);
  const tEnd = D.frames.length ? D.frames[D.frames.length - 1].t : 0;
  slider.max = String(Math.max(0, D.frames.length - 1));
  function draw(k) {
    const f = D.frames[k];
    view.ground();
    view.trails(D.robots.map((_, i) => D.frames.slice(0, k + 1).map(g => [g.robots[i][1], g.robots[i][2]])));
    view.points(D.intercepts.filter(p => p[0] <= f.t).map(p => [p[2], p[3]]));
    view.robots(f);
    document.getElementById('clock').textContent =
      't = ' + f.t.toFixed(2) + ' s' + (f.holder ? '  (ball: ' + f.holder + ')' : '');
    RB.table(document.querySelector('#tab tbody'), f);
    RB.timeline(tl, D.robots, changes.map(c => c.filter(x => x[0] <= f.t)), f.t, Math.max(tEnd, 1));
    document.getElementById('ev').textContent = D.events.filter(e => e.t <= f.t)
      .map(e => e.t.toFixed(2) + ' ' + e.kind + (e.robot ? ' ' + e.robot : '')).join(' | ');
  }
  slider.oninput = () => draw(+slider.value);
  let timer = null;
  document.getElementById('play').onclick = () => {
    if (timer) { clearInterval(timer); timer = null; return; }
    timer = setInterval(() => {
      if (+slider.value >= +slider.max) { clearInterval(timer); timer = null; return; }
      slider.value = String(+slider.value + 1); draw(+slider.value);
    }, 1000 * D.period);
  };
  if (D.frames.length) draw(0);
})();
