// What the browser tests share: their command line, the prerequisites (with a message that says what
// to run), the real cdnc-server on a free loopback port, and Debian's chromium driven headless by
// playwright-core.
//
//   node tests/browser/<name>.test.mjs --server build/server/cdnc-server --web-root web \
//        [--artifacts test-artifacts/browser] [--base-url http://127.0.0.1:8080 (use a running server)]
//
// Environment fallbacks: CDNC_SERVER, CDNC_WEB_ROOT, CDNC_ARTIFACTS, CDNC_BASE_URL, CHROMIUM.

import { spawn } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
export const repo = path.resolve(here, '..', '..');

function arg(name, env, fallback) {
  const i = process.argv.indexOf(`--${name}`);
  if (i >= 0 && i + 1 < process.argv.length) return process.argv[i + 1];
  return process.env[env] ?? fallback;
}
export const SERVER = arg('server', 'CDNC_SERVER', path.join(repo, 'build', 'server', 'cdnc-server'));
export const WEB_ROOT = path.resolve(arg('web-root', 'CDNC_WEB_ROOT', path.join(repo, 'web')));
export const ARTIFACTS = path.resolve(arg('artifacts', 'CDNC_ARTIFACTS', path.join(repo, 'test-artifacts', 'browser')));
export const EXTERNAL = arg('base-url', 'CDNC_BASE_URL', '');
export const CHROMIUM = process.env.CHROMIUM ?? '/usr/bin/chromium';
export const FIGURES = ['4a', '4b', '5', '6a', '6b', '7', '8'];

function need(ok, message) {
  if (!ok) {
    console.error(`browser test: ${message}`);
    process.exit(1);
  }
}

//! Exits with a message when the vendored uPlot, chromium, the server or playwright-core is missing.
export async function prerequisites() {
  need(fs.existsSync(path.join(WEB_ROOT, 'vendor', 'uPlot.esm.js')), `${WEB_ROOT}/vendor/uPlot.esm.js is missing: run \`npm ci && npm run vendor\` in ${repo}`);
  need(fs.existsSync(CHROMIUM), `${CHROMIUM} is missing: apt-get install -y chromium`);
  need(EXTERNAL || fs.existsSync(SERVER), `cdnc-server not found at ${SERVER}`);
  let chromium;
  try {
    ({ chromium } = await import('playwright-core'));
  } catch {
    need(false, `playwright-core is not installed: run \`npm ci\` in ${repo}`);
  }
  fs.mkdirSync(ARTIFACTS, { recursive: true });
  return chromium;
}

async function waitForHealth(base, child, ms) {
  const deadline = Date.now() + ms;
  while (Date.now() < deadline) {
    if (child && child.exitCode !== null) throw new Error(`cdnc-server exited with ${child.exitCode}`);
    try {
      const res = await fetch(`${base}/api/health`);
      if (res.ok) return;
    } catch { /* not listening yet */ }
    await new Promise((r) => setTimeout(r, 100));
  }
  throw new Error(`cdnc-server did not answer /api/health within ${ms} ms`);
}

//! The server under test: --base-url's, or a fresh cdnc-server on a free port (--port 0: it picks
//! one and logs "listening on http://127.0.0.1:PORT"), with `extraArgs` after the usual ones.
//! `stop()` ends it and saves its log as `logName`.
export async function startServer(logName = 'server.log', extraArgs = []) {
  if (EXTERNAL && !extraArgs.length) return { base: EXTERNAL.replace(/\/$/, ''), child: null, log: () => '', stop: async () => {} };
  const child = spawn(SERVER, ['--host', '127.0.0.1', '--port', '0', '--web-root', WEB_ROOT, '--data-dir', '', ...extraArgs], { stdio: ['ignore', 'pipe', 'pipe'] });
  let log = '';
  const port = await new Promise((resolve, reject) => {
    const timer = setTimeout(() => reject(new Error(`cdnc-server did not log its port within 10 s:\n${log}`)), 10000);
    const scan = (d) => {
      log += d;
      const m = log.match(/listening on http:\/\/[^\s:]+:(\d+)/);
      if (m) { clearTimeout(timer); resolve(Number(m[1])); }
    };
    child.stdout.on('data', scan);
    child.stderr.on('data', scan);
    child.once('exit', (code) => { clearTimeout(timer); reject(new Error(`cdnc-server exited with ${code}:\n${log}`)); });
  });
  const base = `http://127.0.0.1:${port}`;
  await waitForHealth(base, child, 10000);
  return {
    base,
    child,
    log: () => log,
    async stop() {
      child.kill('SIGTERM');
      await new Promise((r) => { if (child.exitCode !== null) r(); else child.once('exit', r); setTimeout(r, 3000); });
      fs.writeFileSync(path.join(ARTIFACTS, logName), log);
    },
  };
}

