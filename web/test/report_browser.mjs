// Browser test of the damprig HTML report (CTest: report_browser, report_browser_hour).
//
//   node web/test/report_browser.mjs --cli build/apps/damprig --work DIR --data tests/report/data
//   node web/test/report_browser.mjs --cli build/apps/damprig --work DIR --hour
//   ... [--screenshots docs/images]   (also saves the screenshots used by the user guide)
//
// It makes recordings with `damprig generate`, writes a report with `damprig report`, opens it
// in Debian's Chromium (playwright-core) and checks: no console or page error, no request but
// the file itself, every chart drawn (one canvas per chart placeholder, coloured pixels in
// each), every number in the tables equal to `damprig analyze --json` of the same files, the
// PNGs of --png at the stated size. The --hour case checks that a one-hour record gives a
// report under 10 MB that opens in under 15 s and whose trace keeps the record's extremes.
import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { launch, openReport } from '../lib/chromium.mjs';

const KB = 1000;
const MAX_HOUR_REPORT_BYTES = 10 * KB * KB;  // stated limit for a one-hour record
const MAX_HOUR_OPEN_MS = 15000;              // stated limit, measured ~1-2 s on a 2-core machine

function arg(name, dflt) {
  const i = process.argv.indexOf('--' + name);
  return i > 0 && i + 1 < process.argv.length ? process.argv[i + 1] : dflt;
}
const flag = (name) => process.argv.includes('--' + name);

const cli = arg('cli');
const work = arg('work');
const dataDir = arg('data');
const shots = arg('screenshots');
const hour = flag('hour');
if (!cli || !work) {
  console.error('usage: node report_browser.mjs --cli DAMPRIG --work DIR [--data DIR] [--hour] [--screenshots DIR]');
  process.exit(2);
}

let failures = 0, passes = 0;
function check(ok, what) {
  if (ok) { passes++; return; }
  failures++;
  console.error('FAIL: ' + what);
}

function run(args, { json = false, timeoutMs = 600000 } = {}) {
  const r = spawnSync(cli, args, { encoding: 'utf8', timeout: timeoutMs, maxBuffer: 1 << 28 });
  if (r.error) throw new Error(`damprig ${args.join(' ')}: ${r.error.message}`);
  if (r.status !== 0) {
    throw new Error(`damprig ${args.slice(0, 4).join(' ')} ... exited ${r.status}:\n${r.stderr}`);
  }
  return json ? JSON.parse(r.stdout) : r.stdout;
}

// Every coloured (saturated) pixel of a canvas: axes, grid and text are grey, series are not.
async function canvasReport(page) {
  return page.evaluate(() => Array.from(document.querySelectorAll('.plot[data-plot]')).map((el) => {
    const canvases = el.querySelectorAll('canvas');
    let coloured = 0;
    canvases.forEach((c) => {
      const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
      for (let i = 0; i < d.length; i += 16) {  // every 4th pixel is plenty
        const r = d[i], g = d[i + 1], b = d[i + 2], a = d[i + 3];
        if (a > 0 && Math.max(r, g, b) - Math.min(r, g, b) > 60) coloured++;
      }
    });
    const entry = window.damprigReport.charts[el.dataset.plot];
    return { id: el.dataset.plot, canvases: canvases.length, coloured, points: entry ? entry.points : 0 };
  }));
}

// The value the analysis JSON holds for a metric of one recording.
function recordingMetric(rec, name) {
  if (name === 'radial_rms' || name === 'radial_velocity_mm_s') return rec[name];
  const dot = name.indexOf('.');
  const head = name.slice(0, dot), key = name.slice(dot + 1);
  if (['rms', 'velocity_rms_mm_s', 'peak', 'crest', 'kurtosis'].includes(head)) return rec.channels[key][head];
  const b = /^third_octave\.([0-9.]+)hz\.radial$/.exec(name);
  if (b) {
    const band = (rec.radial_third_octave || []).find((x) => x.nominal_hz === b[1]);
    return band ? band.rms : undefined;
  }
  const sb = /^gmf\.h(\d+)\.sidebands\.band_rms\.radial$/.exec(name);
  if (sb) {  // root sum of squares of the harmonic's sideband lines, in the analysis's order
    const lines = (rec.gmf_sidebands || []).filter((l) => l.order === Number(sb[1]));
    if (!lines.length) return undefined;
    if (lines.some((l) => l.band_rms === null)) return null;  // a line above the band: NaN
    return Math.sqrt(lines.reduce((s, l) => s + l.band_rms * l.band_rms, 0));
  }
  const m = /^gmf\.h(\d+)\.(amplitude|band_rms)\.radial$/.exec(name);
  if (m) {
    const line = rec.gmf_harmonics.find((l) => l.order === Number(m[1]));
    return line ? line[m[2]] : undefined;
  }
  return undefined;
}

