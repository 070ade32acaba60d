// The chart script and styles of the interactive report figures, kept as
// text so that the page inlines them and serve's pages can reuse them. The
// script reads the figure data from #arcmas-figure-data and draws into
// #arcmas-figures with uPlot: linked time axes, hover read-outs, a legend
// column whose entries toggle series, rasters drawn from their spans, SVG
// and PNG export; window.arcmasCharts exposes the plots to the tests.
#include "report/box_plot.hpp"
#include "report/interactive_figures.hpp"

namespace arcmas {

const char* report_charts_js() {
  return R"js((function () {
  'use strict';
  // The interactive figures, drawn with uPlot from figure data (the layout
  // of figure_data.json, version 1): report.html's from the data inlined
  // beside this script, `arcmas serve`'s from the data its run page builds
  // as the run writes (window.arcmasFigures.live).
  var PALETTE = ['#0072B2', '#E69F00', '#009E73', '#CC79A7', '#56B4E9', '#D55E00', '#000000', '#F0E442'];
  var DASHES = [[], [6, 3], [2, 2], [8, 3, 2, 3]];
  var PLOT_W = 820, PANEL_H = 240, RASTER_ROW_H = 22;

  function el(tag, cls, text) {
    var e = document.createElement(tag);
    if (cls) e.className = cls;
    if (text !== undefined) e.textContent = text;
    return e;
  }
  function alpha(hex, a) {
    var n = parseInt(hex.slice(1), 16);
    return 'rgba(' + (n >> 16 & 255) + ',' + (n >> 8 & 255) + ',' + (n & 255) + ',' + a + ')';
  }
  function fmtNum(v) {
    if (v === null || v === undefined || !isFinite(v)) return '–';
    var a = Math.abs(v);
    return (a !== 0 && (a >= 1e5 || a < 1e-3)) ? v.toExponential(3) : (+v.toPrecision(5)).toString();
  }
  function kindText(s) {
    if (s.kind === 'reference') return 'reference';
    return s.kind === 'seed_median' ? 'median of ' + s.seeds + ' seeds' : 'seed ' + s.seed;
  }
  function entryKey(s) { return s.group + '\u0000' + s.signal + '\u0000' + s.kind; }
  function download(url, name) {
    var a = document.createElement('a');
    a.href = url; a.download = name;
    document.body.appendChild(a); a.click(); a.remove();
  }

  // Every figure of @p data drawn into @p root; the handle lists the plots
  // and figures and can take new data of the same shape in place.
  function drawFigures(root, data) {
  var plots = [], figures = [], syncing = false;

  // Every time axis follows the one the user zoomed or panned.
  function syncX(u) {
    if (syncing) return;
    syncing = true;
    var min = u.scales.x.min, max = u.scales.x.max;
    plots.forEach(function (p) {
      if (p.u !== u && (p.u.scales.x.min !== min || p.u.scales.x.max !== max)) p.u.setScale('x', {min: min, max: max});
    });
    syncing = false;
  }

  var leftAxis = 70;
  data.figures.forEach(function (f) {
    if (f.kind === 'raster') f.rows.forEach(function (r) { leftAxis = Math.max(leftAxis, Math.min(260, 12 + 7 * r.label.length)); });
  });

  function baseOpts(title, height) {
    return {
      title: title, width: PLOT_W, height: height,
      legend: {show: false},
      cursor: {sync: {key: 'arcmas-t'}, drag: {x: true, y: false}},
      scales: {x: {time: false, min: data.t_from_h, max: data.t_to_h}},
      hooks: {setScale: [function (u, key) { if (key === 'x') syncX(u); }]},
    };
  }

  function seriesPanel(fig, p, colourOf, legend) {
    var cols = [p.t], series = [{label: 'time [h]'}], bands = [], mains = [];
    p.series.forEach(function (s) {
      var c = s.kind === 'reference' ? '#555555' : colourOf(s), dash = DASHES[s.kind === 'seed_median' ? 1 : s.kind === 'reference' ? 2 : 0];
      var label = s.group + ': ' + s.signal + ' — ' + kindText(s);
      var idx = series.length;
      series.push({label: label, stroke: c, width: s.kind === 'seed_median' ? 1.5 : 1.2, dash: dash,
                   points: {show: false}, spanGaps: false});
      cols.push(s.y);
      var ids = [idx];
      if (s.lo && s.hi) {
        series.push({label: label + ' min', stroke: 'transparent', width: 0, points: {show: false}});
        cols.push(s.lo);
        series.push({label: label + ' max', stroke: 'transparent', width: 0, points: {show: false}});
        cols.push(s.hi);
        bands.push({series: [idx + 2, idx + 1], fill: alpha(c, s.kind === 'seed_median' ? 0.16 : s.kind === 'reference' ? 0.08 : 0.28)});
        ids.push(idx + 1, idx + 2);
      }
      mains.push({idx: idx, s: s, label: label});
      legend.add(s, label, c, dash);
      legend.bind(entryKey(s), ids);
    });
    var readout = el('div', 'arcmas-readout', '\u00a0');
    var opts = baseOpts(p.title, PANEL_H);
    opts.series = series;
    opts.bands = bands;
    var ylabel = p.signal || p.ylabel || '';
    opts.axes = [{label: 'time [h]'}, {label: ylabel + (p.unit && ylabel.indexOf('[') < 0 ? ' [' + p.unit + ']' : ''), labelSize: 30, size: leftAxis}];
    opts.hooks.setCursor = [function (u) {
      var i = u.cursor.idx;
      if (i === null || i === undefined) { readout.textContent = '\u00a0'; return; }
      var parts = ['t = ' + fmtNum(p.t[i]) + ' h'];
      mains.forEach(function (m) {
        if (u.series[m.idx].show) parts.push(m.s.group + ' ' + m.s.signal + (m.s.kind === 'seed_median' ? ' (median)' : m.s.kind === 'reference' ? ' (reference)' : '') + ': ' + fmtNum(m.s.y[i]));
      });
      readout.textContent = parts.join(' · ');
    }];
    opts.hooks.draw = [function (u) {
      // Where each label went (CSS pixels of the plot's canvas), for the page tests.
      var labels = u.arcmasLimitLabels = [];
      (p.limits || []).forEach(function (l) {
        var y = u.valToPos(l.y, 'y', true);
        if (y < u.bbox.top || y > u.bbox.top + u.bbox.height) return;
        var ctx = u.ctx;
        ctx.save();
        ctx.strokeStyle = '#555'; ctx.setLineDash([4, 4]); ctx.lineWidth = 1;
        ctx.beginPath(); ctx.moveTo(u.bbox.left, y); ctx.lineTo(u.bbox.left + u.bbox.width, y); ctx.stroke();
        // The label inside the plot area at its right end, clear of the
        // value axis on the left; below the line where above would leave
        // the area. uPlot leaves the axes' text alignment set, so set ours.
        var r = devicePixelRatio, below = y - 13 * r < u.bbox.top;
        ctx.fillStyle = '#555'; ctx.font = (11 * r) + 'px sans-serif';
        ctx.textAlign = 'right'; ctx.textBaseline = below ? 'top' : 'bottom';
        var lx = u.bbox.left + u.bbox.width - 4 * r, ly = below ? y + 2 * r : y - 2 * r;
        ctx.fillText(l.label, lx, ly);
        var w = ctx.measureText(l.label).width, top = below ? ly : ly - 11 * r;
        labels.push({label: l.label, left: (lx - w) / r, right: lx / r, top: top / r, bottom: (top + 11 * r) / r});
        ctx.restore();
      });
    }];
    var holder = el('div', 'arcmas-panel');
    holder.appendChild(readout);
    var u = new uPlot(opts, cols, holder);
    // The columns again, from the panel's arrays as they are now (update).
    function columns() {
      var c = [p.t];
      p.series.forEach(function (s) { c.push(s.y); if (s.lo && s.hi) c.push(s.lo, s.hi); });
      return c;
    }
    return {holder: holder, u: u, panel: p, mains: mains, columns: columns};
  }

  function rasterPanel(fig, legend) {
    var n = fig.rows.length;
    var readout = el('div', 'arcmas-readout', '\u00a0');
    var opts = baseOpts(undefined, 90 + RASTER_ROW_H * Math.max(1, n));
    opts.series = [{label: 'time [h]'}, {label: 'rows', stroke: 'transparent', points: {show: false}}];
    opts.scales.y = {auto: false, range: [0, Math.max(1, n)]};
    opts.axes = [{label: 'time [h]'}, {
      label: ' ', labelSize: 30, size: leftAxis,
      splits: function () { return fig.rows.map(function (_, i) { return n - i - 0.5; }); },
      values: function (u, splits) { return splits.map(function (v) { var r = fig.rows[Math.round(n - 0.5 - v)]; return r ? r.label : ''; }); },
      grid: {show: false},
    }];
    opts.hooks.draw = [function (u) {
      var ctx = u.ctx, b = u.bbox;
      ctx.save();
      ctx.beginPath(); ctx.rect(b.left, b.top, b.width, b.height); ctx.clip();
      fig.rows.forEach(function (r, i) {
        var y0 = u.valToPos(n - i, 'y', true), y1 = u.valToPos(n - i - 1, 'y', true);
        r.spans.forEach(function (s) {
          var x0 = u.valToPos(s[0], 'x', true), x1 = u.valToPos(s[1], 'x', true);
          if (x1 < b.left || x0 > b.left + b.width) return;
          var st = fig.states[s[2]];
          ctx.fillStyle = st ? st.colour : '#cccccc';
          ctx.fillRect(x0, y0 + 2, Math.max(1, x1 - x0), y1 - y0 - 4);
        });
      });
      ctx.restore();
    }];
    opts.hooks.setCursor = [function (u) {
      var l = u.cursor.left;
      if (l === null || l === undefined || l < 0) { readout.textContent = '\u00a0'; return; }
      var t = u.posToVal(l, 'x'), parts = ['t = ' + fmtNum(t) + ' h'];
      fig.rows.forEach(function (r) {
        var st = '–';
        for (var k = 0; k < r.spans.length; ++k) if (r.spans[k][0] <= t && t < r.spans[k][1]) { st = (fig.states[r.spans[k][2]] || {name: '?'}).name; break; }
        parts.push(r.label + ': ' + st);
      });
      readout.textContent = parts.join(' · ');
    }];
    fig.states.forEach(function (st) { legend.swatch(st.name, st.colour); });
    var holder = el('div', 'arcmas-panel');
    holder.appendChild(readout);
    var u = new uPlot(opts, [[data.t_from_h, data.t_to_h], [null, null]], holder);
    return {holder: holder, u: u, raster: fig};
  }

  // The legend: its own column beside the panels, never over them; entries
  // grouped by architecture, one per signal and kind, each a toggle.
  function Legend(box) {
    var groups = {}, entries = {};
    this.box = box;
    this.add = function (s, label, colour, dash) {
      var k = entryKey(s);
      if (entries[k]) return;
      if (!groups[s.group]) {
        var g = el('div', 'arcmas-legend-group');
        g.appendChild(el('div', 'arcmas-legend-head', s.group));
        box.appendChild(g);
        groups[s.group] = g;
      }
      var b = el('button', 'arcmas-legend-entry');
      b.type = 'button';
      var sw = el('span', 'arcmas-swatch');
      sw.style.borderTop = '3px ' + (dash.length ? 'dashed ' : 'solid ') + colour;
      b.appendChild(sw);
      b.appendChild(document.createTextNode(s.signal + ' — ' + kindText(s)));
      b.title = label;
      b.setAttribute('aria-pressed', 'true');
      entries[k] = {button: b, bound: [], show: true, label: label, colour: colour, dash: dash};
      b.addEventListener('click', function () { toggle(k); });
      groups[s.group].appendChild(b);
    };
    this.bind = function (k, ids) { entries[k].bound.push({u: null, ids: ids}); };
    this.attach = function (u) { Object.keys(entries).forEach(function (k) { entries[k].bound.forEach(function (b) { if (!b.u) b.u = u; }); }); };
    this.swatch = function (name, colour) {
      var b = el('div', 'arcmas-legend-state');
      var sw = el('span', 'arcmas-swatch-box');
      sw.style.background = colour;
      b.appendChild(sw);
      b.appendChild(document.createTextNode(name));
      box.appendChild(b);
    };
    function toggle(k, show) {
      var e = entries[k];
      e.show = show === undefined ? !e.show : show;
      e.button.setAttribute('aria-pressed', e.show ? 'true' : 'false');
      e.button.classList.toggle('off', !e.show);
      e.bound.forEach(function (b) { b.ids.forEach(function (i) { b.u.setSeries(i, {show: e.show}); }); });
    }
    this.entries = entries;
    this.set = function (k, show) { if (entries[k] && entries[k].show !== show) toggle(k, show); };
  }

  // SVG of the figure as it is shown: the current time range, the series shown.
  function figureSVG(F) {
    var esc = function (s) { return String(s).replace(/&/g, '&amp;').replace(/</g, '&lt;').replace(/>/g, '&gt;').replace(/"/g, '&quot;'); };
    var legendW = 300, y = 30, parts = [];
    parts.push('<text x="8" y="20" font-weight="bold">' + esc(F.fig.title || F.fig.name) + '</text>');
    F.plots.forEach(function (P) {
      var u = P.u, r = window.devicePixelRatio || 1;
      var L = u.bbox.left / r, T = u.bbox.top / r, Wd = u.bbox.width / r, H = u.bbox.height / r;
      var X = function (v) { return (L + u.valToPos(v, 'x')).toFixed(1); };
      var Y = function (v) { return (y + T + u.valToPos(v, 'y')).toFixed(1); };
      parts.push('<g><text x="' + L + '" y="' + (y + T - 6) + '">' + esc(P.panel ? P.panel.title : P.raster.title) + '</text>');
      parts.push('<rect x="' + L + '" y="' + (y + T) + '" width="' + Wd + '" height="' + H + '" fill="none" stroke="#888"/>');
      var x0 = u.scales.x.min, x1 = u.scales.x.max;
      for (var k = 0; k <= 5; ++k) {
        var tv = x0 + (x1 - x0) * k / 5;
        parts.push('<text x="' + X(tv) + '" y="' + (y + T + H + 14) + '" text-anchor="middle">' + esc(fmtNum(tv)) + '</text>');
      }
      parts.push('<clipPath id="c' + y + '"><rect x="' + L + '" y="' + (y + T) + '" width="' + Wd + '" height="' + H + '"/></clipPath><g clip-path="url(#c' + y + ')">');
      if (P.panel) {
        var y0 = u.scales.y.min, y1 = u.scales.y.max;
        for (var j = 0; j <= 4; ++j) {
          var yv = y0 + (y1 - y0) * j / 4;
          parts.push('<text x="' + (L - 4) + '" y="' + Y(yv) + '" text-anchor="end">' + esc(fmtNum(yv)) + '</text>');
        }
        var t = P.panel.t;
        var inRange = function (i) { return t[i] >= x0 - (x1 - x0) * 0.01 && t[i] <= x1 + (x1 - x0) * 0.01; };
        P.mains.forEach(function (m) {
          if (!u.series[m.idx].show) return;
          var c = u.series[m.idx]._stroke || u.series[m.idx].stroke, s = m.s;
          if (typeof c === 'function') c = c(u, m.idx);
          if (s.lo && s.hi) {
            var top = [], bot = [];
            for (var i = 0; i < t.length; ++i) if (inRange(i) && s.lo[i] !== null && s.hi[i] !== null) { top.push(X(t[i]) + ',' + Y(s.hi[i])); bot.unshift(X(t[i]) + ',' + Y(s.lo[i])); }
            if (top.length) parts.push('<polygon points="' + top.concat(bot).join(' ') + '" fill="' + c + '" fill-opacity="0.2" stroke="none"/>');
          }
          var pts = [];
          for (var q = 0; q < t.length; ++q) if (inRange(q) && s.y[q] !== null) pts.push(X(t[q]) + ',' + Y(s.y[q]));
          parts.push('<polyline points="' + pts.join(' ') + '" fill="none" stroke="' + c + '" stroke-width="1.2"' + (s.kind === 'seed_median' ? ' stroke-dasharray="6 3"' : s.kind === 'reference' ? ' stroke-dasharray="2 2"' : '') + '/>');
        });
        (P.panel.limits || []).forEach(function (l) {
          parts.push('<line x1="' + L + '" x2="' + (L + Wd) + '" y1="' + Y(l.y) + '" y2="' + Y(l.y) + '" stroke="#555" stroke-dasharray="4 4"/>');
          var below = +Y(l.y) - 13 < y + T;
          parts.push('<text x="' + (L + Wd - 4) + '" y="' + (+Y(l.y) + (below ? 12 : -3)).toFixed(1) + '" text-anchor="end" fill="#555">' + esc(l.label) + '</text>');
        });
      } else {
        var n = P.raster.rows.length;
        P.raster.rows.forEach(function (row, i) {
          row.spans.forEach(function (s) {
            if (s[1] < x0 || s[0] > x1) return;
            var st = P.raster.states[s[2]];
            var ya = +Y(n - i), yb = +Y(n - i - 1);
            parts.push('<rect x="' + X(s[0]) + '" y="' + (ya + 2).toFixed(1) + '" width="' + Math.max(0.5, X(s[1]) - X(s[0])).toFixed(1) + '" height="' + Math.max(1, yb - ya - 4).toFixed(1) + '" fill="' + (st ? st.colour : '#ccc') + '"/>');
          });
        });
      }
      parts.push('</g>');
      if (P.raster) P.raster.rows.forEach(function (row, i) {
        var n2 = P.raster.rows.length;
        parts.push('<text x="' + (L - 4) + '" y="' + (+Y(n2 - i - 0.5) + 4).toFixed(1) + '" text-anchor="end">' + esc(row.label) + '</text>');
      });
      parts.push('</g>');
      y += u.height + 10;
    });
    var ly = 40, lx = PLOT_W + 20;
    F.legend.box.querySelectorAll('.arcmas-legend-head, .arcmas-legend-entry, .arcmas-legend-state').forEach(function (e) {
      var off = e.classList.contains('off');
      parts.push('<text x="' + lx + '" y="' + ly + '"' + (e.classList.contains('arcmas-legend-head') ? ' font-weight="bold"' : '') + (off ? ' fill="#aaa"' : '') + '>' + esc(e.textContent) + '</text>');
      ly += 16;
    });
    var h = Math.max(y, ly) + 10;
    return '<svg xmlns="http://www.w3.org/2000/svg" width="' + (PLOT_W + legendW) + '" height="' + h + '" font-family="sans-serif" font-size="11">' +
           '<rect width="100%" height="100%" fill="#fff"/>' + parts.join('') + '</svg>';
  }

  function figurePNG(F) {
    var r = window.devicePixelRatio || 1, legendW = 300 * r, y = 30 * r, h = 30 * r;
    F.plots.forEach(function (P) { h += P.u.ctx.canvas.height + 10 * r; });
    var items = F.legend.box.querySelectorAll('.arcmas-legend-head, .arcmas-legend-entry, .arcmas-legend-state');
    h = Math.max(h, (40 + 16 * items.length) * r);
    var c = document.createElement('canvas');
    c.width = PLOT_W * r + legendW; c.height = h;
    var ctx = c.getContext('2d');
    ctx.fillStyle = '#fff'; ctx.fillRect(0, 0, c.width, c.height);
    ctx.fillStyle = '#222'; ctx.font = 'bold ' + (13 * r) + 'px sans-serif';
    ctx.fillText(F.fig.title || F.fig.name, 8 * r, 20 * r);
    F.plots.forEach(function (P) { ctx.drawImage(P.u.ctx.canvas, 0, y); y += P.u.ctx.canvas.height + 10 * r; });
    var ly = 40 * r;
    items.forEach(function (e) {
      ctx.font = (e.classList.contains('arcmas-legend-head') ? 'bold ' : '') + (11 * r) + 'px sans-serif';
      ctx.fillStyle = e.classList.contains('off') ? '#aaa' : '#222';
      ctx.fillText(e.textContent, PLOT_W * r + 20 * r, ly);
      ly += 16 * r;
    });
    return c.toDataURL('image/png');
  }

  data.figures.forEach(function (fig) {
    var sec = el('section', 'arcmas-figure');
    sec.id = 'figure-' + fig.name;
    sec.dataset.figure = fig.name;
    var head = el('div', 'arcmas-figure-head');
    head.appendChild(el('h3', null, fig.title || fig.name));
    var bsvg = el('button', 'arcmas-export', 'SVG'), bpng = el('button', 'arcmas-export', 'PNG');
    bsvg.type = bpng.type = 'button';
    head.appendChild(bsvg); head.appendChild(bpng);
    sec.appendChild(head);
    var body = el('div', 'arcmas-figure-body'), col = el('div', 'arcmas-panels'), lbox = el('div', 'arcmas-legend');
    body.appendChild(col); body.appendChild(lbox); sec.appendChild(body);
    root.appendChild(sec);
    var legend = new Legend(lbox), F = {fig: fig, el: sec, legend: legend, plots: []};
    if (fig.kind === 'raster') {
      var P = rasterPanel(fig, legend);
      col.appendChild(P.holder);
      F.plots.push(P);
    } else {
      var colours = {}, next = 0;
      var colourOf = function (s) {
        var k = s.group + '\u0000' + s.signal;
        if (!(k in colours)) colours[k] = PALETTE[next++ % PALETTE.length];
        return colours[k];
      };
      (fig.panels || []).forEach(function (p) {
        var Q = seriesPanel(fig, p, colourOf, legend);
        legend.attach(Q.u);
        col.appendChild(Q.holder);
        F.plots.push(Q);
      });
      lbox.appendChild(el('div', 'arcmas-legend-note', 'Solid: the first seed, its band the min–max within each ' +
                          'column; dashed: the median over seeds, its band their min–max.'));
    }
    F.plots.forEach(function (p) { plots.push({figure: fig.name, u: p.u}); });
    bsvg.addEventListener('click', function () { download('data:image/svg+xml;charset=utf-8,' + encodeURIComponent(figureSVG(F)), fig.name + '.svg'); });
    bpng.addEventListener('click', function () { download(figurePNG(F), fig.name + '.png'); });
    figures.push(F);
  });

  // @p next, data of the same shape (shapeOf), put into the plots as they
  // stand: the time range shown and the series hidden stay as they are.
  function update(next) {
    figures.forEach(function (F, i) {
      var nf = next.figures[i];
      if (F.fig.kind === 'raster') {
        F.fig.rows.forEach(function (r, k) { r.spans = nf.rows[k].spans; });
        F.plots.forEach(function (P) { P.u.redraw(false); });
        return;
      }
      F.plots.forEach(function (P, j) {
        var p = P.panel, np = nf.panels[j];
        p.t = np.t;
        p.series.forEach(function (s, k) { s.y = np.series[k].y; if (s.lo && s.hi) { s.lo = np.series[k].lo; s.hi = np.series[k].hi; } });
        var min = P.u.scales.x.min, max = P.u.scales.x.max;
        P.u.setData(P.columns());
        P.u.setScale('x', {min: min, max: max});
      });
    });
  }

  return {
    plots: plots, figures: figures, data: data, update: update,
    exportFigure: function (name, format) {
      var F = figures.filter(function (f) { return f.fig.name === name; })[0];
      return format === 'svg' ? figureSVG(F) : figurePNG(F);
    },
  };
  }

  // What must match for new data to go into the plots in place: the
  // window, the figures, panels, series, limits, raster rows and states.
  function shapeOf(data) {
    return JSON.stringify([data.t_from_h, data.t_to_h, data.figures.map(function (f) {
      return f.kind === 'raster'
          ? [f.name, f.states, f.rows.map(function (r) { return r.label; })]
          : [f.name, f.title, f.panels.map(function (p) {
              return [p.title, p.limits || [], p.series.map(function (s) { return [entryKey(s), !!(s.lo && s.hi), s.label]; })];
            })];
    })]);
  }

  function notice(box, e) {
    var p = document.createElement('p');
    p.className = 'notice';
    p.textContent = 'The interactive figures could not be drawn: ' + e;
    box.appendChild(p);
  }

  // Figures that grow: each update() takes the whole figure data as it is
  // now; of the same shape it goes into the plots in place, else they are
  // drawn again, keeping the time range shown and the series hidden.
  function liveFigures(root) {
    var cur = null, shape = null;
    return {
      update: function (data) {
        var s = shapeOf(data);
        if (cur && s === shape) { cur.update(data); return cur; }
        var hidden = [], range = null;
        if (cur) {
          cur.figures.forEach(function (F) {
            Object.keys(F.legend.entries).forEach(function (k) { if (!F.legend.entries[k].show) hidden.push([F.fig.name, k]); });
          });
          var x = cur.plots.length ? cur.plots[0].u.scales.x : null;
          if (x && (x.min !== cur.data.t_from_h || x.max !== cur.data.t_to_h)) range = [x.min, x.max];
          cur.plots.forEach(function (p) { p.u.destroy(); });
        }
        root.replaceChildren();
        cur = drawFigures(root, data);
        shape = s;
        hidden.forEach(function (h) { cur.figures.forEach(function (F) { if (F.fig.name === h[0]) F.legend.set(h[1], false); }); });
        if (range && cur.plots.length) cur.plots[0].u.setScale('x', {min: range[0], max: range[1]});
        window.arcmasCharts = cur;
        return cur;
      },
    };
  }

  window.arcmasFigures = {draw: drawFigures, live: liveFigures};
  var src = document.getElementById('arcmas-figure-data');
  if (src) {
    var box = document.getElementById('arcmas-figures');
    try {
      window.arcmasCharts = drawFigures(box, JSON.parse(src.textContent));
    } catch (e) {
      if (box) notice(box, e);
      console.error(e);
    }
  }
})();
)js";
}