//! Chromium with a fresh profile (Playwright refuses --user-data-dir in args), downloads allowed,
//! and every console error and page error collected in `errors`.
export async function launchBrowser(chromium, viewport = { width: 1400, height: 1000 }) {
  const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'cdnc-chromium-'));
  const context = await chromium.launchPersistentContext(profile, {
    executablePath: CHROMIUM,
    headless: true,
    args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
      '--disable-component-update', '--disable-sync'],
    viewport,
    acceptDownloads: true,
  });
  const page = context.pages()[0] ?? await context.newPage();
  const errors = [];
  page.on('console', (msg) => {
    if (msg.type() === 'error') errors.push(msg.text());
  });
  page.on('pageerror', (err) => { errors.push(`pageerror: ${err.message}`); if (process.env.CDNC_DEBUG) console.error(err.stack); });
  return {
    context,
    page,
    errors,
    async close() {
      await context.close();
      fs.rmSync(profile, { recursive: true, force: true });
    },
  };
}

//! A server and a browser on its dashboard, ready (body[data-ready]); the controller catalogue
//! of GET /api/controllers by kind. close() stops both.
export async function openDashboard(chromium, logName) {
  const server = await startServer(logName);
  const browser = await launchBrowser(chromium);
  const { page } = browser;
  await page.goto(`${server.base}/`);
  await page.waitForSelector('body[data-ready="true"]', { timeout: 10000 });
  const catalogue = new Map((await (await fetch(`${server.base}/api/controllers`)).json()).controllers
    .map((c) => [c.kind, c]));
  return {
    server, browser, page, base: server.base, catalogue,
    async close() {
      await browser.close();
      await server.stop();
    },
  };
}

//! Sets a form field by its dotted key (a select or an input); a hidden field is left alone.
export async function setField(page, key, value) {
  const sel = `[data-field="${key}"]`;
  if (!(await page.isVisible(sel))) return;         // e.g. the horizon of an offline run
  const tag = await page.$eval(sel, (e) => e.tagName);
  if (tag === 'SELECT') await page.selectOption(sel, String(value));
  else await page.fill(sel, String(value));
}

export async function setFields(page, values) {
  for (const [k, v] of Object.entries(values)) await setField(page, k, v);
}

//! A screenshot into the artefacts directory, after two animation frames (the last draw is in).
export async function shot(page, name, fullPage = false) {
  await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
  await page.screenshot({ path: path.join(ARTIFACTS, `${name}.png`), fullPage });
}

//! Waits until the path editor's reference of its current route has arrived, and is drawn (two
//! animation frames later).
export async function pathPreviewDrawn(page) {
  await page.waitForFunction(() => {
    const root = document.querySelector('[data-path-editor]');
    return root.dataset.preview && root.dataset.preview !== 'pending';
  }, null, { timeout: 10000 });
  await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
}

//! A PNG of the path editor beside figure 4a (the docs' path-editor.png), written to `file`;
//! returns its size in bytes. The waypoint editor must be open and its preview drawn.
export async function pathEditorPicture(page, file) {
  const form = await page.locator('[data-form]').boundingBox();
  const fig = await page.locator('[data-figure="4a"]').boundingBox();
  const x = Math.min(form.x, fig.x), y = Math.min(form.y, fig.y);
  const clip = { x, y, width: Math.max(form.x + form.width, fig.x + fig.width) - x,
    height: Math.min(Math.max(form.y + form.height, fig.y + fig.height), y + 900) - y };
  await page.screenshot({ path: file, clip });
  return fs.statSync(file).size;
}

//! axe-core's violations on the page as it is, [{id, impact, nodes}] (the first 3 nodes of each).
//! Evaluated through the DevTools protocol: the server's Content-Security-Policy forbids an inline
//! script tag, and rightly.
export async function axeViolations(page) {
  if (!(await page.evaluate(() => typeof window.axe === 'object'))) {
    await page.evaluate(fs.readFileSync(path.join(repo, 'node_modules', 'axe-core', 'axe.min.js'), 'utf8'));
  }
  return page.evaluate(async () => {
    const r = await window.axe.run(document, { resultTypes: ['violations'] });
    return r.violations.map((v) => ({ id: v.id, impact: v.impact, nodes: v.nodes.slice(0, 3).map((n) => n.target.join(' ')) }));
  });
}