async function checkTables(page, analysis) {
  const cells = await page.evaluate(() => Array.from(document.querySelectorAll('td[data-field][data-value]')).map((td) => ({
    cond: td.dataset.cond, metric: td.dataset.metric, field: td.dataset.field, file: td.dataset.file,
    param: td.dataset.param, value: JSON.parse(td.dataset.value), text: td.textContent,
  })));
  const conds = Object.fromEntries(analysis.conditions.map((c) => [c.id, c]));
  const recs = Object.fromEntries(analysis.recordings.map((r) => [r.file, r]));
  let compared = 0;
  for (const c of cells) {
    if (c.param) continue;  // calibration cells are checked against their JSON below
    let want;
    if (c.cond !== undefined && c.field === 'trial') want = recordingMetric(recs[c.file], c.metric);
    else if (c.cond !== undefined) want = conds[c.cond] && conds[c.cond].metrics[c.metric] ? conds[c.cond].metrics[c.metric][c.field] : undefined;
    else want = recs[c.file] ? recs[c.file][c.field] : undefined;
    // Exact equality: both print the same double with the shortest round-trip digits.
    check(want !== undefined && want === c.value,
      `table ${c.cond || c.file} ${c.metric || ''} ${c.field}: page ${c.value}, analyze ${want}`);
    compared++;
  }
  return compared;
}

