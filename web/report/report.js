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
    (p.markers || []).forEach((m) => {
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
        ctx.fillStyle = m.kind === 'gmf' ? 'rgba(200,100,0,1)' : 'rgba(0,90,140,1)';
        ctx.fillText(m.label, x + 3 * devicePixelRatio, b.top + 12 * devicePixelRatio);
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
