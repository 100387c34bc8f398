// The live view: draws the stream of a running simulation (drawing code in field.js)
// and sends the controls back with the run's token.
'use strict';
(() => {
  const D = JSON.parse(document.getElementById('relbeh-data').textContent);
  const meta = D.meta;
  const view = RB.fieldView(document.getElementById('c'), meta, 70);
  const tl = document.getElementById('timeline');
  tl.width = document.getElementById('c').width;
  const n = meta.robots.length;
  const changes = Array.from({ length: n }, () => []);
  const trails = Array.from({ length: n }, () => []);
  const $ = id => document.getElementById(id);
  let frame = null, radio = meta.robots.map(() => [0, 0, 0]), status = null, dirty = false;
  const stats = { updates: 0, draws: 0, fps: 0, since: performance.now(), drawsThen: 0 };
  window.relbehLive = stats;
  document.title = 'relbeh live: ' + meta.title;
  $('heading').textContent = meta.title;

  function control(action, value) {
    return fetch('/control', {
      method: 'POST',
      headers: { 'Content-Type': 'application/json', 'X-Relbeh-Token': D.token },
      body: JSON.stringify({ action, value }),
    }).then(r => r.json()).then(r => { if (r.status) showStatus(r.status); return r; });
  }
  $('play').onclick = () => control(status && status.paused ? 'play' : 'pause');
  $('step').onclick = () => control('step');
  $('speed').onchange = () => control('speed', Number($('speed').value));
  const boxes = ['bp-state', 'bp-lost', 'bp-conflict'].map($);
  boxes.forEach(b => { b.onchange = () => control('breakpoints', boxes.filter(x => x.checked).map(x => x.value)); });

  function showStatus(s) {
    // a control's reply may arrive after the stream's newer news: keep the newest
    if (status && s.version < status.version) return;
    status = s;
    const el = $('status');
    const what = s.ended ? 'ended' : s.paused ? 'paused' : 'running';
    el.className = 'status ' + what;
    el.textContent = what + (s.reason ? ': ' + s.reason : '');
    $('play').textContent = s.paused ? 'play' : 'pause';
    $('play').disabled = s.ended;
    $('step').disabled = !s.paused || s.ended;
    $('speed').value = String(s.speed);
    boxes.forEach(b => { b.checked = s.breakpoints.includes(b.value); });
    $('clock').textContent = 't = ' + s.t.toFixed(2) + ' s, ' + s.ticks + ' ticks';
    if (s.summary) $('summary').textContent = s.summary;
  }

  function take(u) {
    stats.updates++;
    showStatus(u.status);
    u.changes.forEach(c => changes[c[0]].push(c.slice(1)));
    u.trail.forEach(p => p[1].forEach((xy, i) => trails[i].push(xy)));
    radio = u.radio;
    if (u.frame) frame = u.frame;
    const log = $('log');
    u.log.forEach(e => {
      const li = RB.el('li', e.t.toFixed(2) + ' s  ' + e.text, { class: e.kind });
      log.insertBefore(li, log.firstChild);
    });
    while (log.childNodes.length > 200) log.removeChild(log.lastChild);
    dirty = true;
  }

  function draw() {
    if (dirty && frame) {
      dirty = false;
      view.ground();
      view.trails(trails);
      view.robots(frame);
      RB.table(document.querySelector('#tab tbody'), frame, (r, i) => radio[i]);
      const t = status ? status.t : frame.t;
      RB.timeline(tl, meta.robots, changes, Math.max(t, 0.1), Math.max(10, Math.min(t, 60)));
      stats.draws++;
    }
    const now = performance.now();
    if (now - stats.since >= 1000) {
      stats.fps = (stats.draws - stats.drawsThen) * 1000 / (now - stats.since);
      stats.since = now; stats.drawsThen = stats.draws;
    }
    requestAnimationFrame(draw);
  }

  const es = new EventSource('/events?token=' + encodeURIComponent(D.token));
  es.onmessage = ev => take(JSON.parse(ev.data));
  es.onerror = () => { if (!status || !status.ended) $('status').textContent = 'disconnected'; };
  requestAnimationFrame(draw);
})();
