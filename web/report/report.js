// damprig report: draws the charts of the embedded data document with uPlot. Every number and
// every reduction (envelopes, decimation, tables, markers) was computed by damprig in C++; this
// script only draws, and offers zoom (drag or wheel), pan (shift-drag), hover values, series
// toggles (click a legend entry) and linear/log axes.
(function () {
  'use strict';

  const PALETTE = ['#1f77b4', '#d62728', '#2ca02c', '#9467bd', '#ff7f0e', '#8c564b', '#e377c2',
    '#17becf', '#bcbd22', '#7f7f7f'];
  // Viridis at 9 stops, interpolated linearly.
  const VIRIDIS = [[68, 1, 84], [71, 44, 122], [59, 81, 139], [44, 113, 142], [33, 144, 141],
    [39, 173, 129], [92, 200, 99], [170, 220, 50], [253, 231, 37]];

  const state = { ready: false, errors: [], charts: {}, size: null, drawn: 0 };
  window.damprigReport = state;

  let doc;
  try {
    doc = JSON.parse(document.getElementById('damprig-data').textContent);
  } catch (e) {
    state.errors.push('data document unreadable: ' + e.message);
    console.error('damprig report: data document unreadable', e);
    return;
  }
  const plots = {};
  doc.plots.forEach((p) => { plots[p.id] = p; });

  function colour(i) { return PALETTE[i % PALETTE.length]; }

  // A scale range that follows zooming (uPlot passes the requested or data extent) but never
  // leaves `full`; with no extent (no data on the scale) it is `full`.
  function clampRange(full) {
    return (u, mn, mx) => (mn == null || mx == null || !(mx > mn) ? full.slice()
      : [Math.max(mn, full[0]), Math.min(mx, full[1])]);
  }

  function viridis(t) {
    if (!(t >= 0)) t = 0;
    if (t > 1) t = 1;
    const x = t * (VIRIDIS.length - 1);
    const i = Math.min(VIRIDIS.length - 2, Math.floor(x));
    const f = x - i;
    const a = VIRIDIS[i], b = VIRIDIS[i + 1];
    return 'rgb(' + Math.round(a[0] + f * (b[0] - a[0])) + ',' + Math.round(a[1] + f * (b[1] - a[1])) +
      ',' + Math.round(a[2] + f * (b[2] - a[2])) + ')';
  }

  function fmt(v, digits) {
    if (v === null || v === undefined || !isFinite(v)) return '–';
    const a = Math.abs(v);
    if (a !== 0 && (a < 1e-3 || a >= 1e6)) return v.toExponential((digits || 4) - 1);
    return Number(v.toPrecision(digits || 4)).toString();
  }

  function chartWidth(el) {
    if (state.size) return state.size.width;
    return Math.max(320, Math.floor(el.getBoundingClientRect().width) || 800);
  }
  function chartHeight(p) {
    if (state.size) return state.size.height;
    return p.kind === 'heatmap' ? 340 : 300;
  }

  // Wheel zooms x around the cursor; shift-drag pans x. Double click resets (uPlot default).
  function navigationPlugin(getRange) {
    return {
      hooks: {
        ready: (u) => {
          const over = u.over;
          over.addEventListener('wheel', (e) => {
            e.preventDefault();
            const sx = u.scales.x;
            if (sx.min == null) return;
            const rect = over.getBoundingClientRect();
            const left = e.clientX - rect.left;
            const at = u.posToVal(left, 'x');
            const k = e.deltaY < 0 ? 0.8 : 1.25;
            const log = u.scales.x.distr === 3;
            let lo, hi;
            if (log) {
              const la = Math.log10(at);
              lo = Math.pow(10, la - (la - Math.log10(sx.min)) * k);
              hi = Math.pow(10, la + (Math.log10(sx.max) - la) * k);
            } else {
              lo = at - (at - sx.min) * k;
              hi = at + (sx.max - at) * k;
            }
            const full = getRange();
            u.setScale('x', { min: Math.max(full[0], lo), max: Math.min(full[1], hi) });
          }, { passive: false });
          let drag = null;
          over.addEventListener('mousedown', (e) => {
            if (!e.shiftKey) return;
            e.stopPropagation();
            e.preventDefault();
            drag = { x: e.clientX, min: u.scales.x.min, max: u.scales.x.max };
          }, true);
          window.addEventListener('mousemove', (e) => {
            if (!drag) return;
            const px = (e.clientX - drag.x) / u.bbox.width * devicePixelRatio;
            const d = (drag.max - drag.min) * px;
            u.setScale('x', { min: drag.min - d, max: drag.max - d });
          });
          window.addEventListener('mouseup', () => { drag = null; });
        },
      },
    };
  }

  function drawMarkers(u, p) {
    const ctx = u.ctx;
    const b = u.bbox;
    ctx.save();
    ctx.beginPath();
    ctx.rect(b.left, b.top, b.width, b.height);
    ctx.clip();
    ctx.font = Math.round(10 * devicePixelRatio) + 'px sans-serif';
    // uPlot leaves the y axis' right alignment on the context.
    ctx.textAlign = 'left';
    ctx.textBaseline = 'alphabetic';
    // Labels go on the first of three rows where they do not run into the previous label of
    // that row; a label with no room is left out (its line stays, and the hover names it).
    const rowEnd = [-Infinity, -Infinity, -Infinity];
    const markers = (p.markers || []).slice().sort((a, c) => a.x - c.x);
    markers.forEach((m) => {
      const x = u.valToPos(m.x, 'x', true);
      if (!(x >= b.left && x <= b.left + b.width)) return;
      // Thin, dashed and translucent, so that a marker never hides the peak it marks.
      const named = m.kind === 'gmf' || m.kind === 'shaft';
      ctx.strokeStyle = m.kind === 'gmf' ? 'rgba(230,120,0,0.45)'
        : m.kind === 'shaft' ? 'rgba(0,110,160,0.45)' : 'rgba(120,120,120,0.35)';
      ctx.setLineDash(named ? [6 * devicePixelRatio, 4 * devicePixelRatio]
                            : [2 * devicePixelRatio, 4 * devicePixelRatio]);
      ctx.lineWidth = 0.75 * devicePixelRatio;
      ctx.beginPath();
      ctx.moveTo(x, b.top);
      ctx.lineTo(x, b.top + b.height);
      ctx.stroke();
      if (named) {
        const w = ctx.measureText(m.label).width;
        const x0 = x + 3 * devicePixelRatio;
        const row = rowEnd.findIndex((end) => x0 > end + 4 * devicePixelRatio);
        if (row < 0) return;
        rowEnd[row] = x0 + w;
        ctx.fillStyle = m.kind === 'gmf' ? 'rgba(200,100,0,1)' : 'rgba(0,90,140,1)';
        ctx.fillText(m.label, x0, b.top + (12 + 12 * row) * devicePixelRatio);
      }
    });
    ctx.restore();
  }

  function drawShades(u, p) {
    const ctx = u.ctx;
    const b = u.bbox;
    ctx.save();
    ctx.beginPath();
    ctx.rect(b.left, b.top, b.width, b.height);
    ctx.clip();
    (p.shades || []).forEach((s) => {
      let x0 = u.valToPos(s.x0, 'x', true), x1 = u.valToPos(s.x1, 'x', true);
      if (x1 - x0 < devicePixelRatio) x1 = x0 + devicePixelRatio;  // a single bad sample stays visible
      ctx.fillStyle = s.kind === 'bad' ? 'rgba(220,30,30,0.25)' : 'rgba(60,120,220,0.07)';
      ctx.fillRect(x0, b.top, x1 - x0, b.height);
    });
    ctx.restore();
  }

  function xyChart(el, p, opts) {
    const xLog = opts.xLog, yLog = opts.yLog;
    let x = p.x.slice();
    let cols = p.series.map((s) => s.values.slice());
    if (xLog) {
      const keep = x.map((v) => v > 0);
      x = x.filter((_, i) => keep[i]);
      cols = cols.map((c) => c.filter((_, i) => keep[i]));
    }
    if (yLog) cols = cols.map((c) => c.map((v) => (v > 0 ? v : null)));
    const groups = {};
    const series = [{ label: p.x_label || 'x', value: (u, v) => (p.x_ticks && v != null ? (p.x_ticks[Math.round(v) - 1] || '') : fmt(v, 6)) }];
    p.series.forEach((s, i) => {
      const g = s.group || s.label;
      if (!(g in groups)) groups[g] = Object.keys(groups).length;
      const c = colour(groups[g]);
      const o = { label: s.label, stroke: c, width: 1.25, value: (u, v) => fmt(v, 5) };
      if (s.style === 'points' || s.style === 'hollow' || s.style === 'tick') {
        o.paths = () => null;
        o.points = {
          show: true,
          size: s.style === 'hollow' ? 12 : (s.style === 'tick' ? 6 : 8),
          width: s.style === 'hollow' ? 2 : 1,
          fill: s.style === 'hollow' ? 'rgba(255,255,255,0)' : c,
          stroke: c,
        };
      } else if (s.style === 'dash') {
        o.dash = [6, 4];
        o.points = { show: false };
        o.spanGaps = true;
      } else if (s.style === 'linepoints') {
        o.points = { show: true, size: 7, fill: c };
        o.spanGaps = true;
        o.width = 1.5;
      } else {
        o.points = { show: false };
      }
      series.push(o);
      opts.colours = opts.colours || [];
      opts.colours[i] = c;
    });
    const finiteX = x.filter((v) => v !== null && isFinite(v));
    // uPlot's log axes know decades 1e-16..1e16 only, and a PSD may reach 1e-24 above the
    // low-pass: show at most 12 decades below the largest value, in whole decades.
    const logRange = (vals) => {
      let lo = Infinity, hi = -Infinity;
      vals.forEach((v) => { if (v > 0 && isFinite(v)) { if (v < lo) lo = v; if (v > hi) hi = v; } });
      if (!(hi > 0)) return [0.1, 10];
      hi = Math.pow(10, Math.ceil(Math.log10(Math.min(hi, 1e15))));
      lo = Math.pow(10, Math.floor(Math.log10(Math.max(lo, hi * 1e-12, 1e-15))));
      return lo < hi ? [lo, hi] : [lo / 10, hi * 10];
    };
    const yRange = yLog ? logRange([].concat.apply([], cols)) : null;
    const xRange = xLog ? logRange(x) : null;
    let xr = [Math.min.apply(null, finiteX), Math.max.apply(null, finiteX)];
    if (p.x_ticks) xr = [0.5, p.x_ticks.length + 0.5];
    if (!(xr[1] > xr[0])) xr = [xr[0] - 1, xr[0] + 1];
    const axes = [
      { label: p.x_label, stroke: '#333', grid: { stroke: '#eee' } },
      { label: p.y_label, stroke: '#333', grid: { stroke: '#eee' }, size: 70,
        values: (u, splits) => splits.map((v) => fmt(v, 3)) },
    ];
    if (p.x_ticks) {
      axes[0].splits = () => p.x_ticks.map((_, i) => i + 1);
      axes[0].values = (u, splits) => splits.map((v) => p.x_ticks[v - 1] || '');
    }
    const uopts = {
      width: chartWidth(el),
      height: chartHeight(p),
      series: series,
      scales: {
        x: { time: false, distr: xLog ? 3 : 1 },
        y: { distr: yLog ? 3 : 1 },
      },
      axes: axes,
      cursor: { drag: { x: true, y: false, setScale: true } },
      legend: { live: true },
      plugins: [navigationPlugin(() => xr)],
      hooks: {
        drawAxes: [(u) => drawShades(u, p)],
        draw: [(u) => { drawMarkers(u, p); state.drawn++; }],
      },
    };
    // Log axes: ticks and grid at whole decades only (every 2nd or 3rd when there are many).
    const decades = (u, ax, mn, mx) => {
      const a = Math.ceil(Math.log10(mn) - 1e-9), b = Math.floor(Math.log10(mx) + 1e-9);
      const step = Math.max(1, Math.ceil((b - a + 1) / 7));
      const out = [];
      for (let k = a; k <= b; k += step) out.push(Math.pow(10, k));
      return out;
    };
    const decadeLabel = (u, splits) => splits.map((v) => (v == null ? '' : v >= 0.01 && v <= 1e4 ? String(Number(v.toPrecision(1))) : '1e' + Math.round(Math.log10(v))));
    if (yLog) { axes[1].splits = decades; axes[1].values = decadeLabel; }
    if (xLog) { axes[0].splits = decades; axes[0].values = decadeLabel; }
    if (yRange) uopts.scales.y.range = clampRange(yRange);
    if (xRange) uopts.scales.x.range = clampRange(xRange);
    // Categorical axes (trials, features) and single-valued axes get a fixed range.
    if (p.x_ticks || finiteX.length < 2 || xr[0] === Math.max.apply(null, finiteX)) uopts.scales.x.range = () => xr;
    return new uPlot(uopts, [x].concat(cols), el);
  }

  function heatmapChart(el, p) {
    const x = p.x, y = p.y, z = p.z, nx = x.length, ny = y.length;
    const edges = (c) => {
      const e = new Array(c.length + 1);
      for (let i = 1; i < c.length; i++) e[i] = 0.5 * (c[i - 1] + c[i]);
      e[0] = c.length > 1 ? c[0] - (e[1] - c[0]) : c[0] - 0.5;
      e[c.length] = c.length > 1 ? c[c.length - 1] + (c[c.length - 1] - e[c.length - 1]) : c[0] + 0.5;
      return e;
    };
    const xe = edges(x), ye = edges(y);
    const finite = z.filter((v) => v !== null && isFinite(v)).sort((a, b) => a - b);
    // Spectrogram levels span 100 dB or more; the 2nd percentile keeps the noise floor visible.
    const lo = finite.length ? finite[Math.floor(0.02 * (finite.length - 1))] : 0;
    const hi = finite.length ? finite[finite.length - 1] : 1;
    const span = hi > lo ? hi - lo : 1;
    const readout = document.createElement('div');
    readout.className = 'readout';
    const bar = document.createElement('div');
    bar.className = 'colourbar';
    const stops = VIRIDIS.map((c, i) => 'rgb(' + c.join(',') + ') ' + Math.round(100 * i / (VIRIDIS.length - 1)) + '%');
    bar.innerHTML = '<span>' + fmt(lo, 4) + '</span><span class="ramp" style="background:linear-gradient(90deg,' +
      stops.join(',') + ')"></span><span>' + fmt(hi, 4) + '</span><span class="zlabel"></span>';
    bar.querySelector('.zlabel').textContent = p.z_label || '';
    const uopts = {
      width: chartWidth(el),
      height: chartHeight(p),
      series: [{ label: p.x_label }, { label: p.y_label, stroke: 'transparent', points: { show: false }, paths: () => null }],
      scales: {
        x: { time: false, range: clampRange([xe[0], xe[nx]]) },
        y: { range: clampRange([ye[0], ye[ny]]) },
      },
      axes: [
        { label: p.x_label, stroke: '#333', grid: { show: false } },
        { label: p.y_label, stroke: '#333', grid: { show: false }, size: 70, values: (u, s) => s.map((v) => fmt(v, 4)) },
      ],
      legend: { show: false },
      cursor: { drag: { x: true, y: true, uni: 20, setScale: true }, points: { show: false } },
      plugins: [navigationPlugin(() => [xe[0], xe[nx]])],
      hooks: {
        draw: [(u) => {
          const ctx = u.ctx, b = u.bbox;
          ctx.save();
          ctx.beginPath();
          ctx.rect(b.left, b.top, b.width, b.height);
          ctx.clip();
          for (let i = 0; i < nx; i++) {
            const x0 = u.valToPos(xe[i], 'x', true), x1 = u.valToPos(xe[i + 1], 'x', true);
            if (x1 < b.left || x0 > b.left + b.width) continue;
            for (let j = 0; j < ny; j++) {
              const v = z[i * ny + j];
              if (v === null || !isFinite(v)) continue;
              const y0 = u.valToPos(ye[j], 'y', true), y1 = u.valToPos(ye[j + 1], 'y', true);
              ctx.fillStyle = viridis((v - lo) / span);
              ctx.fillRect(Math.floor(x0), Math.floor(y1), Math.ceil(x1 - x0) + 1, Math.ceil(y0 - y1) + 1);
            }
          }
          ctx.strokeStyle = 'rgba(255,255,255,0.8)';
          ctx.setLineDash([5 * devicePixelRatio, 4 * devicePixelRatio]);
          ctx.lineWidth = devicePixelRatio;
          ctx.font = Math.round(10 * devicePixelRatio) + 'px sans-serif';
          ctx.fillStyle = 'white';
          ctx.textAlign = 'right';
          (p.y_markers || []).forEach((m) => {
            const yy = u.valToPos(m.y, 'y', true);
            ctx.beginPath();
            ctx.moveTo(b.left, yy);
            ctx.lineTo(b.left + b.width, yy);
            ctx.stroke();
            const label = m.label.split(' ')[0];
            const w = ctx.measureText(label).width;
            const xr = b.left + b.width - 4 * devicePixelRatio;
            ctx.fillStyle = 'rgba(0,0,0,0.55)';
            ctx.fillRect(xr - w - 3 * devicePixelRatio, yy - 14 * devicePixelRatio, w + 6 * devicePixelRatio, 12 * devicePixelRatio);
            ctx.fillStyle = 'white';
            ctx.fillText(label, xr, yy - 4 * devicePixelRatio);
          });
          ctx.textAlign = 'left';
          ctx.setLineDash([]);
          (p.points || []).forEach((pt) => {
            const px = u.valToPos(pt.x, 'x', true), py = u.valToPos(pt.y, 'y', true);
            ctx.strokeStyle = '#ff2020';
            ctx.lineWidth = 2 * devicePixelRatio;
            if (pt.x0 !== null && pt.x1 !== null && pt.y0 !== null && pt.y1 !== null) {
              const a = u.valToPos(pt.x0, 'x', true), c = u.valToPos(pt.x1, 'x', true);
              const d = u.valToPos(pt.y0, 'y', true), e = u.valToPos(pt.y1, 'y', true);
              ctx.strokeRect(a, e, c - a, d - e);
            }
            const r = 6 * devicePixelRatio;
            ctx.beginPath();
            ctx.moveTo(px - r, py); ctx.lineTo(px + r, py);
            ctx.moveTo(px, py - r); ctx.lineTo(px, py + r);
            ctx.stroke();
          });
          ctx.restore();
          state.drawn++;
        }],
        setCursor: [(u) => {
          const l = u.cursor.left, t = u.cursor.top;
          if (l == null || l < 0) { readout.textContent = ''; return; }
          const xv = u.posToVal(l, 'x'), yv = u.posToVal(t, 'y');
          const i = Math.max(0, Math.min(nx - 1, upper(xe, xv) - 1));
          const j = Math.max(0, Math.min(ny - 1, upper(ye, yv) - 1));
          readout.textContent = (p.x_label || 'x') + ' ' + fmt(x[i], 5) + ', ' + (p.y_label || 'y') + ' ' +
            fmt(y[j], 5) + ': ' + fmt(z[i * ny + j], 4) + ' ' + (p.z_label || '');
        }],
      },
    };
    // The x data runs from the first to the last cell edge, so the whole map is in view.
    const u = new uPlot(uopts, [[xe[0]].concat(x, [xe[nx]]), new Array(nx + 2).fill(null)], el);
    el.appendChild(bar);
    el.appendChild(readout);
    return u;
  }

  function upper(edges, v) {
    let lo = 0, hi = edges.length;
    while (lo < hi) {
      const m = (lo + hi) >> 1;
      if (edges[m] <= v) lo = m + 1; else hi = m;
    }
    return lo;
  }

  function build(el) {
    const id = el.dataset.plot;
    const p = plots[id];
    if (!p) {
      state.errors.push('no data for chart ' + id);
      console.error('damprig report: no data for chart ' + id);
      return;
    }
    let entry = state.charts[id];
    if (!entry) {
      entry = state.charts[id] = { id: id, kind: p.kind, xLog: !!p.x_log, yLog: !!p.y_log, u: null };
      if (p.kind === 'xy') addToolbar(el, p, entry);
    }
    if (entry.u) { entry.u.destroy(); entry.u = null; }
    el.querySelectorAll('.colourbar,.readout').forEach((n) => n.remove());
    const host = el.querySelector('.host') || el.appendChild(Object.assign(document.createElement('div'), { className: 'host' }));
    entry.u = p.kind === 'heatmap' ? heatmapChart(host, p) : xyChart(host, p, entry);
    entry.points = p.kind === 'heatmap' ? p.z.filter((v) => v !== null).length
      : p.series.reduce((n, s) => n + s.values.filter((v) => v !== null).length, 0);
  }

  function addToolbar(el, p, entry) {
    const bar = document.createElement('div');
    bar.className = 'toolbar';
    const button = (label, title, fn) => {
      const b = document.createElement('button');
      b.type = 'button';
      b.textContent = label;
      b.title = title;
      b.addEventListener('click', fn);
      bar.appendChild(b);
      return b;
    };
    if (p.log_toggle) {
      const by = button(entry.yLog ? 'y: log' : 'y: linear', 'Switch the y axis between linear and log', () => {
        entry.yLog = !entry.yLog;
        by.textContent = entry.yLog ? 'y: log' : 'y: linear';
        build(el);
      });
      if (p.x_label && p.x_label.indexOf('frequency') === 0) {
        const bx = button(entry.xLog ? 'x: log' : 'x: linear', 'Switch the x axis between linear and log', () => {
          entry.xLog = !entry.xLog;
          bx.textContent = entry.xLog ? 'x: log' : 'x: linear';
          build(el);
        });
      }
    }
    button('reset zoom', 'Show the whole range (or double-click the chart)', () => build(el));
    const hint = document.createElement('span');
    hint.className = 'hint';
    hint.textContent = 'drag or wheel: zoom · shift-drag: pan · click legend: toggle';
    bar.appendChild(hint);
    el.appendChild(bar);
  }

  function drawAll() {
    document.querySelectorAll('.plot[data-plot]').forEach((el) => {
      try {
        build(el);
      } catch (e) {
        state.errors.push('chart ' + el.dataset.plot + ': ' + e.message);
        console.error('damprig report: chart ' + el.dataset.plot + ' failed', e);
      }
    });
  }

  // ---- SVG figures (damprig report --svg) ----------------------------------------------------
  // A vector copy of an x-y chart as it is drawn now (its scales, log axes and visible series),
  // built from the chart's own data, not from the canvas: title, axes with ticks and grid,
  // shaded spans, series (lines, dashes, points), markers, legend and subtitle. A heatmap's
  // raster is embedded as an image inside the same frame.
  function esc(t) {
    return String(t).replace(/&/g, '&amp;').replace(/</g, '&lt;').replace(/>/g, '&gt;').replace(/"/g, '&quot;');
  }
  function niceTicks(mn, mx, n) {
    const span = mx - mn;
    if (!(span > 0)) return [mn];
    const raw = span / n, mag = Math.pow(10, Math.floor(Math.log10(raw)));
    const step = [1, 2, 2.5, 5, 10].map((m) => m * mag).find((st) => span / st <= n) || 10 * mag;
    const out = [];
    for (let v = Math.ceil(mn / step - 1e-9) * step; v <= mx + 1e-9 * step; v += step) out.push(Math.abs(v) < 1e-12 * step ? 0 : v);
    return out;
  }
  function decadeTicks(mn, mx) {
    const a = Math.ceil(Math.log10(mn) - 1e-9), b = Math.floor(Math.log10(mx) + 1e-9);
    const step = Math.max(1, Math.ceil((b - a + 1) / 7));
    const out = [];
    for (let k = a; k <= b; k += step) out.push(Math.pow(10, k));
    return out;
  }
  function tickLabel(v, log) {
    if (log) return v >= 0.01 && v <= 1e4 ? String(Number(v.toPrecision(1))) : '1e' + Math.round(Math.log10(v));
    return fmt(v, 4);
  }
  function svgFigure(id) {
    const p = plots[id], entry = state.charts[id];
    if (!p || !entry || !entry.u) return null;
    const u = entry.u;
    const W = Math.round(u.width), PH = Math.round(u.height);
    const L = 78, R = 16, T = 34, PW = W - L - R, plotH = PH - 60;
    const f2 = (v) => (Math.round(v * 100) / 100).toString();
    const parts = [];
    const xs = u.scales.x, ys = u.scales.y;
    const xLog = entry.xLog && p.kind === 'xy', yLog = entry.yLog && p.kind === 'xy';
    const map = (v, sc, log, a, len, flip) => {
      const t = log ? (Math.log10(v) - Math.log10(sc.min)) / (Math.log10(sc.max) - Math.log10(sc.min))
        : (v - sc.min) / (sc.max - sc.min);
      return flip ? a + len - t * len : a + t * len;
    };
    const X = (v) => map(v, xs, xLog, L, PW, false);
    const Y = (v) => map(v, ys, yLog, T, plotH, true);
    parts.push(`<rect width="100%" height="100%" fill="#fff"/>`);
    parts.push(`<text x="0" y="16" font-size="15" font-weight="bold" fill="#1a202c">${esc(p.title)}</text>`);
    parts.push(`<defs><clipPath id="plot-${esc(id)}"><rect x="${L}" y="${T}" width="${PW}" height="${plotH}"/></clipPath></defs>`);
    // Axes, grid and tick labels.
    const xt = p.x_ticks ? p.x_ticks.map((_, i) => i + 1) : xLog ? decadeTicks(xs.min, xs.max) : niceTicks(xs.min, xs.max, 8);
    const yt = yLog ? decadeTicks(ys.min, ys.max) : niceTicks(ys.min, ys.max, 6);
    xt.forEach((v) => {
      const x = X(v);
      if (!(x >= L - 0.5 && x <= L + PW + 0.5)) return;
      if (p.kind === 'xy') parts.push(`<line x1="${f2(x)}" y1="${T}" x2="${f2(x)}" y2="${T + plotH}" stroke="#eee"/>`);
      const lab = p.x_ticks ? p.x_ticks[v - 1] : tickLabel(v, xLog);
      parts.push(`<text x="${f2(x)}" y="${T + plotH + 16}" font-size="11" text-anchor="middle" fill="#333">${esc(lab)}</text>`);
    });
    yt.forEach((v) => {
      const y = Y(v);
      if (!(y >= T - 0.5 && y <= T + plotH + 0.5)) return;
      if (p.kind === 'xy') parts.push(`<line x1="${L}" y1="${f2(y)}" x2="${L + PW}" y2="${f2(y)}" stroke="#eee"/>`);
      parts.push(`<text x="${L - 6}" y="${f2(y + 4)}" font-size="11" text-anchor="end" fill="#333">${esc(tickLabel(v, yLog))}</text>`);
    });
    parts.push(`<rect x="${L}" y="${T}" width="${PW}" height="${plotH}" fill="none" stroke="#333" stroke-width="0.75"/>`);
    parts.push(`<text x="${L + PW / 2}" y="${T + plotH + 36}" font-size="12" font-weight="bold" text-anchor="middle" fill="#333">${esc(p.x_label || '')}</text>`);
    parts.push(`<text transform="translate(14 ${T + plotH / 2}) rotate(-90)" font-size="12" font-weight="bold" text-anchor="middle" fill="#333">${esc(p.y_label || '')}</text>`);
    const body = [];
    if (p.kind === 'heatmap') {
      const canvas = u.root.querySelector('canvas');
      const b = u.bbox;
      const crop = document.createElement('canvas');
      crop.width = Math.round(b.width);
      crop.height = Math.round(b.height);
      crop.getContext('2d').drawImage(canvas, b.left, b.top, b.width, b.height, 0, 0, crop.width, crop.height);
      body.push(`<image x="${L}" y="${T}" width="${PW}" height="${plotH}" preserveAspectRatio="none" href="${crop.toDataURL('image/png')}"/>`);
    } else {
      (p.shades || []).forEach((sh) => {
        const x0 = Math.max(L, X(sh.x0)), x1 = Math.min(L + PW, X(sh.x1));
        if (x1 > x0) body.push(`<rect x="${f2(x0)}" y="${T}" width="${f2(x1 - x0)}" height="${plotH}" fill="${sh.kind === 'bad' ? 'rgba(220,40,40,0.15)' : 'rgba(60,120,200,0.08)'}"/>`);
      });
      const data = u.data;
      p.series.forEach((s, i) => {
        if (!u.series[i + 1].show) return;
        const c = (entry.colours || [])[i] || colour(i);
        const vals = data[i + 1];
        const pts = [];
        if (s.style === 'points' || s.style === 'hollow' || s.style === 'tick') {
          for (let k = 0; k < vals.length; k++) {
            if (vals[k] == null || data[0][k] == null) continue;
            const r = s.style === 'hollow' ? 5 : s.style === 'tick' ? 2.5 : 3.5;
            body.push(`<circle cx="${f2(X(data[0][k]))}" cy="${f2(Y(vals[k]))}" r="${r}" fill="${s.style === 'hollow' ? 'none' : c}" stroke="${c}" stroke-width="${s.style === 'hollow' ? 1.5 : 1}"/>`);
          }
          return;
        }
        const span = s.style === 'dash' || s.style === 'linepoints';
        let run = [];
        const flush = () => { if (run.length > 1) pts.push(run.join(' ')); run = []; };
        for (let k = 0; k < vals.length; k++) {
          if (vals[k] == null || data[0][k] == null || (yLog && !(vals[k] > 0))) { if (!span) flush(); continue; }
          run.push(f2(X(data[0][k])) + ',' + f2(Y(vals[k])));
        }
        flush();
        const dash = s.style === 'dash' ? ' stroke-dasharray="6 4"' : '';
        pts.forEach((q) => body.push(`<polyline points="${q}" fill="none" stroke="${c}" stroke-width="1.25"${dash} stroke-linejoin="round"/>`));
        if (s.style === 'linepoints') {
          for (let k = 0; k < vals.length; k++) {
            if (vals[k] == null) continue;
            body.push(`<circle cx="${f2(X(data[0][k]))}" cy="${f2(Y(vals[k]))}" r="3" fill="${c}"/>`);
          }
        }
      });
      // Markers, labelled on three rows as on the canvas.
      const rowEnd = [-Infinity, -Infinity, -Infinity];
      (p.markers || []).slice().sort((a, b) => a.x - b.x).forEach((m) => {
        const x = X(m.x);
        if (!(x >= L && x <= L + PW)) return;
        const named = m.kind === 'gmf' || m.kind === 'shaft';
        const stroke = m.kind === 'gmf' ? 'rgba(230,120,0,0.45)' : m.kind === 'shaft' ? 'rgba(0,110,160,0.45)' : 'rgba(120,120,120,0.35)';
        body.push(`<line x1="${f2(x)}" y1="${T}" x2="${f2(x)}" y2="${T + plotH}" stroke="${stroke}" stroke-width="0.75" stroke-dasharray="${named ? '6 4' : '2 4'}"/>`);
        if (!named) return;
        const x0 = x + 3, w = 6 * m.label.length;
        const row = rowEnd.findIndex((end) => x0 > end + 4);
        if (row < 0) return;
        rowEnd[row] = x0 + w;
        body.push(`<text x="${f2(x0)}" y="${T + 12 + 12 * row}" font-size="10" fill="${m.kind === 'gmf' ? 'rgb(200,100,0)' : 'rgb(0,90,140)'}">${esc(m.label)}</text>`);
      });
    }
    parts.push(`<g clip-path="url(#plot-${esc(id)})">${body.join('')}</g>`);
    // Legend rows below the axis label, then the subtitle.
    let y = T + plotH + 58, x = L;
    if (p.kind === 'xy') {
      p.series.forEach((s, i) => {
        if (!u.series[i + 1].show) return;
        const w = 26 + 7 * s.label.length;
        if (x + w > W && x > L) { x = L; y += 18; }
        const c = (entry.colours || [])[i] || colour(i);
        const dash = s.style === 'dash' ? ' stroke-dasharray="6 4"' : '';
        parts.push(s.style === 'points' || s.style === 'hollow' || s.style === 'tick'
          ? `<circle cx="${x + 8}" cy="${y - 4}" r="4" fill="${s.style === 'hollow' ? 'none' : c}" stroke="${c}"/>`
          : `<line x1="${x}" y1="${y - 4}" x2="${x + 16}" y2="${y - 4}" stroke="${c}" stroke-width="2"${dash}/>`);
        parts.push(`<text x="${x + 22}" y="${y}" font-size="12" fill="#1a202c">${esc(s.label)}</text>`);
        x += w + 12;
      });
      y += 22;
    }
    // The subtitle wraps at the figure's width (about 6.2 px per character at 11 px).
    const words = String(p.subtitle || '').split(' ');
    const perLine = Math.max(20, Math.floor(W / 6.2));
    let line = '';
    const lines = [];
    words.forEach((wd) => { if ((line + ' ' + wd).length > perLine && line) { lines.push(line); line = wd; } else line = line ? line + ' ' + wd : wd; });
    if (line) lines.push(line);
    lines.forEach((ln) => { parts.push(`<text x="0" y="${y}" font-size="11" fill="#4a5568">${esc(ln)}</text>`); y += 15; });
    const H = Math.ceil(y + 4);
    return `<svg xmlns="http://www.w3.org/2000/svg" width="${W}" height="${H}" viewBox="0 0 ${W} ${H}" font-family="DejaVu Sans, Helvetica, Arial, sans-serif">` +
      `<title>${esc(p.title)}</title>${parts.join('')}</svg>\n`;
  }
  state.svg = svgFigure;

  // Fixed chart size (the PNG renderer and screenshots use it); null restores the page width.
  state.resize = function (width, height) {
    state.size = width ? { width: width, height: height } : null;
    drawAll();
  };
  state.count = function () { return document.querySelectorAll('.plot[data-plot]').length; };

  let resizeTimer = null;
  window.addEventListener('resize', () => {
    if (state.size) return;
    clearTimeout(resizeTimer);
    resizeTimer = setTimeout(() => {
      Object.values(state.charts).forEach((c) => {
        const host = c.u && c.u.root.parentNode;
        if (host) c.u.setSize({ width: chartWidth(host), height: c.u.height });
      });
    }, 150);
  });

  drawAll();
  state.ready = true;
  document.body.dataset.ready = 'true';
})();
