// armhand report: the page's script. Everything it shows comes from the JSON in
// <script id="data"> (written by crates/armhand-cli/src/report_files.rs); the plots are
// uPlot's. State for tests and for a person at the console: window.armhand.
(function () {
  'use strict';
  const t0 = performance.now();
  const D = JSON.parse(document.getElementById('data').textContent);
  const marks = { parsed: performance.now() - t0 };

  // ---------------------------------------------------------------- data
  function decode(b64) {
    const bin = atob(b64);
    const bytes = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
    return new Float64Array(bytes.buffer);
  }
  const C = {};
  const fileName = {};
  for (const c of D.columns) {
    C[c.name] = decode(c.data);
    fileName[c.name] = c.file_name;
  }
  marks.decoded = performance.now() - t0;
  const N = D.rows;
  const T = C.t;
  const NF = D.fingers.length;
  const fingerIdx = [];
  for (let i = 1; i <= NF; i++) fingerIdx.push(i);

  // The PNG figures' palette (crates/armhand-cli/src/plot.rs).
  const PAL = {
    blue: 'rgb(31,119,180)', red: 'rgb(214,39,40)', green: 'rgb(44,160,44)',
    purple: 'rgb(148,103,189)', ref: 'rgb(255,170,90)', grid: 'rgb(215,215,215)',
  };
  const ROW_COLOURS = [PAL.blue, PAL.red, PAL.green, PAL.purple];

  const $ = (id) => document.getElementById(id);
  function el(tag, attrs, ...kids) {
    const e = document.createElement(tag);
    if (attrs) for (const k in attrs) {
      if (k === 'class') e.className = attrs[k];
      else if (k === 'text') e.textContent = attrs[k];
      else e.setAttribute(k, attrs[k]);
    }
    for (const k of kids) e.append(k);
    return e;
  }
  // Exact values, as run.csv writes them (shortest round trip).
  const exact = (v) => (v == null || Number.isNaN(v) ? '—' : String(v));
  const fix = (v, d) => (v == null || Number.isNaN(v) ? '—' : v.toFixed(d));
  const sci = (v) => (v == null || Number.isNaN(v) ? '—' : v.toExponential(4));
  const ordinal = (n) => n + ((n % 100 >= 11 && n % 100 <= 13) ? 'th' : ['th', 'st', 'nd', 'rd'][n % 10] || 'th');
  // The row of run.csv (0-based, after the header) that page row i is.
  const fileRow = (i) => (i === N - 1 ? D.rows_in_file - 1 : i * D.stride);

  // ---------------------------------------------------------------- header
  $('title').textContent = 'armhand report — scenario “' + D.name + '”';
  $('subtitle').textContent = 'armhand ' + D.version + ' · ' + D.rows_in_file +
    ' rows in run.csv · ' + NF + ' fingers (' + D.fingers.join(', ') + ')';
  const stopped = !D.outcome.completed;
  const banner = $('outcome-banner');
  banner.textContent = (stopped ? 'The run stopped early: ' : 'Outcome: ') + D.outcome.message +
    (D.outcome.part ? ' (part: ' + D.outcome.part + ')' : '');
  if (stopped) {
    banner.classList.add('stopped');
  }
  if (stopped && N > 0) {
    const go = el('button', { type: 'button', id: 'goto-stop', text: 'go to t = ' + D.outcome.t + ' s' });
    go.addEventListener('click', () => { pause(); setIndex(indexAt(D.outcome.t)); });
    banner.append(' ', go);
  }
  $('decimation').textContent = D.stride > 1
    ? 'Shown: every ' + ordinal(D.stride) + ' sample of run.csv (' + N + ' of ' + D.rows_in_file +
      ' rows, the last always), to keep this page small; a step is ' + D.stride +
      ' samples. The values shown are exact; the full data is in run.csv beside this page.'
    : 'Shown: every row of run.csv (' + N + ' rows); the values shown are exact.';
  $('footer').textContent = 'Made by armhand ' + D.version + ' (armhand report). Plots: uPlot 1.6.32 (MIT licence, in this file). No network is used.';

  function renderContext() {
  // ---------------------------------------------------------------- outcome, metrics
  $('outcome-text').textContent = D.outcome.message + (D.outcome.part ? ' — part: ' + D.outcome.part : '') +
    (N === 0 ? '. No sample was recorded: there is nothing to animate or plot.' : stopped ? '. The animation and the plots end at the last recorded sample, t = ' + T[N - 1] + ' s.' : '.');
  {
    const tb = $('metrics');
    tb.append(el('tr', null, el('th', { text: 'metric (summary.json)' }), el('th', { text: 'value' }), el('th', { text: 'unit' })));
    for (const [label, value, unit] of D.metrics) tb.append(el('tr', null, el('td', { text: label }), el('td', { class: 'num', text: value }), el('td', { text: unit })));
  }

  // ---------------------------------------------------------------- scenario
  function drawScenario() {
    const only = $('only-changed').checked;
    const tb = $('scenario-table');
    tb.replaceChildren(el('tr', null, el('th', { text: 'field' }), el('th', { text: 'this run' }), el('th', { text: 'reference scenario' })));
    for (const f of D.scenario) {
      if (only && !f.changed) continue;
      tb.append(el('tr', f.changed ? { class: 'changed', title: 'changed from the reference scenario' } : null,
        el('td', null, el('code', { text: f.path })), el('td', { class: 'num', text: f.value }), el('td', { class: 'num', text: f.default == null ? '— (not in it)' : f.default })));
    }
  }
  $('only-changed').addEventListener('change', drawScenario);
  drawScenario();

  // ---------------------------------------------------------------- check
  if (D.check) {
    $('check').hidden = false;
    const body = $('check-body');
    body.append(el('p', { class: 'note', text: 'Source: ' + D.check.source + '. Verdict: ' + (D.check.all_hold ? 'every counting condition holds.' : 'some counting conditions fail.') + ' “shown” rows are the paper’s printed forms or figures for comparison, not part of the verdict. Open a row for what it means and the figures behind it.' }));
    for (const l of D.check.loops) {
      body.append(el('h3', { text: l.name }));
      const tb = el('table', { class: 'check-table' });
      tb.append(el('tr', null, el('th', { text: 'condition' }), el('th', { text: 'figure' }), el('th', { text: 'bound' }), el('th', { text: 'verdict' })));
      for (const c of l.conditions) {
        const verdict = c.counts ? (c.holds ? 'holds' : 'FAILS') : (c.holds ? 'holds (shown)' : 'fails (shown)');
        const cls = c.counts ? (c.holds ? 'holds' : 'fails') : 'shown';
        const det = el('details', null, el('summary', null, el('code', { text: c.id }), ' — ' + c.title),
          el('p', { text: c.explain }), el('p', { text: 'how: ' + c.method }));
        for (const it of c.items) det.append(el('p', { text: '· ' + it }));
        tb.append(el('tr', null, el('td', null, det), el('td', { class: 'num', text: c.figure }), el('td', { text: c.bound }), el('td', { class: cls, text: verdict })));
      }
      body.append(tb);
    }
    const C = D.check.cover;
    if (C) {
      body.append(el('h3', { text: 'The cover of the δ box’s physical part (check --certify-box)' }));
      body.append(el('p', { class: 'note', text: 'Each share is of the box’s physical part; ' + C.work + '. A cell is certified when its bound U on Q is below 1, its inner loop’s storage is verified and its region is proved between its vertices (docs/check.md).' }));
      if (C.svg) {
        body.append(el('img', { id: 'cover-img', src: 'data:image/svg+xml;base64,' + C.svg, alt: 'The cover’s cells in three slices of the δ box, shaded by margin; the physical and resolved boundaries' }));
      }
      const st = el('table', { id: 'cover-shares' });
      for (const [what, share] of C.shares) st.append(el('tr', null, el('td', { text: what }), el('td', { class: 'num', text: share })));
      body.append(st);
      const ct = el('table', { id: 'cover-cells', class: 'check-table' });
      ct.append(el('tr', null, ...['cell', 'share', 'halved', 'status', 'U', 'margin', 'region cells', 'why not'].map((h) => el('th', { text: h }))));
      C.cells.forEach((c, k) => ct.append(el('tr', null, el('td', { class: 'num', text: String(k + 1) }), el('td', { class: 'num', text: c.share }), el('td', { class: 'num', text: String(c.splits) }),
        el('td', { class: c.status === 'certified' ? 'holds' : (c.status === 'not-done' ? 'shown' : 'fails'), text: c.status }), el('td', { class: 'num', text: c.upper_bound }),
        el('td', { class: 'num', text: c.margin }), el('td', { class: 'num', text: String(c.region_cells) }), el('td', { text: c.why_not }))));
      body.append(ct);
    }
  }

  // ---------------------------------------------------------------- compare
  if (D.compare) {
    $('compare').hidden = false;
    const body = $('compare-body');
    body.append(el('p', { class: 'note', text: 'Source: ' + D.compare.source + '. Each row runs its own loop alone (an arm controller without the hand, a hand controller with the arm at rest).' +
      (D.compare.curves ? ' Their curves are overlaid, dashed, on Fig. 5 (c) and on the last panel of Fig. 6.' : ' Run `armhand report DIR --compare` to overlay their curves on the plots.') }));
    const tb = el('table', { id: 'compare-table' });
    tb.append(el('tr', null, el('th', { text: 'controller' }), el('th', { text: 'loop' }), el('th', { text: 'outcome' }), ...D.compare.headers.map((h) => el('th', { text: h }))));
    for (const r of D.compare.rows) tb.append(el('tr', null, el('td', { text: r.label }), el('td', { text: r.part }), el('td', { text: r.outcome }), ...r.figures.map((f) => el('td', { class: 'num', text: f }))));
    body.append(tb);
  }

  // ---------------------------------------------------------------- hysteresis
  if (D.hysteresis_svg) {
    $('hysteresis').hidden = false;
    $('hysteresis-img').src = 'data:image/svg+xml;base64,' + D.hysteresis_svg;
  }

  // ---------------------------------------------------------------- sweep
  if (D.sweep) {
    const S = D.sweep;
    $('sweep').hidden = false;
    const body = $('sweep-body');
    body.append(el('p', { text: S.samples + ' samples (' + S.method + ', seed ' + S.seed + ', hash ' + S.hash + ') from ' + S.source + ' · outcomes: ' + S.counts.map(([k, c]) => k + ' ' + c).join(' · ') }));
    if (S.worst) {
      const w = S.worst;
      body.append(el('p', null, el('strong', { text: 'Worst: sample ' + w.index + '' }), ' — ' + w.why + '; ' + w.outcome + '.'));
      if (w.parameters.length) body.append(el('p', { class: 'note', text: w.parameters.join(', ') }));
      body.append(el('p', null, 'Rerun it: ', el('code', { class: 'cmd', id: 'worst-command', text: w.command })));
    }
    const grid = el('div', { class: 'hists' });
    body.append(el('p', { class: 'note', text: 'Histograms over the completed samples, logarithmic bins (hover for the bin and its count).' }), grid);
    for (const [title, unit, values] of S.histograms) {
      const pos = values.filter((v) => v > 0);
      if (!pos.length) { grid.append(el('p', { text: title + ': no completed sample' })); continue; }
      const lmin = Math.log10(Math.min(...pos)), lmax = Math.log10(Math.max(...pos));
      const bins = 20, w = (lmax - lmin) / bins || 0.1;
      const xs = [], ys = [];
      for (let b = 0; b < bins; b++) { xs.push(lmin + (b + 0.5) * w); ys.push(0); }
      for (const v of pos) ys[Math.min(bins - 1, Math.floor((Math.log10(v) - lmin) / w))]++;
      const box = el('div');
      grid.append(box);
      const u = new uPlot({
        title: title + ' (' + unit + ')', width: 320, height: 200,
        scales: { x: { time: false, range: [lmin - w, lmin + (bins + 1) * w] }, y: { range: (u, a, b) => [0, Math.max(1, b) * 1.1] } },
        series: [{ label: 'log₁₀ ' + unit, value: (u, v) => (v == null ? '—' : sci(Math.pow(10, v - w / 2)) + ' – ' + sci(Math.pow(10, v + w / 2))) },
          { label: 'samples', stroke: PAL.blue, fill: 'rgba(31,119,180,0.55)', width: 1, paths: uPlot.paths.bars({ size: [0.92, 100] }), points: { show: false } }],
        axes: [{ stroke: '#333', grid: { stroke: PAL.grid }, values: (u, vals) => vals.map((v) => (v == null ? '' : '1e' + v.toFixed(1))) }, { stroke: '#333', grid: { stroke: PAL.grid } }],
        cursor: { drag: { x: false, y: false } },
      }, [xs, ys], box);
      u.timeAxis = false;
    }
  }

  }
  renderContext();
  if (N === 0) {
    for (const id of ['animation', 'fig5', 'fig6']) $(id).hidden = true;
    window.armhand = { data: D, columns: C, rows: 0, renderMs: performance.now() - t0, firstRenderAt: performance.now() };
    document.body.setAttribute('data-ready', '1');
    return;
  }

  // ---------------------------------------------------------------- state
  const state = { i: 0, playing: false, speed: 1, simT: 0 };
  function indexAt(t) {
    // The last page row at or before t.
    let lo = 0, hi = N - 1;
    if (t >= T[hi]) return hi;
    while (lo < hi) {
      const mid = (lo + hi + 1) >> 1;
      if (T[mid] <= t + 1e-12) lo = mid; else hi = mid - 1;
    }
    return lo;
  }

  // ---------------------------------------------------------------- the arm canvas
  const canvas = $('arm');
  const ctx = canvas.getContext('2d');
  const view = { scale: 1, ox: 0, oy: 0, w: 0, h: 0 };
  const L1 = D.links[0], L2 = D.links[1];
  const elbow = (i) => [L1 * Math.cos(C.q1[i]), L1 * Math.sin(C.q1[i])];
  let bounds;
  {
    let x0 = 0, x1 = 0, y0 = 0, y1 = 0;
    const grow = (x, y) => { x0 = Math.min(x0, x); x1 = Math.max(x1, x); y0 = Math.min(y0, y); y1 = Math.max(y1, y); };
    for (let i = 0; i < N; i++) {
      grow(C.x[i], C.y[i]); grow(C.x_ref[i], C.y_ref[i]);
      const e = elbow(i); grow(e[0], e[1]);
    }
    const pad = 0.06 * Math.max(x1 - x0, y1 - y0);
    bounds = [x0 - pad, x1 + pad, y0 - pad, y1 + pad];
  }
  let eMax = 0;
  for (let i = 0; i < N; i++) eMax = Math.max(eMax, C.e_xy[i]);
  function layoutCanvas() {
    const cssW = canvas.clientWidth || 600;
    const ratio = (bounds[3] - bounds[2]) / (bounds[1] - bounds[0]);
    const cssH = Math.round(Math.min(Math.max(cssW * ratio, 240), Math.max(300, 0.68 * (window.innerHeight || 800))));
    const dpr = window.devicePixelRatio || 1;
    canvas.style.height = cssH + 'px';
    canvas.width = Math.round(cssW * dpr);
    canvas.height = Math.round(cssH * dpr);
    view.w = cssW; view.h = cssH; view.dpr = dpr;
    // Equal scales on both axes: the arm to scale.
    view.scale = Math.min(cssW / (bounds[1] - bounds[0]), cssH / (bounds[3] - bounds[2]));
    view.ox = (cssW - view.scale * (bounds[1] - bounds[0])) / 2 - view.scale * bounds[0];
    view.oy = (cssH + view.scale * (bounds[3] - bounds[2])) / 2 + view.scale * bounds[2];
  }
  // World (m) to canvas CSS pixels.
  const toCanvas = (x, y) => [view.ox + view.scale * x, view.oy - view.scale * y];
  const ENDPOINT = [31, 119, 180];
  function drawArm() {
    const i = state.i;
    ctx.setTransform(view.dpr, 0, 0, view.dpr, 0, 0);
    ctx.fillStyle = '#fff';
    ctx.fillRect(0, 0, view.w, view.h);
    // grid every 0.1 m
    ctx.strokeStyle = 'rgb(238,238,238)';
    ctx.lineWidth = 1;
    ctx.font = '11px DejaVu Sans, sans-serif';
    ctx.fillStyle = '#888';
    for (let g = Math.ceil(bounds[0] * 10) / 10; g <= bounds[1]; g += 0.1) {
      const [px] = toCanvas(g, 0);
      ctx.beginPath(); ctx.moveTo(px, 0); ctx.lineTo(px, view.h); ctx.stroke();
      ctx.fillText(g.toFixed(1), px + 2, view.h - 4);
    }
    for (let g = Math.ceil(bounds[2] * 10) / 10; g <= bounds[3]; g += 0.1) {
      const [, py] = toCanvas(0, g);
      ctx.beginPath(); ctx.moveTo(0, py); ctx.lineTo(view.w, py); ctx.stroke();
      ctx.fillText(g.toFixed(1), 2, py - 2);
    }
    ctx.fillText('x, y (m)', view.w - 60, 12);
    // desired path: wide, light, under the rest
    ctx.lineCap = 'round'; ctx.lineJoin = 'round';
    ctx.strokeStyle = PAL.ref; ctx.lineWidth = 7;
    ctx.beginPath();
    for (let k = 0; k < N; k++) {
      const [px, py] = toCanvas(C.x_ref[k], C.y_ref[k]);
      if (k === 0) ctx.moveTo(px, py); else ctx.lineTo(px, py);
    }
    ctx.stroke();
    // the endpoint's trace so far
    ctx.strokeStyle = PAL.blue; ctx.lineWidth = 2;
    ctx.beginPath();
    for (let k = 0; k <= i; k++) {
      const [px, py] = toCanvas(C.x[k], C.y[k]);
      if (k === 0) ctx.moveTo(px, py); else ctx.lineTo(px, py);
    }
    ctx.stroke();
    // links
    const base = toCanvas(0, 0);
    const e = elbow(i);
    const pe = toCanvas(e[0], e[1]);
    const pp = toCanvas(C.x[i], C.y[i]);
    ctx.strokeStyle = '#444'; ctx.lineWidth = 6;
    ctx.beginPath(); ctx.moveTo(base[0], base[1]); ctx.lineTo(pe[0], pe[1]); ctx.lineTo(pp[0], pp[1]); ctx.stroke();
    ctx.fillStyle = '#222';
    for (const q of [base, pe]) { ctx.beginPath(); ctx.arc(q[0], q[1], 6, 0, 2 * Math.PI); ctx.fill(); }
    ctx.fillStyle = '#fff';
    ctx.beginPath(); ctx.arc(base[0], base[1], 2.5, 0, 2 * Math.PI); ctx.fill();
    // the desired point at this time: an orange ring
    const pd = toCanvas(C.x_ref[i], C.y_ref[i]);
    ctx.strokeStyle = '#b06a20'; ctx.lineWidth = 2;
    ctx.beginPath(); ctx.arc(pd[0], pd[1], 11, 0, 2 * Math.PI); ctx.stroke();
    // the endpoint: a filled disc in the endpoint colour, drawn last
    ctx.fillStyle = 'rgb(' + ENDPOINT.join(',') + ')';
    ctx.beginPath(); ctx.arc(pp[0], pp[1], 7, 0, 2 * Math.PI); ctx.fill();
    // inset: the error vector p − p_d, magnified so the run's largest error fills it
    const r = 46, cx = view.w - r - 12, cy = r + 26;
    ctx.fillStyle = 'rgba(255,255,255,0.92)'; ctx.strokeStyle = PAL.grid; ctx.lineWidth = 1;
    ctx.beginPath(); ctx.arc(cx, cy, r, 0, 2 * Math.PI); ctx.fill(); ctx.stroke();
    const mag = eMax > 0 ? r / eMax : 0;
    const ex = (C.x[i] - C.x_ref[i]) * mag, ey = (C.y[i] - C.y_ref[i]) * mag;
    ctx.strokeStyle = PAL.purple; ctx.lineWidth = 3;
    ctx.beginPath(); ctx.moveTo(cx, cy); ctx.lineTo(cx + ex, cy - ey); ctx.stroke();
    ctx.fillStyle = PAL.purple;
    ctx.beginPath(); ctx.arc(cx + ex, cy - ey, 3.5, 0, 2 * Math.PI); ctx.fill();
    ctx.fillStyle = '#333';
    ctx.font = '12px DejaVu Sans, sans-serif';
    ctx.textAlign = 'right';
    ctx.fillText('p − p_d, rim = ' + sci(eMax) + ' m', view.w - 6, cy + r + 16);
    ctx.textAlign = 'left';
    ctx.font = 'bold 13px DejaVu Sans, sans-serif';
    ctx.fillText('‖p − p_d‖ = ' + sci(C.e_xy[i]) + ' m', 10, 18);
  }

  // ---------------------------------------------------------------- gauges and values
  let fMax = 0, pMax = 0;
  for (const f of fingerIdx) for (let k = 0; k < N; k++) {
    fMax = Math.max(fMax, Math.abs(C['F' + f][k]), Math.abs(C.F_ref[k]));
    pMax = Math.max(pMax, Math.abs(C['p' + f][k]));
  }
  fMax = fMax * 1.1 || 1; pMax = pMax * 1.1 || 1;
  $('gauge-scale').textContent = '· bars from 0 to ' + fix(fMax, 3) + ' N and ' + fix(pMax, 2) + ' kPa';
  const gauges = [];
  for (const f of fingerIdx) {
    const force = el('div', { class: 'bar force' });
    const ref = el('div', { class: 'refmark', title: 'reference F_ref' });
    const pres = el('div', { class: 'bar pressure' });
    const num = el('div', { class: 'num' });
    const g = el('div', { class: 'gauge', role: 'group', 'aria-label': 'finger ' + f + ' ' + D.fingers[f - 1] },
      el('div', { class: 'name', text: 'finger ' + f + ' (' + D.fingers[f - 1] + ')' }),
      el('div', { class: 'track', title: 'force F' + f + ' (blue) against F_ref (orange mark), 0 to ' + fix(fMax, 3) + ' N' }, force, ref),
      el('div', { class: 'track', title: 'pressure p' + f + ', 0 to ' + fix(pMax, 2) + ' kPa' }, pres),
      num);
    $('gauges').append(g);
    gauges.push({ f, force, ref, pres, num });
  }
  const pct = (v, m) => Math.max(0, Math.min(100, 100 * v / m)) + '%';
  function drawGauges() {
    const i = state.i;
    for (const g of gauges) {
      const F = C['F' + g.f][i], R = C.F_ref[i], P = C['p' + g.f][i];
      g.force.style.width = pct(F, fMax);
      g.ref.style.left = pct(R, fMax);
      g.pres.style.width = pct(P, pMax);
      g.num.textContent = 'F' + g.f + ' = ' + fix(F, 5) + ' N · F_ref = ' + fix(R, 5) + ' N · |F − F_ref| = ' +
        sci(Math.abs(F - R)) + ' N · p' + g.f + ' = ' + fix(P, 4) + ' kPa';
    }
  }
  const valueRows = [];
  {
    const names = ['t', 'q1', 'q2', 'q1_ref', 'q2_ref', 'x', 'y', 'x_ref', 'y_ref', 'e_xy', 'tau1', 'tau2']
      .concat(fingerIdx.map((f) => 'F' + f), ['F_ref'], fingerIdx.map((f) => 'p' + f));
    const tb = $('values');
    tb.append(el('tr', null, el('th', { text: 'run.csv column' }), el('th', { text: 'value at this sample' })));
    for (const n of names) {
      const td = el('td', { class: 'num' });
      tb.append(el('tr', null, el('td', { text: fileName[n] }), td));
      valueRows.push([n, td]);
    }
  }
  function drawText() {
    const i = state.i;
    $('time').textContent = 't = ' + fix(T[i], 3) + ' s · run.csv row ' + (fileRow(i) + 1) + ' of ' + D.rows_in_file +
      (stopped && i === N - 1 ? ' · the run stopped here (' + D.outcome.kind + ' at t = ' + D.outcome.t + ' s)' : '');
    for (const [n, td] of valueRows) td.textContent = exact(C[n][i]);
  }

  // ---------------------------------------------------------------- plots
  const plots = [];
  const xRange = [0, Math.max(D.horizon, T[N - 1])];
  let syncing = false;
  function wheelPanPlugin() {
    return {
      hooks: {
        ready: (u) => {
          const over = u.over;
          over.addEventListener('wheel', (e) => {
            e.preventDefault();
            const rect = over.getBoundingClientRect();
            const at = u.posToVal(e.clientX - rect.left, 'x');
            const [lo, hi] = [u.scales.x.min, u.scales.x.max];
            const f = e.deltaY < 0 ? 0.8 : 1.25;
            let nlo = at - (at - lo) * f, nhi = at + (hi - at) * f;
            nlo = Math.max(xRange[0], nlo); nhi = Math.min(xRange[1], nhi);
            if (nhi - nlo > 1e-6) u.setScale('x', { min: nlo, max: nhi });
          }, { passive: false });
          let down = null;
          over.addEventListener('mousedown', (e) => {
            down = { x: e.clientX, y: e.clientY, shift: e.shiftKey, lo: u.scales.x.min, hi: u.scales.x.max };
            if (e.shiftKey) { e.stopPropagation(); e.preventDefault(); }
          }, true);
          window.addEventListener('mousemove', (e) => {
            if (!down || !down.shift) return;
            const dx = e.clientX - down.x;
            const per = (down.hi - down.lo) / u.bbox.width * (window.devicePixelRatio || 1);
            let lo = down.lo - dx * per, hi = down.hi - dx * per;
            if (lo < xRange[0]) { hi += xRange[0] - lo; lo = xRange[0]; }
            if (hi > xRange[1]) { lo -= hi - xRange[1]; hi = xRange[1]; }
            u.setScale('x', { min: lo, max: hi });
          });
          window.addEventListener('mouseup', (e) => {
            if (!down) return;
            const moved = Math.abs(e.clientX - down.x) + Math.abs(e.clientY - down.y);
            const wasShift = down.shift;
            down = null;
            // A click (no drag) on a plot moves the animation there.
            if (!wasShift && moved < 4 && e.target === over && u.cursor.idx != null) {
              pause();
              setIndex(rowOfPlot(u, u.cursor.idx));
            }
          });
        },
        setScale: [(u, key) => {
          if (key !== 'x' || syncing || !u.timeAxis) return;
          syncing = true;
          for (const p of plots) if (p !== u && p.timeAxis) p.setScale('x', { min: u.scales.x.min, max: u.scales.x.max });
          syncing = false;
          placeMarkers();
        }],
      },
    };
  }
  const rowOfPlot = (u, idx) => (u.rowMap ? u.rowMap(idx) : idx);
  function makePlot(container, title, opts, data) {
    const box = el('div', { class: 'plot' }, el('h3', { text: title }));
    container.append(box);
    const width = Math.max(280, container.clientWidth || 900);
    const o = Object.assign({
      width, height: opts.height || 210,
      scales: { x: { time: false, range: () => [xRange[0], xRange[1]] } },
      cursor: { sync: { key: 'armhand' }, drag: { x: true, y: false } },
      legend: { live: true },
      plugins: [wheelPanPlugin()],
    }, opts);
    delete o.height; o.height = opts.height || 210;
    const u = new uPlot(o, data, box);
    u.timeAxis = opts.timeAxis !== false;
    u.box = box;
    const line = el('div', { class: 'cursor-line' });
    u.over.append(line);
    u.marker = line;
    if (stopped && u.timeAxis) {
      const s = el('div', { class: 'stop-line', title: 'the run stopped at t = ' + D.outcome.t + ' s' });
      u.over.append(s);
      u.stopMarker = s;
    }
    plots.push(u);
    return u;
  }
  const axisX = { label: 't (s)', stroke: '#333', grid: { stroke: PAL.grid, width: 1 } };
  const axisY = (label, scale, side) => ({
    label, scale: scale || 'y', side: side == null ? 3 : side, stroke: '#333', size: 70,
    grid: { stroke: side === 1 ? 'transparent' : PAL.grid, width: 1 },
    values: (u, vals) => vals.map((v) => (v == null ? '' : Math.abs(v) < 1e-3 && v !== 0 ? v.toExponential(1) : String(+v.toPrecision(4)))),
  });
  const s = (label, stroke, width, extra) => Object.assign({ label, stroke, width: width || 1.5, value: (u, v) => exact(v) }, extra || {});
  const tSeries = { label: 't (s)', value: (u, v) => exact(v) };
  const cols = (names) => [T].concat(names.map((n) => C[n]));

  const f5 = $('fig5-plots');
  makePlot(f5, '(a) endpoint x, y (m) against the desired x_ref, y_ref — the path in the plane is drawn above', {
    series: [tSeries, s(fileName.x_ref, PAL.ref, 6), s(fileName.y_ref, PAL.ref, 6, { dash: [10, 6] }), s(fileName.x, PAL.blue), s(fileName.y, PAL.red)],
    axes: [axisX, axisY('x, y (m)')],
  }, cols(['x_ref', 'y_ref', 'x', 'y']));
  makePlot(f5, '(b) control torques τ1, τ2 (N·m)', {
    series: [tSeries, s(fileName.tau1, PAL.blue), s(fileName.tau2, PAL.red)],
    axes: [axisX, axisY('torque (N·m)')],
  }, cols(['tau1', 'tau2']));
  {
    const series = [tSeries, s(fileName.e_xy + ' (this run)', PAL.purple, 2)];
    const data = cols(['e_xy']);
    const cmp = D.compare && D.compare.curves;
    if (cmp) {
      let k = 0;
      for (const [label, part, b64] of cmp.rows) {
        if (part !== 'arm') continue;
        series.push(s('compare: ' + label, ROW_COLOURS[k++ % 4], 1.2, { dash: [6, 4] }));
        data.push(padTo(decode(b64), N));
      }
    }
    makePlot(f5, '(c) endpoint error ‖p − p_d‖ (m)' + (cmp ? ', with compare’s arm rows (dashed)' : ''), {
      series, axes: [axisX, axisY('endpoint error (m)')],
    }, data);
  }
  makePlot(f5, '(d) joint angles q1, q2 against their reference (rad) — in run.csv, not in the paper’s Fig. 5', {
    series: [tSeries, s(fileName.q1_ref, PAL.ref, 6), s(fileName.q2_ref, PAL.ref, 6, { dash: [10, 6] }), s(fileName.q1, PAL.blue), s(fileName.q2, PAL.red)],
    axes: [axisX, axisY('angle (rad)')],
  }, cols(['q1_ref', 'q2_ref', 'q1', 'q2']));
  function padTo(arr, n) {
    const out = new Array(n);
    for (let k = 0; k < n; k++) out[k] = k < arr.length ? arr[k] : null;
    return out;
  }

  const f6 = $('fig6-plots');
  fingerIdx.forEach((f, j) => {
    makePlot(f6, '(' + String.fromCharCode(97 + j) + ') ' + D.fingers[f - 1] + ': force F' + f + ' against F_ref (N, left), pressure p' + f + ' (kPa, right)', {
      scales: { x: { time: false, range: () => [xRange[0], xRange[1]] }, y: {}, p: {} },
      series: [tSeries, s(fileName.F_ref, PAL.ref, 6), s(fileName['F' + f], PAL.blue, 1.8), s(fileName['p' + f], PAL.green, 1.5, { scale: 'p' })],
      axes: [axisX, axisY('force (N)'), axisY('pressure (kPa)', 'p', 1)],
    }, cols(['F_ref', 'F' + f, 'p' + f]));
  });
  if (D.compare && D.compare.curves) {
    const cmp = D.compare.curves;
    const series = [tSeries, s('max |F_i − F_ref| (this run)', PAL.purple, 2)];
    const data = [T, decode(cmp.run_force_error)];
    let k = 0;
    for (const [label, part, b64] of cmp.rows) {
      if (part !== 'hand') continue;
      series.push(s('compare: ' + label, ROW_COLOURS[k++ % 4], 1.2, { dash: [6, 4] }));
      data.push(padTo(decode(b64), N));
    }
    makePlot(f6, '(' + String.fromCharCode(97 + NF) + ') largest force error over the fingers (N), with compare’s hand rows (dashed)', {
      series, axes: [axisX, axisY('force error (N)')],
      scales: { x: { time: false, range: () => [xRange[0], xRange[1]] }, y: { distr: 3 } },
    }, data);
  }
  marks.plots = performance.now() - t0;
  function placeMarkers() {
    for (const u of plots) {
      if (!u.timeAxis) continue;
      const x = u.valToPos(T[state.i], 'x');
      u.marker.style.left = x + 'px';
      // Away from the mouse, a plot's legend reads the animation's sample.
      if (u.cursor.left == null || u.cursor.left < 0) u.setLegend({ idx: state.i });
      u.marker.style.display = x >= 0 && x <= u.over.clientWidth ? '' : 'none';
      if (u.stopMarker) {
        const xs = u.valToPos(D.outcome.t, 'x');
        u.stopMarker.style.left = xs + 'px';
        u.stopMarker.style.display = xs >= 0 && xs <= u.over.clientWidth ? '' : 'none';
      }
    }
  }

  // ---------------------------------------------------------------- driving it
  const slider = $('slider');
  slider.max = String(N - 1);
  function render() {
    drawArm();
    drawGauges();
    drawText();
    placeMarkers();
    if (String(state.i) !== slider.value) slider.value = String(state.i);
    slider.setAttribute('aria-valuetext', 't = ' + fix(T[state.i], 3) + ' s');
  }
  function setIndex(i) {
    state.i = Math.max(0, Math.min(N - 1, i | 0));
    state.simT = T[state.i];
    render();
  }
  const setTime = (t) => setIndex(indexAt(t));
  const playBtn = $('play');
  let last = null;
  function frame(now) {
    if (!state.playing) return;
    if (last != null) {
      state.simT += (now - last) / 1000 * state.speed;
      const i = indexAt(state.simT);
      if (i !== state.i) { state.i = i; render(); }
      if (state.i >= N - 1) { pause(); return; }
    }
    last = now;
    requestAnimationFrame(frame);
  }
  function play() {
    if (state.playing) return;
    if (state.i >= N - 1) setIndex(0);
    state.playing = true;
    state.simT = T[state.i];
    last = null;
    playBtn.textContent = '❚❚ pause';
    playBtn.setAttribute('aria-label', 'Pause');
    requestAnimationFrame(frame);
  }
  function pause() {
    state.playing = false;
    playBtn.textContent = '▶ play';
    playBtn.setAttribute('aria-label', 'Play');
  }
  playBtn.addEventListener('click', () => (state.playing ? pause() : play()));
  $('back').addEventListener('click', () => { pause(); setIndex(state.i - 1); });
  $('fwd').addEventListener('click', () => { pause(); setIndex(state.i + 1); });
  $('speed').addEventListener('change', (e) => { state.speed = parseFloat(e.target.value); });
  slider.addEventListener('input', () => { pause(); setIndex(parseInt(slider.value, 10)); });
  document.addEventListener('keydown', (e) => {
    const tag = (e.target && e.target.tagName) || '';
    if (tag === 'SELECT' || tag === 'TEXTAREA' || (tag === 'INPUT' && e.target !== slider)) return;
    if (e.target === slider && (e.key === 'ArrowLeft' || e.key === 'ArrowRight' || e.key === 'Home' || e.key === 'End')) return; // the slider steps itself
    if (e.key === 'ArrowRight') { pause(); setIndex(state.i + 1); e.preventDefault(); }
    else if (e.key === 'ArrowLeft') { pause(); setIndex(state.i - 1); e.preventDefault(); }
    else if (e.key === 'Home') { pause(); setIndex(0); e.preventDefault(); }
    else if (e.key === 'End') { pause(); setIndex(N - 1); e.preventDefault(); }
    else if (e.key === ' ' && tag !== 'BUTTON') { state.playing ? pause() : play(); e.preventDefault(); }
  });
  function resize() {
    layoutCanvas();
    for (const u of plots) {
      if (!u.timeAxis) continue;
      const w = Math.max(280, u.box.parentElement.clientWidth);
      if (Math.abs(w - u.width) > 2) u.setSize({ width: w, height: u.height });
    }
    render();
  }
  let pending = null;
  window.addEventListener('resize', () => { clearTimeout(pending); pending = setTimeout(resize, 100); });
  // The page's width also changes without a window resize (the vertical scrollbar appears
  // once the content is taller than the window): follow the main column's own width.
  if (window.ResizeObserver) {
    let lastW = 0;
    new ResizeObserver((entries) => {
      const w = Math.round(entries[0].contentRect.width);
      if (w !== lastW) { lastW = w; clearTimeout(pending); pending = setTimeout(resize, 100); }
    }).observe(document.querySelector('main'));
  }

  layoutCanvas();
  setIndex(0);
  window.armhand = {
    data: D, columns: C, state, rows: N, fileRow, setIndex, setTime, indexAt, play, pause,
    toCanvas, view, plots, endpointColour: ENDPOINT,
    marks,
    renderMs: performance.now() - t0, // this script, from parsing the data to the first frame
    firstRenderAt: performance.now(), // since navigation start
  };
  document.body.setAttribute('data-ready', '1');
})();