const char* report_box_plots_js() {
  return R"js((function () {
  'use strict';
  // collect's box plots with uPlot: the value axis zooms by dragging (a
  // double-click zooms out), hovering a dot names its run and seed.
  try {
    var data = JSON.parse(document.getElementById('arcmas-box-data').textContent);
    var nodes = document.querySelectorAll('.arcmas-box-plot');
    window.arcmasBoxPlots = [];
    nodes.forEach(function (node) {
      var d = data[+node.dataset.box], n = d.groups.length, readout = document.createElement('div');
      readout.className = 'arcmas-readout';
      readout.textContent = '\u00a0';
      var hit = null, R = 6, pad = (d.hi - d.lo) * 0.05, x0 = d.lo - pad, x1 = d.hi + pad;
      var rowY = function (u, i) { return u.valToPos(n - i - 0.5, 'y', true); };
      var u = new uPlot({
        title: d.title, width: 680, height: 70 + 28 * Math.max(1, n), legend: {show: false},
        cursor: {drag: {x: true, y: false}, points: {show: false}},
        scales: {x: {time: false, min: x0, max: x1}, y: {auto: false, range: [0, Math.max(1, n)]}},
        series: [{}, {stroke: 'transparent', points: {show: false}}],
        axes: [{}, {size: 200, grid: {show: false},
                    splits: function () { return d.groups.map(function (_, i) { return n - i - 0.5; }); },
                    values: function (u, splits) { return splits.map(function (v) { var g = d.groups[Math.round(n - 0.5 - v)]; return g ? g.label : ''; }); }}],
        hooks: {
          draw: [function (u) {
            var ctx = u.ctx, r = devicePixelRatio, b = u.bbox;
            ctx.save();
            ctx.beginPath(); ctx.rect(b.left, b.top, b.width, b.height); ctx.clip();
            d.groups.forEach(function (g, i) {
              var y = rowY(u, i), X = function (v) { return u.valToPos(v, 'x', true); };
              if (g.box) {
                ctx.strokeStyle = '#555'; ctx.lineWidth = r;
                ctx.beginPath(); ctx.moveTo(X(g.box[0]), y); ctx.lineTo(X(g.box[4]), y); ctx.stroke();
                ctx.fillStyle = '#9ecae1'; ctx.strokeStyle = '#31688e';
                ctx.fillRect(X(g.box[1]), y - 8 * r, Math.max(r, X(g.box[3]) - X(g.box[1])), 16 * r);
                ctx.strokeRect(X(g.box[1]), y - 8 * r, Math.max(r, X(g.box[3]) - X(g.box[1])), 16 * r);
                ctx.strokeStyle = '#08306b'; ctx.lineWidth = 2 * r;
                ctx.beginPath(); ctx.moveTo(X(g.box[2]), y - 8 * r); ctx.lineTo(X(g.box[2]), y + 8 * r); ctx.stroke();
              }
              g.points.forEach(function (p, k) {
                var on = hit && hit.g === i && hit.k === k;
                ctx.fillStyle = on ? '#D55E00' : '#333';
                ctx.beginPath(); ctx.arc(X(p[0]), y, (on ? 4 : 2) * r, 0, 2 * Math.PI); ctx.fill();
              });
            });
            ctx.restore();
          }],
          setCursor: [function (u) {
            var l = u.cursor.left, t = u.cursor.top, best = null, bestD = R * R;
            if (l !== null && l >= 0)
              d.groups.forEach(function (g, i) {
                var y = rowY(u, i) / devicePixelRatio - u.bbox.top / devicePixelRatio;
                g.points.forEach(function (p, k) {
                  var dx = u.valToPos(p[0], 'x') - l, dy = y - t, dd = dx * dx + dy * dy;
                  if (dd < bestD) { bestD = dd; best = {g: i, k: k}; }
                });
              });
            var changed = (best === null) !== (hit === null) || (best && hit && (best.g !== hit.g || best.k !== hit.k));
            hit = best;
            if (best) {
              // Every run at the same value is named, not only the first.
              var g = d.groups[best.g], p = g.points[best.k];
              var names = g.points.filter(function (q) { return q[0] === p[0] && q[1]; }).map(function (q) { return q[1]; });
              readout.textContent = (names.length ? names.join(', ') + ' · ' : '') + g.label + ': ' + (+p[0].toPrecision(6));
            } else readout.textContent = '\u00a0';
            if (changed) u.redraw(false);
          }],
        },
      }, [[x0, x1], [null, null]], node);
      node.insertBefore(readout, node.firstChild);
      var svg = node.nextElementSibling;
      if (svg && svg.classList.contains('arcmas-box-static')) svg.style.display = 'none';
      window.arcmasBoxPlots.push({u: u, data: d, readout: readout, rowY: function (i) { return rowY(u, i); }});
    });
  } catch (e) {
    console.error(e);
  }
})();
)js";
}