async function main() {
  fs.rmSync(work, { recursive: true, force: true });
  fs.mkdirSync(path.join(work, 'rec'), { recursive: true });
  const files = [];
  const t0 = Date.now();
  if (hour) {
    const f = path.join(work, 'rec', 'hour_600.h5');
    run(['--quiet', 'generate', '-o', f, '--duration', '3600', '--rpm', '600', '--teeth', '31',
      '--damper', 'equivalent_mass', '--condition', 'hour600', '--seed', '5'], { timeoutMs: 900000 });
    files.push(f);
  } else {
    let seed = 1;
    for (const rpm of [600, 1200]) {
      for (const damper of ['equivalent_mass', 'particles']) {
        for (let trial = 1; trial <= 3; trial++) {
          const f = path.join(work, 'rec', `${damper}_${rpm}_${trial}.h5`);
          const amp = (damper === 'particles' ? 0.6 : 1.0) * (rpm / 600) * (1 + 0.04 * trial);
          run(['--quiet', 'generate', '-o', f, '--duration', '20', '--rpm', String(rpm), '--teeth', '31',
            '--damper', damper, '--trial', String(trial), '--seed', String(seed++),
            '--condition', `rpm${rpm}_${damper}`, '--mesh-amplitude', amp.toFixed(3)]);
          files.push(f);
        }
      }
    }
  }
  console.log(`generated ${files.length} recording(s) in ${((Date.now() - t0) / 1000).toFixed(1)} s`);

  const analysis = run(['--json', 'analyze', ...files], { json: true, timeoutMs: 900000 });
  const html = path.join(work, hour ? 'report_hour.html' : 'report.html');
  const pngDir = path.join(work, 'png');
  const extra = [];
  if (!hour && dataDir) {
    extra.push('--calibration', path.join(dataDir, 'calibration_result.json'),
      '--speed-vs-error', path.join(dataDir, 'speed_vs_error.json'), '--png', pngDir,
      '--svg', path.join(work, 'svg'));
  }
  const t1 = Date.now();
  const made = run(['--json', 'report', ...files, ...extra, '-o', html], { json: true, timeoutMs: 900000 });
  const reportSeconds = (Date.now() - t1) / 1000;
  const bytes = fs.statSync(html).size;
  console.log(`report ${html}: ${(bytes / KB).toFixed(0)} kB, ${made.plots} charts, written in ${reportSeconds.toFixed(1)} s`);
  check(made.bytes === bytes, `--json bytes ${made.bytes} equal the file size ${bytes}`);

  // Charts expected from the campaign alone: per condition trials, trace, amplitude, PSD,
  // envelope and spectrogram; RMS and reduction against speed; calibration landscape and
  // features; speed-error.
  const nConditions = hour ? 1 : 4;
  const expectedCharts = hour ? 6 : nConditions * 6 + 2 + 2 + 1;
  check(made.plots === expectedCharts, `report lists ${made.plots} charts, expected ${expectedCharts}`);

  const { context, close } = await launch({ viewport: { width: 1400, height: 1000 } });
  try {
    const { page, problems, openMs } = await openReport(context, html, { timeoutMs: 120000 });
    console.log(`opened in ${openMs} ms`);
    check(problems.console.length === 0, 'console errors: ' + problems.console.join(' | '));
    check(problems.pageErrors.length === 0, 'page errors: ' + problems.pageErrors.join(' | '));
    check(problems.requests.length === 0, 'network requests: ' + problems.requests.join(' | '));
    const errs = await page.evaluate(() => window.damprigReport.errors);
    check(errs.length === 0, 'report script errors: ' + errs.join(' | '));

    const charts = await canvasReport(page);
    check(charts.length === expectedCharts, `${charts.length} chart placeholders, expected ${expectedCharts}`);
    for (const c of charts) {
      check(c.canvases === 1, `chart ${c.id}: ${c.canvases} canvases`);
      check(c.points > 0, `chart ${c.id}: no data points`);
      check(c.coloured > 50, `chart ${c.id}: canvas looks empty (${c.coloured} coloured pixels)`);
    }
    const compared = await checkTables(page, analysis);
    check(compared >= (hour ? 10 : 100), `only ${compared} table cells compared with analyze --json`);
    console.log(`${compared} table cells equal damprig analyze --json`);

    if (!hour) {
      // Interactions: a log-axis toggle and a legend toggle redraw without error.
      await page.locator('#fig-c0-psd .toolbar button').first().click();
      await page.locator('#fig-c0-psd .u-legend .u-series').nth(1).click();
      await page.mouse.move(10, 10);
      const after = await canvasReport(page);
      check(after.find((c) => c.id === 'c0-psd').coloured > 50, 'PSD chart empty after toggles');
      const errs2 = await page.evaluate(() => window.damprigReport.errors);
      check(errs2.length === 0 && problems.pageErrors.length === 0, 'errors after interaction');
      // Calibration numbers as in the hand-made result.
      const cal = JSON.parse(fs.readFileSync(path.join(dataDir, 'calibration_result.json'), 'utf8'));
      const cells = await page.evaluate(() => Array.from(document.querySelectorAll('td[data-param]')).map((td) => [td.dataset.param, td.dataset.field, JSON.parse(td.dataset.value)]));
      for (const [name, field, v] of cells) {
        const p = cal.parameters.find((q) => q.name === name);
        check(p && p[field] === v, `calibration ${name}.${field}: page ${v}, file ${p && p[field]}`);
      }
      check(cells.length === 3 * cal.parameters.length, 'calibration parameter cells');
      // PNGs: one per chart at width x scale device pixels.
      const pngs = made.png || [];
      check(pngs.length === expectedCharts, `${pngs.length} PNGs, expected ${expectedCharts}`);
      for (const f of pngs) {
        const b = fs.readFileSync(f);
        const w = b.readUInt32BE(16);
        check(b.slice(1, 4).toString() === 'PNG' && w === 900 * 2, `${f}: width ${w}, expected 1800`);
      }
      // SVGs: one per chart, well-formed, 900 px wide, a line per drawn series of every x-y
      // chart (a gap splits a line, so at least that many), the raster of a heatmap inside.
      const svgs = made.svg || [];
      check(svgs.length === expectedCharts, `${svgs.length} SVGs, expected ${expectedCharts}`);
      const svgPage = await context.newPage();
      for (const f of svgs) {
        const text = fs.readFileSync(f, 'utf8');
        const parsed = await svgPage.evaluate((t) => {
          const d = new DOMParser().parseFromString(t, 'image/svg+xml');
          if (d.querySelector('parsererror')) return { error: d.querySelector('parsererror').textContent };
          const r = d.documentElement;
          return { width: r.getAttribute('width'), lines: r.querySelectorAll('polyline').length,
            circles: r.querySelectorAll('circle').length, images: r.querySelectorAll('image').length };
        }, text);
        check(!parsed.error, `${f}: not well-formed SVG: ${parsed.error}`);
        check(parsed.width === '900', `${f}: width ${parsed.width}, expected 900`);
        check(parsed.lines + parsed.circles + parsed.images > 0, `${f}: draws nothing`);
      }
      const ampSvg = svgs.find((f) => path.basename(f).startsWith('c0-amplitude'));
      if (ampSvg) {
        const text = fs.readFileSync(ampSvg, 'utf8');
        const series = await page.evaluate(() => JSON.parse(document.getElementById('damprig-data').textContent).plots.find((q) => q.id === 'c0-amplitude').series.length);
        const lines = (text.match(/<polyline /g) || []).length;
        check(lines >= series, `c0-amplitude SVG: ${lines} lines for ${series} series`);
      }
      const heat = svgs.find((f) => path.basename(f).startsWith('c0-spectrogram'));
      check(heat && fs.readFileSync(heat, 'utf8').includes('href="data:image/png;base64,'), 'spectrogram SVG embeds its raster');
      await svgPage.close();
    } else {
      check(bytes < MAX_HOUR_REPORT_BYTES, `one-hour report is ${bytes} bytes, limit ${MAX_HOUR_REPORT_BYTES}`);
      check(openMs < MAX_HOUR_OPEN_MS, `one-hour report opened in ${openMs} ms, limit ${MAX_HOUR_OPEN_MS}`);
      // No peak hidden: the envelope's extremes are the record's (to the 6 digits charts keep).
      const info = run(['--json', 'info', files[0]], { json: true, timeoutMs: 900000 });
      const trace = await page.evaluate(() => {
        const doc = JSON.parse(document.getElementById('damprig-data').textContent);
        const p = doc.plots.find((q) => q.id === 'c0-trace');
        return p.series.map((s) => {
          const v = s.values.filter((x) => x !== null);
          return [Math.min(...v), Math.max(...v)];
        });
      });
      info.channel_summary.forEach((s, c) => {
        const near = (a, b) => Math.abs(a - b) <= 1e-5 * Math.abs(b);  // 6 significant digits
        check(near(trace[c][0], s.min) && near(trace[c][1], s.max),
          `trace ${s.name}: envelope [${trace[c]}] vs record [${s.min}, ${s.max}]`);
      });
      console.log(`one-hour report: ${(bytes / KB / KB).toFixed(2)} MB, opened in ${openMs} ms`);
    }

    const shot = path.join(work, hour ? 'report_hour.png' : 'report.png');
    await page.screenshot({ path: shot, fullPage: true });
    console.log('screenshot ' + shot);
    if (shots && !hour) {
      fs.mkdirSync(shots, { recursive: true });
      await page.evaluate(() => window.damprigReport.resize(900, 300));
      for (const [id, name] of [['trend-rms-rpm', 'report-rms-vs-speed'], ['c0-trials', 'report-trials'],
        ['c0-trace', 'report-trace'], ['c0-amplitude', 'report-amplitude'], ['c0-psd', 'report-psd'],
        ['c1-envelope', 'report-envelope'],
        ['c0-spectrogram', 'report-spectrogram'], ['cal-landscape', 'report-calibration-landscape']]) {
        await page.locator('#fig-' + id).screenshot({ path: path.join(shots, name + '.png') });
      }
      await page.locator('section.condition:not(:has(h2 .tag)) table.metrics').first().screenshot({ path: path.join(shots, 'report-condition-table.png') });
      await page.evaluate(() => window.scrollTo(0, 0));
      await page.screenshot({ path: path.join(shots, 'report-header.png') });
      console.log('user-guide screenshots in ' + shots);
    }
  } finally {
    await close();
    // The one-hour recording is 440 MB; the report and screenshot stay as test artifacts.
    if (hour) fs.rmSync(path.join(work, 'rec'), { recursive: true, force: true });
  }
}

const watchdog = setTimeout(() => { console.error('FAIL: browser test timed out'); process.exit(1); }, 850000);
try {
  await main();
} catch (e) {
  failures++;
  console.error('FAIL: ' + (e && e.stack ? e.stack : e));
}
clearTimeout(watchdog);
console.log(`${passes} passed, ${failures} failed`);
process.exit(failures ? 1 : 0);
