// The two pages `arcmas serve` sends: the list of runs and campaigns, and one
// run's live figures. Self-contained (no request leaves the server: the
// Content-Security-Policy header forbids it), and every string from a run
// directory reaches the page through textContent, never as markup.
#pragma once

namespace arcmas::cli {

inline constexpr const char* kServeIndexPage = R"HTML(<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>arcmas serve</title>
<style>
body { font-family: sans-serif; margin: 1.5em; color: #222; }
table { border-collapse: collapse; font-size: 0.9em; }
th, td { padding: 0.25em 0.6em; border-bottom: 1px solid #ddd; text-align: left; }
.bar { width: 8em; height: 0.8em; background: #eee; display: inline-block; vertical-align: middle; }
.bar > span { display: block; height: 100%; background: #0072B2; }
.running { color: #0072B2; } .failed, .unreadable, .bad_input { color: #D55E00; } .complete { color: #009E73; }
.note { color: #666; font-size: 0.85em; }
</style></head><body>
<h1>arcmas serve</h1>
<p class="note" id="root"></p>
<h2>Campaigns</h2><table id="campaigns"><thead><tr><th>campaign</th><th>runs</th><th>by status</th></tr></thead><tbody></tbody></table>
<h2>Runs</h2><table id="runs"><thead><tr><th>run</th><th>scenario</th><th>architecture</th><th>seed</th><th>status</th>
<th>progress</th><th>ETA</th><th>metrics so far</th></tr></thead><tbody></tbody></table>
<p class="note">Read-only: this page reads the run directories and writes nothing into them. It refreshes every 2 s.</p>
<script>
function cell(row, text, cls) { const td = document.createElement('td'); td.textContent = text; if (cls) td.className = cls; row.appendChild(td); return td; }
function clock(s) { if (s === null || s === undefined) return ''; s = Math.round(s); const h = Math.floor(s / 3600), m = Math.floor(s % 3600 / 60);
  return h > 0 ? h + ' h ' + m + ' min' : (m > 0 ? m + ' min ' + (s % 60) + ' s' : s + ' s'); }
function metricsText(m) { if (!m) return ''; return Object.keys(m).slice(0, 4).map(k => k + ' ' + Number(m[k]).toPrecision(4)).join(', '); }
async function refresh() {
  const r = await fetch('api/runs'); const data = await r.json();
  document.getElementById('root').textContent = 'Folder: ' + data.root;
  const cb = document.querySelector('#campaigns tbody'); cb.replaceChildren();
  for (const c of data.campaigns) { const tr = document.createElement('tr'); cell(tr, c.path);
    cell(tr, c.runs + (c.planned !== undefined ? ' of ' + c.planned : ''));
    cell(tr, Object.keys(c.by_status).map(k => k + ' ' + c.by_status[k]).join(', ')); cb.appendChild(tr); }
  const rb = document.querySelector('#runs tbody'); rb.replaceChildren();
  for (const run of data.runs) { const tr = document.createElement('tr');
    const td = document.createElement('td'); const a = document.createElement('a');
    a.href = 'run?run=' + encodeURIComponent(run.path); a.textContent = run.path; td.appendChild(a); tr.appendChild(td);
    cell(tr, run.scenario || ''); cell(tr, (run.architecture || '') + (run.stand_in ? ' [emulated stand-in]' : ''));
    cell(tr, run.seed === null || run.seed === undefined ? '' : String(run.seed));
    cell(tr, run.status + (run.problem ? ': ' + run.problem : ''), run.status);
    const p = cell(tr, ''); const bar = document.createElement('span'); bar.className = 'bar';
    const fill = document.createElement('span'); fill.style.width = (100 * (run.progress || 0)).toFixed(1) + '%';
    bar.appendChild(fill); p.appendChild(bar); p.appendChild(document.createTextNode(' ' + (100 * (run.progress || 0)).toFixed(1) + ' %'));
    cell(tr, clock(run.eta_s)); cell(tr, metricsText(run.metrics)); rb.appendChild(tr); }
}
refresh(); setInterval(refresh, 2000);
</script></body></html>
)HTML";

// The run page, in three parts around what the server puts between them:
// the head (then the charting library's styles and the chart styles), the
// body up to the scripts (then uPlot and the chart script; without them, a
// note in place of its marker says why), and the page's own script.
inline constexpr const char* kServeRunHead = R"HTML(<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>arcmas serve: run</title>
<style>
body { font-family: sans-serif; margin: 1.5em; color: #222; }
canvas { display: block; }
#charts canvas { border: 1px solid #ddd; margin: 0.3em 0 1em 0; }
.note { color: #666; font-size: 0.85em; } label { margin-right: 0.8em; font-size: 0.85em; }
.notice { background: #fff4e5; border-left: 4px solid #E69F00; padding: 0.4em 0.8em; font-size: 0.9em; }
</style>
)HTML";

inline constexpr const char* kServeRunBody = R"HTML(</head><body>
<p><a href="./">all runs</a></p>
<h1 id="title"></h1>
<p id="status" class="note"></p>
<p class="note" id="how"></p>
<!--figures-note-->
<div id="arcmas-figures" class="arcmas-figures"></div>
<div id="pick"></div>
<div id="charts"></div>
<p class="note">The figures hold what the run has flushed so far and grow as it writes; read again every 2 s.</p>
)HTML";

// The live figures: the page reads the run's files by offset as they grow
// (trajectory.csv; agents/<name>.jsonl and supervisor.jsonl for the
// rasters), reduces them in the browser exactly as figure_data() does (the
// figures and colours named by /api/figure_layout, equal buckets of min,
// max and last value), and hands the figure data to the report's chart
// script, which keeps the time range shown and the series hidden while the
// figures grow. Without the chart script: one simple line per column.
inline constexpr const char* kServeRunScript = R"JS(
(function () {
'use strict';
const run = new URLSearchParams(location.search).get('run');
document.getElementById('title').textContent = run;
const charts = !!(window.uPlot && window.arcmasFigures);
const live = {charts: charts, rows: 0, offset: 0, last_t: null, layout: null, layout_error: null, data: null,
              draws: 0, status: null};
window.arcmasLive = live;

function csvSplit(line) {
  if (line.indexOf('"') < 0) return line.split(',');
  const out = []; let cur = '', q = false;
  for (let i = 0; i < line.length; ++i) { const c = line[i];
    if (q) { if (c === '"') { if (line[i + 1] === '"') { cur += '"'; ++i; } else q = false; } else cur += c; }
    else if (c === '"') q = true; else if (c === ',') { out.push(cur); cur = ''; } else cur += c; }
  out.push(cur); return out;
}
function num(cell) { return cell === undefined || cell === '' ? NaN : Number(cell); }

// One series over n equal buckets of [from, to]: min, max and last value.
function Reduction(from, to, n) {
  this.from = from; this.to = to; this.n = n;
  this.min = new Array(n).fill(null); this.max = new Array(n).fill(null); this.last = new Array(n).fill(null);
}
Reduction.prototype.bucket = function (t) {
  if (!(t >= this.from && t <= this.to)) return -1;
  return Math.min(Math.floor((t - this.from) / (this.to - this.from) * this.n), this.n - 1);
};
Reduction.prototype.centre = function (i) { return this.from + (i + 0.5) * (this.to - this.from) / this.n; };
Reduction.prototype.add = function (t, y) {
  if (!isFinite(y)) return; const b = this.bucket(t); if (b < 0) return;
  if (this.min[b] === null || y < this.min[b]) this.min[b] = y;
  if (this.max[b] === null || y > this.max[b]) this.max[b] = y;
  this.last[b] = y;
};
// A piecewise-constant series (each value holds until the next, the last until tEnd).
function reduceSteps(times, values, from, to, n, tEnd) {
  const r = new Reduction(from, to, n), w = (to - from) / n;
  for (let k = 0; k < times.length; ++k) {
    const a = Math.max(times[k], from), b = Math.min(k + 1 < times.length ? times[k + 1] : tEnd, to);
    if (!(a <= b)) continue;
    const first = r.bucket(a), last = r.bucket(b); if (first < 0 || last < 0) continue;
    for (let i = first; i <= last; ++i) {
      if (i > first && b <= from + i * w && k + 1 < times.length) break;
      r.add(Math.min(Math.max(r.centre(i), a), b), values[k]);
    }
  }
  return r;
}
function States() { this.times = []; this.values = []; }
States.prototype.add = function (t, v) { if (!this.values.length || this.values[this.values.length - 1] !== v) { this.times.push(t); this.values.push(v); } };
function spansOf(times, ids, tEnd, from, to) {
  const out = [];
  for (let k = 0; k < times.length; ++k) {
    const a = Math.max(times[k], from), b = Math.min(k + 1 < times.length ? times[k + 1] : tEnd, to);
    if (!(b > a)) continue;
    const last = out[out.length - 1];
    if (last && last[2] === ids[k] && last[1] === a) last[1] = b; else out.push([a, b, ids[k]]);
  }
  return out.map(s => [s[0] / 3600, s[1] / 3600, s[2]]);
}

// What has been read so far.
let header = null, idx = {}, reduced = {}, winners = {}, first = {}, varying = {};
const logs = {};  // file -> {offset, exists, records, states | supervisor}
let simpleCols = null;

function addTrajectory(text) {
  const L = live.layout;
  for (const line of text.split('\n')) {
    if (!line) continue;
    const f = csvSplit(line);
    if (header === null) {
      header = f; header.forEach((h, i) => { idx[h] = i; });
      if (charts) {
        const want = new Set();
        L.overlay.panels.forEach(p => { p.signals.forEach(s => want.add(s)); p.references.forEach(r => want.add(r.signal)); });
        want.forEach(s => { if (s in idx && s !== 't') reduced[s] = new Reduction(0, L.t_to_s, L.columns); });
        L.winners.forEach(mv => { if ((mv + '_winner') in idx) winners[mv] = new States(); });
      } else simpleStart();
      continue;
    }
    const t = num(f[0]); if (!isFinite(t)) continue;
    live.rows += 1; live.last_t = t;
    if (!charts) { simpleRow(f); continue; }
    for (const s in reduced) { const c = f[idx[s]]; reduced[s].add(t, num(c));
      if (!(s in first)) first[s] = c; else if (c !== first[s]) varying[s] = true; }
    for (const mv in winners) { const c = f[idx[mv + '_winner']]; winners[mv].add(t, c === '' || c === undefined ? L.none : c); }
  }
}

function addLog(name, text) {
  const g = logs[name], L = live.layout;
  for (const line of text.split('\n')) {
    if (!line.trim()) continue;
    let r; try { r = JSON.parse(line); } catch (e) { continue; }
    if (!r || typeof r !== 'object') continue;
    const t = typeof r.t === 'number' ? r.t : 0;
    g.records += 1;
    if (name === 'supervisor.jsonl') {
      const v = r.regime;
      g.states.add(t, v === null || v === undefined || v === '' ? L.none : (typeof v === 'string' ? v : JSON.stringify(v)));
      if (r.parameters && typeof r.parameters === 'object' && !Array.isArray(r.parameters))
        for (const p in r.parameters) if (typeof r.parameters[p] === 'number') {
          const q = g.parameters[p] || (g.parameters[p] = {t: [], v: []}); q.t.push(t); q.v.push(r.parameters[p]); }
    } else {
      let m = L.none;
      if (r.mode !== undefined && r.mode !== null && typeof r.mode === 'string' && r.mode !== '') m = r.mode;
      g.states.add(t, m);
    }
  }
}

function sortedStates(names) {
  const L = live.layout, out = []; let i = 0;
  [...names].sort().forEach(n => { if (n !== L.none) out.push({name: n, colour: L.palette[i++ % L.palette.length]}); });
  if (names.has(L.none)) out.push({name: L.none, colour: L.none_colour});
  return out;
}
function modeStates(names) {
  const L = live.layout, out = [], fixed = L.mode_colours.map(m => m[1]);
  const sorted = [...names].sort();
  sorted.forEach(n => L.mode_colours.forEach(m => { if (n === m[0]) out.push({name: n, colour: m[1]}); }));
  const spare = L.palette.filter(c => fixed.indexOf(c) < 0); let i = 0;
  sorted.forEach(n => { if (n === L.none || out.some(s => s.name === n)) return; out.push({name: n, colour: spare[i++ % spare.length]}); });
  if (names.has(L.none)) out.push({name: L.none, colour: L.none_colour});
  return out;
}
function indexOf(states, name) { const i = states.findIndex(s => s.name === name); return i < 0 ? states.length : i; }

// The figure data of what has been read, as figure_data() writes it for this run.
function figureData() {
  const L = live.layout, g = L.group, to = L.t_to_s, n = L.columns, end = live.last_t === null ? 0 : live.last_t;
  const axis = new Reduction(0, to, n), t = [];
  for (let i = 0; i < n; ++i) t.push(axis.centre(i) / 3600);
  const figures = [];
  const panels = [];
  L.overlay.panels.forEach(spec => {
    const signals = spec.signals.filter(s => spec.moving_only.indexOf(s) < 0 || varying[s]);
    if (!signals.length) return;
    const series = [];
    signals.forEach(s => { const r = reduced[s]; if (!r) return;
      series.push({group: g, signal: s, label: g + (signals.length > 1 ? ': ' + s : ''), kind: 'first_seed', seed: L.seed,
                   rows: live.rows, y: r.last, lo: r.min, hi: r.max}); });
    spec.references.forEach(ref => { const r = reduced[ref.signal]; if (!r) return;
      series.push({group: g, signal: ref.signal, label: ref.label, kind: 'reference', seed: L.seed, y: r.last, lo: r.min, hi: r.max}); });
    panels.push({title: spec.title, signals: signals, ylabel: spec.ylabel, unit: spec.unit, limits: spec.limits,
                 regions: spec.regions, t: t, series: series});
  });
  if (panels.length) figures.push({name: 'overlay', title: L.overlay.title, kind: 'series', panels: panels});

  const agents = L.agents.filter(a => logs['agents/' + a + '.jsonl'] && logs['agents/' + a + '.jsonl'].exists);
  if (agents.length) {
    const names = new Set();
    agents.forEach(a => logs['agents/' + a + '.jsonl'].states.values.forEach(v => names.add(v)));
    const states = modeStates(names);
    const rows = agents.map(a => { const s = logs['agents/' + a + '.jsonl'];
      return {group: g, label: g + ': ' + a, agent: a, records: s.records, decimated: false,
              spans: spansOf(s.states.times, s.states.values.map(v => indexOf(states, v)), end, 0, to)}; });
    figures.push({name: 'modes', title: 'agent modes', kind: 'raster', states: states, rows: rows});
  }
  const mvs = L.winners.filter(mv => winners[mv]);
  if (mvs.length) {
    const names = new Set();
    mvs.forEach(mv => winners[mv].values.forEach(v => names.add(v)));
    const states = sortedStates(names);
    const rows = mvs.map(mv => ({group: g, panel: mv, label: g + ': ' + mv, records: live.rows, decimated: false,
                                 spans: spansOf(winners[mv].times, winners[mv].values.map(v => indexOf(states, v)), end, 0, to)}));
    figures.push({name: 'winners', title: 'selector winners per MV', kind: 'raster', states: states, rows: rows});
  }
  const sup = logs['supervisor.jsonl'];
  if (sup && sup.exists) {
    const states = sortedStates(new Set(sup.states.values));
    figures.push({name: 'supervisor_regime', title: 'supervisor regime', kind: 'raster', states: states,
                  rows: [{group: g, label: g + ': regime', records: sup.records, decimated: false,
                          spans: spansOf(sup.states.times, sup.states.values.map(v => indexOf(states, v)), end, 0, to)}]});
    const ps = Object.keys(sup.parameters).sort();
    if (ps.length)
      figures.push({name: 'supervisor_parameters', title: 'supervisor parameters', kind: 'series', panels: ps.map(p => {
        const q = sup.parameters[p], r = reduceSteps(q.t, q.v, 0, to, n, end);
        return {title: p, signal: p, unit: '', limits: [], t: t,
                series: [{group: g, signal: p, label: g, kind: 'first_seed', seed: L.seed, rows: q.t.length, y: r.last, lo: r.min, hi: r.max}]};
      })});
  }
  return {format: 'arcmas-figure-data', version: 1, columns: n, t_from_h: 0, t_to_h: L.t_to_h, figures: figures};
}

async function chunk(file, offset) {
  const r = await fetch('api/file?run=' + encodeURIComponent(run) + '&file=' + encodeURIComponent(file) + '&offset=' + offset);
  if (!r.ok) throw new Error(await r.text());
  return r.json();
}
// Reads @p file from @p state.offset to what is flushed; false when nothing new.
async function readFile(file, state, add) {
  let grew = false;
  for (;;) {
    const c = await chunk(file, state.offset);
    state.exists = c.exists;
    if (c.text) { add(c.text); grew = true; }
    state.offset = c.next;
    if (c.at_end) return grew;
  }
}

const traj = {offset: 0, exists: false};
let figuresLive = null;
async function readNew(force) {
  if (charts && !live.layout) {
    const r = await fetch('api/figure_layout?run=' + encodeURIComponent(run));
    if (!r.ok) { live.layout_error = await r.text(); document.getElementById('how').textContent = live.layout_error; return; }
    live.layout = await r.json(); live.layout_error = null;
    document.getElementById('how').textContent = 'Drag across a plot to zoom its time axis (every plot follows), ' +
      'double-click to zoom out; click a legend entry to hide or show its series.';
    live.layout.agents.forEach(a => { logs['agents/' + a + '.jsonl'] = {offset: 0, exists: false, records: 0, states: new States()}; });
    logs['supervisor.jsonl'] = {offset: 0, exists: false, records: 0, states: new States(), parameters: {}};
  }
  let grew = await readFile('trajectory.csv', traj, addTrajectory);
  live.offset = traj.offset;
  if (charts) for (const name in logs) if (await readFile(name, logs[name], text => addLog(name, text))) grew = true;
  const s = await (await fetch('api/runs')).json();
  for (const x of s.runs) if (x.path === run) { live.status = x.status;
    document.getElementById('status').textContent = x.status + ', ' + (100 * x.progress).toFixed(1) + ' %' +
      (x.stand_in ? ', emulated LLM stand-in' : ''); }
  if (!grew && live.draws > 0 && !force) return;
  if (charts) {
    if (!header) return;
    live.data = figureData();
    live.data_offset = traj.offset;
    if (!figuresLive) figuresLive = window.arcmasFigures.live(document.getElementById('arcmas-figures'));
    figuresLive.update(live.data);
  } else simpleDraw();
  live.draws += 1;
}

// Without the chart script: one line per chosen column, drawn on a canvas.
let chosen = new Set();
const palette = ['#0072B2', '#E69F00', '#009E73', '#D55E00', '#56B4E9', '#CC79A7'];
function simpleStart() {
  simpleCols = {}; for (const h of header) simpleCols[h] = [];
  const box = document.getElementById('pick');
  const numeric = header.filter(h => h !== 't' && !h.endsWith('_winner'));
  numeric.slice(0, 3).forEach(h => chosen.add(h));
  for (const h of numeric) { const l = document.createElement('label'); const c = document.createElement('input');
    c.type = 'checkbox'; c.checked = chosen.has(h); c.onchange = () => { c.checked ? chosen.add(h) : chosen.delete(h); simpleDraw(); };
    l.appendChild(c); l.appendChild(document.createTextNode(' ' + h)); box.appendChild(l); }
}
function simpleRow(f) { for (let i = 0; i < header.length; ++i) simpleCols[header[i]].push(num(f[i])); }
function simpleDraw() {
  const box = document.getElementById('charts'); box.replaceChildren();
  if (!simpleCols) return; const t = simpleCols['t']; if (!t || t.length === 0) return;
  let k = 0;
  for (const h of chosen) {
    const y = simpleCols[h]; const cap = document.createElement('div'); cap.textContent = h; box.appendChild(cap);
    const cv = document.createElement('canvas'); cv.width = 900; cv.height = 180; box.appendChild(cv);
    const g = cv.getContext('2d'); let lo = Infinity, hi = -Infinity;
    for (const v of y) if (isFinite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
    if (!(hi > lo)) { hi = lo + 1; lo = lo - 1; }
    const t0 = t[0], t1 = Math.max(t[t.length - 1], t0 + 1);
    const sy = v => cv.height - 1 - (v - lo) / (hi - lo) * (cv.height - 2);
    g.strokeStyle = palette[k++ % palette.length]; g.beginPath();
    // One vertical stroke per pixel column (its min to its max), so a long run draws fast.
    let col = -1, cmin = 0, cmax = 0;
    for (let i = 0; i < t.length; ++i) { const x = Math.floor((t[i] - t0) / (t1 - t0) * (cv.width - 1));
      if (x !== col) { if (col >= 0) { g.moveTo(col + 0.5, sy(cmin)); g.lineTo(col + 0.5, sy(cmax) - 0.5); }
        col = x; cmin = cmax = y[i]; } else { cmin = Math.min(cmin, y[i]); cmax = Math.max(cmax, y[i]); } }
    if (col >= 0) { g.moveTo(col + 0.5, sy(cmin)); g.lineTo(col + 0.5, sy(cmax) - 0.5); }
    g.stroke(); g.fillStyle = '#666'; g.font = '11px sans-serif';
    g.fillText(hi.toPrecision(5), 4, 12); g.fillText(lo.toPrecision(5), 4, cv.height - 4);
    g.fillText('t = ' + t0 + ' to ' + t[t.length - 1] + ' s', cv.width - 200, cv.height - 4);
  }
}

let busy = false;
async function poll() {
  if (busy) return;  // the last poll is still reading
  busy = true;
  try { await readNew(); } catch (e) { document.getElementById('status').textContent = String(e); }
  finally { busy = false; }
}
// Everything read again to the end and drawn, once the poll under way is done.
live.refresh = async function () {
  while (busy) await new Promise(r => setTimeout(r, 50));
  busy = true;
  try { await readNew(true); } finally { busy = false; }
  return live.draws;
};
poll(); setInterval(poll, 2000);
})();
)JS";

}  // namespace arcmas::cli