const char* report_charts_css() {
  return R"css(.arcmas-figure{margin:1.2em 0;border-top:1px solid #ddd;padding-top:.4em}
.arcmas-figure-head{display:flex;align-items:center;gap:.6em}
.arcmas-figure-head h3{font-size:1.05em;margin:.3em 0;flex:0 1 auto}
.arcmas-export{font-size:.8em;padding:2px 8px;cursor:pointer}
.arcmas-figure-body{display:flex;flex-wrap:wrap;align-items:flex-start;gap:12px}
.arcmas-panels{flex:0 0 auto}
.arcmas-panel{margin-bottom:6px}
.arcmas-readout{font-size:.78em;color:#333;min-height:1.2em;max-width:820px;white-space:nowrap;overflow:hidden;text-overflow:ellipsis}
.arcmas-legend{flex:0 0 280px;font-size:.8em;max-height:none}
.arcmas-legend-note{color:#666;margin-top:.6em}
.arcmas-legend-head{font-weight:bold;margin:.5em 0 .2em}
.arcmas-legend-entry{display:flex;align-items:center;gap:6px;width:100%;text-align:left;background:none;border:0;padding:1px 2px;cursor:pointer;font:inherit;color:#222}
.arcmas-legend-entry:hover{background:#eef}
.arcmas-legend-entry.off{color:#aaa;text-decoration:line-through}
.arcmas-swatch{display:inline-block;width:22px;height:0;flex:0 0 22px}
.arcmas-legend-state{display:flex;align-items:center;gap:6px;margin:1px 2px}
.arcmas-swatch-box{display:inline-block;width:14px;height:10px;flex:0 0 14px})css";
}

}  // namespace arcmas
