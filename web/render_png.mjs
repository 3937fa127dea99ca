// Renders every chart of a damprig HTML report to PNG (called by `damprig report --png DIR`).
// Each figure (title, chart, legend, caption) is drawn at --width CSS px with a plotting area of
// --height CSS px, at --scale device pixels per CSS px (2 = 192 DPI at 96 CSS px per inch), and
// written as DIR/<chart id>-<what it shows>.png, without the page's buttons and hover read-outs.
// With --format svg, each chart is written as DIR/<chart id>-<what it shows>.svg instead: a
// vector figure drawn by the report's own script from the chart's data (window.damprigReport.svg).
// Prints "wrote <file>" per file; exits non-zero with a message on any page error.
import fs from 'node:fs';
import path from 'node:path';
import { launch, openReport } from './lib/chromium.mjs';

function arg(name, dflt) {
  const i = process.argv.indexOf('--' + name);
  return i > 0 && i + 1 < process.argv.length ? process.argv[i + 1] : dflt;
}

const html = arg('html');
const out = arg('out');
const width = Number(arg('width', '900'));
const height = Number(arg('height', '320'));
const scale = Number(arg('scale', '2'));
const timeoutMs = 1000 * Number(arg('timeout', '120'));
const format = arg('format', 'png');
if (!html || !out || (format !== 'png' && format !== 'svg')) {
  console.error('usage: node render_png.mjs --html REPORT.html --out DIR [--width 900] [--height 320] [--scale 2] [--format png|svg]');
  process.exit(2);
}

const timer = setTimeout(() => { console.error(`render_png: timed out after ${timeoutMs / 1000} s`); process.exit(3); }, timeoutMs);
const { context, close } = await launch({ executablePath: arg('chromium', '/usr/bin/chromium'), viewport: { width: width + 320, height: 1000 }, deviceScaleFactor: scale, timeoutMs });
try {
  const { page, problems } = await openReport(context, html, { timeoutMs });
  await page.evaluate(([w, h]) => {
    document.body.classList.add('export');
    document.querySelectorAll('figure.chart').forEach((f) => { f.style.width = w + 'px'; });
    window.damprigReport.resize(w, h);
  }, [width, height]);
  const bad = problems.console.concat(problems.pageErrors, problems.requests.map((u) => 'request ' + u));
  const errs = await page.evaluate(() => window.damprigReport.errors);
  if (bad.length || errs.length) throw new Error('the report has errors: ' + bad.concat(errs).join('; '));
  fs.mkdirSync(out, { recursive: true });
  const ids = await page.evaluate(() => Array.from(document.querySelectorAll('.plot[data-plot]')).map((e) => {
    const cap = document.querySelector('#fig-' + e.dataset.plot + ' figcaption');
    return [e.dataset.plot, cap ? cap.textContent : ''];
  }));
  for (const [id, caption] of ids) {
    // The caption names what the chart shows ("Amplitude spectrum: trial01.h5").
    const what = caption.toLowerCase().replace(/\.h5|\.wav|\.flac|\.csv/g, '').replace(/[^a-z0-9]+/g, '-').replace(/^-+|-+$/g, '').slice(0, 80);
    const file = path.join(out, id + (what ? '-' + what : '') + '.' + format);
    if (format === 'svg') {
      const svg = await page.evaluate((i) => window.damprigReport.svg(i), id);
      if (!svg) throw new Error('chart ' + id + ': no SVG');
      fs.writeFileSync(file, svg);
    } else {
      await page.locator('#fig-' + id).screenshot({ path: file, animations: 'disabled' });
    }
    console.log('wrote ' + file);
  }
} catch (e) {
  console.error('render_png: ' + (e && e.message ? e.message : e));
  await close();
  process.exit(1);
}
await close();
clearTimeout(timer);
