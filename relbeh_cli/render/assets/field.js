// relbeh drawing code, shared by the HTML replay (`relbeh run --replay`) and the live
// view (`relbeh run --live`). Every name shown comes from a user file (robot ids,
// commitment, role and state names), so text reaches the page only through
// `textContent` or canvas `fillText`, never through `innerHTML`.
//
// A frame is {t, ball: [x, y], holder, robots: [[id, x, y, heading, commitment, role,
// state, primitive, status], ...]}; `meta` is {field: {length, width, margin,
// goal_width, goal_depth}, robots: [id, ...], robot_radius, ball_radius}.
'use strict';
const RB = (() => {
  const colours = ['#1f77b4', '#d62728', '#2ca02c', '#9467bd', '#ff7f0e', '#8c564b', '#e377c2', '#bcbd22'];
  const colour = i => colours[i % colours.length];

  // An element with a text child (the only way this code puts a name in the page).
  function el(tag, text, attrs) {
    const e = document.createElement(tag);
    if (text !== undefined && text !== null) e.textContent = String(text);
    if (attrs) for (const k of Object.keys(attrs)) e.setAttribute(k, attrs[k]);
    return e;
  }

  // The field view on a canvas: `scale` pixels per metre; sizes the canvas itself.
  function fieldView(canvas, meta, scale) {
    const F = meta.field, M = F.margin, L = F.length, W = F.width;
    canvas.width = Math.round((L + 2 * M) * scale);
    canvas.height = Math.round((W + 2 * M) * scale);
    const cx = canvas.getContext('2d');
    const X = x => (x + L / 2 + M) * scale, Y = y => (W / 2 + M - y) * scale;
    function ground() {
      cx.fillStyle = '#3a7d3a'; cx.fillRect(0, 0, canvas.width, canvas.height);
      cx.strokeStyle = '#fff'; cx.lineWidth = 2;
      cx.strokeRect(X(-L / 2), Y(W / 2), L * scale, W * scale);
      cx.beginPath(); cx.moveTo(X(0), Y(W / 2)); cx.lineTo(X(0), Y(-W / 2)); cx.stroke();
      cx.fillStyle = 'rgba(255,255,255,0.35)';
      const gw = F.goal_width, gd = F.goal_depth;
      cx.fillRect(X(L / 2), Y(gw / 2), gd * scale, gw * scale);
      cx.fillRect(X(-L / 2 - gd), Y(gw / 2), gd * scale, gw * scale);
    }
    // trails: one array of [x, y] per robot (in meta.robots order)
    function trails(paths) {
      paths.forEach((path, i) => {
        if (!path.length) return;
        cx.strokeStyle = colour(i); cx.lineWidth = 1.5; cx.beginPath();
        cx.moveTo(X(path[0][0]), Y(path[0][1]));
        for (let j = 1; j < path.length; j++) cx.lineTo(X(path[j][0]), Y(path[j][1]));
        cx.stroke();
      });
    }
    function points(list) {
      cx.fillStyle = 'rgba(255,255,0,0.8)';
      list.forEach(p => cx.fillRect(X(p[0]) - 2, Y(p[1]) - 2, 4, 4));
    }
    function robots(frame) {
      const rr = meta.robot_radius * scale;
      frame.robots.forEach((r, i) => {
        const x = r[1], y = r[2], h = r[3];
        cx.fillStyle = colour(i);
        cx.beginPath(); cx.arc(X(x), Y(y), rr, 0, 7); cx.fill();
        cx.strokeStyle = '#fff'; cx.lineWidth = 1.5; cx.beginPath(); cx.moveTo(X(x), Y(y));
        cx.lineTo(X(x + meta.robot_radius * Math.cos(h)), Y(y + meta.robot_radius * Math.sin(h)));
        cx.stroke();
        cx.fillStyle = '#fff'; cx.font = '11px sans-serif';
        cx.fillText(String(r[0]) + (r[6] ? ' ' + String(r[6]) : ''), X(x) + 10, Y(y) - 12);
      });
      const b = frame.ball;
      cx.fillStyle = '#ff8c00'; cx.beginPath();
      cx.arc(X(b[0]), Y(b[1]), Math.max(3, meta.ball_radius * scale), 0, 7); cx.fill();
    }
    return { ground, trails, points, robots };
  }

  // The robots' table (robot, commitment, role, state, primitive, status [, extra...]).
  // Updated in place: a cell's text is set only when it changed, so a frame where no
  // robot changed state costs the page no new elements, style or layout.
  function table(tbody, frame, extra) {
    frame.robots.forEach((r, i) => {
      const cells = [r[0], r[4], r[5], r[6], r[7], r[8]].concat(extra ? extra(r, i) : []);
      const fresh = !tbody.rows[i];
      const tr = fresh ? tbody.appendChild(el('tr')) : tbody.rows[i];
      cells.forEach((v, k) => {
        const text = v === null || v === undefined ? '-' : String(v);
        const td = tr.cells[k];
        if (!td) tr.appendChild(el('td', text));
        else if (td.textContent !== text) td.textContent = text;
      });
      while (tr.cells.length > cells.length) tr.deleteCell(-1);
      if (fresh) tr.firstChild.style.color = colour(i);
    });
    while (tbody.rows.length > frame.robots.length) tbody.deleteRow(-1);
  }

  // A state timeline per robot: one row per robot, a bar per (commitment, state) span.
  // `changes[i]` is [[t, commitment, state, primitive], ...] for robot i; `until` is now.
  function timeline(canvas, ids, changes, until, span) {
    const cx = canvas.getContext('2d');
    const rowH = 18, left = 90, w = canvas.width - left - 4;
    const height = Math.max(rowH, ids.length * rowH + 14);
    if (canvas.height !== height) canvas.height = height;  // (setting it reallocates)
    cx.fillStyle = '#fff'; cx.fillRect(0, 0, canvas.width, canvas.height);
    const t0 = Math.max(0, until - span), X = t => left + ((t - t0) / span) * w;
    const hue = (name, pale) => {  // a colour per name, the same in every drawing
      let h = 0;
      for (let k = 0; k < name.length; k++) h = (h * 31 + name.charCodeAt(k)) % 360;
      return pale ? 'hsl(' + h + ',25%,86%)' : 'hsl(' + h + ',60%,68%)';
    };
    cx.font = '11px sans-serif'; cx.textBaseline = 'middle';
    ids.forEach((id, i) => {
      const y = i * rowH;
      cx.fillStyle = colour(i); cx.fillText(String(id).slice(0, 14), 2, y + rowH / 2);
      const cs = changes[i] || [];
      for (let j = 0; j < cs.length; j++) {
        const a = Math.max(cs[j][0], t0), b = j + 1 < cs.length ? cs[j + 1][0] : until;
        if (b < t0) continue;
        // a commitment state, or the primitive a robot runs on its own (paler)
        const own = cs[j][2] === null;
        const text = own ? (cs[j][3] === null ? '-' : String(cs[j][3])) : String(cs[j][2]);
        const name = own ? 'primitive ' + text : String(cs[j][1]) + '.' + text;
        cx.fillStyle = text === '-' ? '#eee' : hue(name, own);
        cx.fillRect(X(a), y + 2, Math.max(1, X(b) - X(a) - 1), rowH - 4);
        if (X(b) - X(a) > 40) {
          cx.fillStyle = '#222';
          cx.save(); cx.beginPath(); cx.rect(X(a), y, X(b) - X(a) - 2, rowH); cx.clip();
          cx.fillText(text, X(a) + 3, y + rowH / 2);
          cx.restore();
        }
      }
    });
    cx.fillStyle = '#555';
    cx.fillText(t0.toFixed(1) + ' s', left, ids.length * rowH + 7);
    const label = (t0 + span).toFixed(1) + ' s';
    cx.fillText(label, canvas.width - 4 - cx.measureText(label).width, ids.length * rowH + 7);
  }

  // Per-robot state changes [[t, commitment, state, primitive]] from a list of frames.
  function changesOf(frames, n) {
    const out = Array.from({ length: n }, () => []);
    frames.forEach(f => f.robots.forEach((r, i) => {
      const c = out[i], last = c[c.length - 1];
      if (!last || last[1] !== r[4] || last[2] !== r[6] || last[3] !== r[7]) c.push([f.t, r[4], r[6], r[7]]);
    }));
    return out;
  }

  return { colour, el, fieldView, table, timeline, changesOf };
})();
