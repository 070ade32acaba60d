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

inline constexpr const char* kServeRunPage = R"HTML(<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>arcmas serve: run</title>
<style>
body { font-family: sans-serif; margin: 1.5em; color: #222; }
canvas { border: 1px solid #ddd; display: block; margin: 0.3em 0 1em 0; }
.note { color: #666; font-size: 0.85em; } label { margin-right: 0.8em; font-size: 0.85em; }
</style></head><body>
<p><a href="./">all runs</a></p>
<h1 id="title"></h1>
<p id="status" class="note"></p>
<div id="pick"></div>
<div id="charts"></div>
<p class="note">The figures hold what the run has flushed so far and grow as it writes; refreshed every 2 s.</p>
<script>
const run = new URLSearchParams(location.search).get('run');
document.getElementById('title').textContent = run;
let header = null, offset = 0, rest = '', cols = {}, chosen = new Set();
const palette = ['#0072B2', '#E69F00', '#009E73', '#D55E00', '#56B4E9', '#CC79A7'];
function addRows(text) {
  const lines = (rest + text).split('\n'); rest = lines.pop();
  for (const line of lines) { if (!line) continue; const f = line.split(',');
    if (header === null) { header = f; for (const h of header) cols[h] = []; pickers(); continue; }
    for (let i = 0; i < header.length; ++i) cols[header[i]].push(Number(f[i])); }
}
function pickers() {
  const box = document.getElementById('pick');
  const numeric = header.filter(h => h !== 't' && !h.endsWith('_winner'));
  numeric.slice(0, 3).forEach(h => chosen.add(h));
  for (const h of numeric) { const l = document.createElement('label'); const c = document.createElement('input');
    c.type = 'checkbox'; c.checked = chosen.has(h); c.onchange = () => { c.checked ? chosen.add(h) : chosen.delete(h); draw(); };
    l.appendChild(c); l.appendChild(document.createTextNode(' ' + h)); box.appendChild(l); }
}
function draw() {
  const charts = document.getElementById('charts'); charts.replaceChildren();
  if (!header) return; const t = cols['t']; if (!t || t.length === 0) return;
  let k = 0;
  for (const h of chosen) {
    const y = cols[h]; const cap = document.createElement('div'); cap.textContent = h; charts.appendChild(cap);
    const cv = document.createElement('canvas'); cv.width = 900; cv.height = 180; charts.appendChild(cv);
    const g = cv.getContext('2d'); let lo = Infinity, hi = -Infinity;
    for (const v of y) if (isFinite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
    if (!(hi > lo)) { hi = lo + 1; lo = lo - 1; }
    const t0 = t[0], t1 = Math.max(t[t.length - 1], t0 + 1);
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
    function sy(v) { return cv.height - 1 - (v - lo) / (hi - lo) * (cv.height - 2); }
  }
}
let busy = false;
async function poll() {
  if (busy) return;  // the last poll is still reading
  busy = true;
  try { await readNew(); } finally { busy = false; }
}
async function readNew() {
  for (;;) { const r = await fetch('api/trajectory?run=' + encodeURIComponent(run) + '&offset=' + offset);
    if (!r.ok) { document.getElementById('status').textContent = await r.text(); return; }
    const c = await r.json(); addRows(c.text); offset = c.next; if (c.at_end) break; }
  const s = await (await fetch('api/runs')).json();
  for (const x of s.runs) if (x.path === run) document.getElementById('status').textContent =
    x.status + ', ' + (100 * x.progress).toFixed(1) + ' %' + (x.stand_in ? ', emulated LLM stand-in' : '');
  draw();
}
poll(); setInterval(poll, 2000);
</script></body></html>
)HTML";

}  // namespace arcmas::cli
