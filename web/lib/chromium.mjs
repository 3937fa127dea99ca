// Launching Debian's Chromium through playwright-core, the same way for the PNG renderer and
// the browser tests: headless, no sandbox (CI runs as root), nothing that talks to the network,
// and a fresh profile directory that is removed afterwards.
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { chromium } from 'playwright-core';

export const CHROMIUM_ARGS = [
  '--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
  '--disable-background-networking', '--disable-component-update', '--disable-sync',
];

export async function launch({ executablePath = '/usr/bin/chromium', viewport, deviceScaleFactor = 1, timeoutMs = 60000 } = {}) {
  if (!fs.existsSync(executablePath)) {
    throw new Error(`Chromium not found at ${executablePath} (apt-get install chromium)`);
  }
  const userDataDir = fs.mkdtempSync(path.join(os.tmpdir(), 'damprig-chromium-'));
  const context = await chromium.launchPersistentContext(userDataDir, {
    executablePath,
    headless: true,
    args: CHROMIUM_ARGS,
    viewport: viewport || { width: 1280, height: 900 },
    deviceScaleFactor,
    timeout: timeoutMs,
    offline: true,
  });
  context.setDefaultTimeout(timeoutMs);
  const close = async () => {
    await context.close().catch(() => {});
    fs.rmSync(userDataDir, { recursive: true, force: true });
  };
  return { context, close };
}

// Opens a report and records everything a test must refuse: console errors, page errors and
// every request other than the report file itself.
export async function openReport(context, file, { timeoutMs = 60000 } = {}) {
  const page = context.pages()[0] || await context.newPage();
  const problems = { console: [], pageErrors: [], requests: [] };
  const url = 'file://' + path.resolve(file);
  page.on('console', (m) => { if (m.type() === 'error') problems.console.push(m.text()); });
  page.on('pageerror', (e) => problems.pageErrors.push(String(e)));
  page.on('request', (r) => { if (r.url() !== url) problems.requests.push(r.url()); });
  const t0 = Date.now();
  await page.goto(url, { waitUntil: 'load', timeout: timeoutMs });
  await page.waitForFunction(() => window.damprigReport && window.damprigReport.ready === true,
    null, { timeout: timeoutMs });
  const openMs = Date.now() - t0;
  return { page, problems, openMs };
}
