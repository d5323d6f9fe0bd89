// Browser test of the dashboard (issue 4): Debian's chromium, headless, driven by playwright-core,
// against the real cdnc-server started on a free loopback port.
//
//   node tests/browser/dashboard.test.mjs --server build/server/cdnc-server --web-root web \
//        [--artifacts test-artifacts/browser] [--base-url http://127.0.0.1:8080 (use a running server)]
//
// Environment fallbacks: CDNC_SERVER, CDNC_WEB_ROOT, CDNC_ARTIFACTS, CDNC_BASE_URL, CHROMIUM.
// Screenshots and downloaded files go to the artefacts directory.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import net from 'node:net';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const repo = path.resolve(here, '..', '..');

function arg(name, env, fallback) {
  const i = process.argv.indexOf(`--${name}`);
  if (i >= 0 && i + 1 < process.argv.length) return process.argv[i + 1];
  return process.env[env] ?? fallback;
}
const SERVER = arg('server', 'CDNC_SERVER', path.join(repo, 'build', 'server', 'cdnc-server'));
const WEB_ROOT = path.resolve(arg('web-root', 'CDNC_WEB_ROOT', path.join(repo, 'web')));
const ARTIFACTS = path.resolve(arg('artifacts', 'CDNC_ARTIFACTS', path.join(repo, 'test-artifacts', 'browser')));
const EXTERNAL = arg('base-url', 'CDNC_BASE_URL', '');
const CHROMIUM = process.env.CHROMIUM ?? '/usr/bin/chromium';
const FIGURES = ['4a', '4b', '5', '6a', '6b', '7', '8'];
const TIME_FIGURES = ['4a', '4b', '5', '6a', '6b', '7'];

// ---- prerequisites, with a message that says what to run -----------------------------------------

function need(ok, message) {
  if (!ok) {
    console.error(`dashboard test: ${message}`);
    process.exit(1);
  }
}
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

// ---- the server ----------------------------------------------------------------------------------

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

//! A TCP relay between the browser and the server whose connections the test can cut, so that
//! EventSource meets a real network drop and reconnects by itself, sending Last-Event-ID.
function startRelay(target) {
  const pairs = new Set();
  const relay = net.createServer((client) => {
    const upstream = net.connect(Number(target.port), target.hostname);
    const pair = [client, upstream];
    pairs.add(pair);
    const end = () => { pairs.delete(pair); client.destroy(); upstream.destroy(); };
    client.on('error', end).on('close', end);
    upstream.on('error', end).on('close', end);
    client.pipe(upstream);
    upstream.pipe(client);
  });
  return new Promise((resolve) => relay.listen(0, '127.0.0.1', () => resolve({
    url: `http://127.0.0.1:${relay.address().port}`,
    cut() { const n = pairs.size; for (const [c, u] of [...pairs]) { c.destroy(); u.destroy(); } return n; },
    close() { this.cut(); relay.close(); },
  })));
}

let server = null, serverLog = '', base = EXTERNAL.replace(/\/$/, '');
let context, page, relay;
const consoleErrors = [];
let expectedHttpErrors = 0;   // "Failed to load resource" lines we cause on purpose (the 400 test)
let dropsCaused = 0;          // connections the test cut on purpose

before(async () => {
  if (!base) {
    // --port 0: the server picks a free port and logs "listening on http://127.0.0.1:PORT".
    server = spawn(SERVER, ['--host', '127.0.0.1', '--port', '0', '--web-root', WEB_ROOT, '--data-dir', ''], { stdio: ['ignore', 'pipe', 'pipe'] });
    const port = await new Promise((resolve, reject) => {
      const timer = setTimeout(() => reject(new Error(`cdnc-server did not log its port within 10 s:\n${serverLog}`)), 10000);
      const scan = (d) => {
        serverLog += d;
        const m = serverLog.match(/listening on http:\/\/[^\s:]+:(\d+)/);
        if (m) { clearTimeout(timer); resolve(Number(m[1])); }
      };
      server.stdout.on('data', scan);
      server.stderr.on('data', scan);
      server.once('exit', (code) => { clearTimeout(timer); reject(new Error(`cdnc-server exited with ${code}:\n${serverLog}`)); });
    });
    base = `http://127.0.0.1:${port}`;
    await waitForHealth(base, server, 10000);
  }
  const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'cdnc-chromium-'));
  context = await chromium.launchPersistentContext(profile, {
    executablePath: CHROMIUM,
    headless: true,
    args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
      '--disable-component-update', '--disable-sync'],
    viewport: { width: 1400, height: 1000 },
    acceptDownloads: true,
  });
  page = context.pages()[0] ?? await context.newPage();
  page.on('console', (msg) => {
    if (msg.type() === 'error') consoleErrors.push(msg.text());
  });
  page.on('pageerror', (err) => consoleErrors.push(`pageerror: ${err.message}`));
  relay = await startRelay(new URL(base));
  await page.goto(`${relay.url}/`);
  await page.waitForSelector('body[data-ready="true"]', { timeout: 10000 });
});

after(async () => {
  await context?.close();
  relay?.close();
  if (server) {
    server.kill('SIGTERM');
    await new Promise((r) => { if (server.exitCode !== null) r(); else server.once('exit', r); setTimeout(r, 3000); });
    fs.writeFileSync(path.join(ARTIFACTS, 'server.log'), serverLog);
  }
});

// ---- helpers -------------------------------------------------------------------------------------

async function setField(key, value) {
  const sel = `[data-field="${key}"]`;
  if (!(await page.isVisible(sel))) return;         // e.g. the horizon of an offline run
  const tag = await page.$eval(sel, (e) => e.tagName);
  if (tag === 'SELECT') await page.selectOption(sel, String(value));
  else await page.fill(sel, String(value));
}

async function setFields(values) {
  for (const [k, v] of Object.entries(values)) await setField(k, v);
}

const status = () => page.textContent('[data-status]');

async function waitStatus(want, ms) {
  const wanted = [want].flat();
  await page.waitForFunction((w) => w.includes(document.querySelector('[data-status]').textContent), wanted, { timeout: ms });
  return status();
}

async function startRun() {
  const before = await page.evaluate(() => window.cdnc.current?.id ?? null);
  await page.click('[data-action="start"]');
  await page.waitForFunction((b) => window.cdnc.current && window.cdnc.current.id !== b, before, { timeout: 10000 });
  return page.evaluate(() => window.cdnc.current.id);
}

const points = () => page.evaluate((ids) => Object.fromEntries(ids.map((id) => [id, Number(document.querySelector(`[data-figure="${id}"]`).dataset.points ?? -1)])), FIGURES);

//! Non-background pixels inside the plotting area of a figure's canvas: proof that it drew data.
function inkedPixels(id) {
  return page.evaluate((fig) => {
    const u = window.cdnc.figures.items[fig].u;
    const { left, top, width, height } = u.bbox;
    const img = u.ctx.getImageData(left, top, width, height).data;
    let n = 0;
    for (let i = 3; i < img.length; i += 4) if (img[i] > 0) n++;
    return n;
  }, id);
}

async function shot(name, fullPage = false) {
  await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
  await page.screenshot({ path: path.join(ARTIFACTS, `${name}.png`), fullPage });
}

const SMALL = {
  'trajectory.kind': 'paper', 'trajectory.duration': 12, 'tuning.mode': 'online', 'tuning.horizon': 5,
  'pso.particles': 6, 'pso.iterations': 4, 'pso.seed': 3, realtime_factor: 0,
};

// ---- tests (in order, sharing one page) ---------------------------------------------------------

test('the form is filled from GET /api/config', async () => {
  const config = await (await fetch(`${base}/api/config`)).json();
  for (const key of ['robot.mass', 'robot.inertia', 'pso.particles', 'pso.iterations', 'pso.seed', 'tuning.horizon',
    'disturbance.amplitude', 'disturbance.frequency', 'trajectory.duration']) {
    const want = key.split('.').reduce((o, k) => o[k], config);
    assert.equal(Number(await page.inputValue(`[data-field="${key}"]`)), want, key);
  }
  assert.equal(await page.inputValue('[data-field="trajectory.kind"]'), config.trajectory.kind);
  assert.equal(await page.inputValue('[data-field="tuning.mode"]'), config.tuning.mode);
  assert.equal(await status(), 'idle');
  // Before any run, 4a previews the desired path of the form's settings.
  const preview = await page.evaluate(() => window.cdnc.figures.items['4a'].u.data.at(-1)[0].length);
  assert.equal(preview, Math.round(config.trajectory.duration / config.sample_time));
  await shot('initial-1400');
});

test('a bad field shows the server\'s 400 error next to that field', async () => {
  await setField('robot.mass', -1);
  const [response] = await Promise.all([
    page.waitForResponse((r) => r.url().endsWith('/api/runs') && r.request().method() === 'POST'),
    page.click('[data-action="start"]'),
  ]);
  expectedHttpErrors++;
  assert.equal(response.status(), 400);
  const body = await response.json();
  assert.equal(body.field, 'robot.mass');
  const slot = '[data-error-for="robot.mass"]';
  await page.waitForFunction((s) => document.querySelector(s).textContent.length > 0, slot);
  assert.equal(await page.textContent(slot), body.error);
  assert.equal(await page.getAttribute('[data-field="robot.mass"]', 'aria-invalid'), 'true');
  assert.ok(await page.isVisible(slot));
  assert.equal(await page.textContent('[data-error-for=""]'), '', 'the error is not shown form-wide');
  assert.equal(await status(), 'idle', 'no run was started');
  await shot('400-robot-mass');
  await page.click('[data-action="reset"]');
  assert.equal(await page.textContent(slot), '');
});

test('a small online run streams to done and every figure draws its data', async () => {
  await setFields(SMALL);
  const id = await startRun();
  assert.equal(await waitStatus(['done', 'failed', 'cancelled'], 60000), 'done');
  await page.waitForFunction(() => document.querySelector('[data-figure="8"]').dataset.points === String(window.cdnc.current.length));
  const run = await page.evaluate(() => {
    const r = window.cdnc.current;
    return { id: r.id, n: r.length, expected: r.expected, gaps: r.gaps, duplicates: r.duplicates, mse: r.mse, cols: r.cols, desired: r.desired, config: r.config };
  });
  assert.equal(run.id, id);
  assert.equal(run.n, 30, '12 s at Ts = 0.4 s');
  assert.equal(run.expected, 30);
  assert.equal(run.gaps, 0);
  const pts = await points();
  for (const f of FIGURES) assert.equal(pts[f], 30, `figure ${f} points`);
  for (const f of FIGURES) assert.ok(await inkedPixels(f) > 200, `figure ${f} has ink in its plot area`);
  assert.ok(Number.isFinite(run.mse), 'mse');
  assert.match(await page.textContent('[data-mse]'), /\d/);
  assert.equal(await page.evaluate(() => Number(document.querySelector('[data-progress]').value)), 1);

  // The derived references are those of MODEL.md: with them eq. 21 gives back each row's cost.
  const c = run.cols;
  for (let k = 0; k < run.n; k++) {
    const cost = c.e_x[k] ** 2 + c.e_y[k] ** 2 + c.e_theta[k] ** 2
      + (c.wheel_right_ref[k] - c.wheel_right[k]) ** 2 + (c.wheel_left_ref[k] - c.wheel_left[k]) ** 2;
    assert.ok(Math.abs(cost - c.cost[k]) <= 1e-6 * Math.max(1, Math.abs(c.cost[k])), `cost(${k}) ${cost} vs ${c.cost[k]}`);
    assert.ok(Math.abs(run.desired.x[k] - c.x_ref[k]) < 1e-9 && Math.abs(run.desired.y[k] - c.y_ref[k]) < 1e-9, `desired path at ${k}`);
    if (k) assert.ok(Math.abs(c.t[k] - c.t[k - 1] - 0.4) < 1e-9, `t step at ${k}`);
  }
  // The run MSE is the mean cost (MODEL.md, eq. 21).
  const mean = c.cost.reduce((a, b) => a + b, 0) / run.n;
  assert.ok(Math.abs(mean - run.mse) <= 1e-9 * Math.max(1, mean), `mse ${run.mse} vs mean cost ${mean}`);

  // Downloads of the finished run.
  for (const [sel, type] of [['[data-download="csv"]', 'text/csv'], ['[data-download="json"]', 'application/json']]) {
    const href = await page.getAttribute(sel, 'href');
    assert.ok(href, `${sel} has a link`);
    const res = await fetch(new URL(href, base));   // the page's links are relative
    assert.equal(res.status, 200, href);
    assert.ok((res.headers.get('content-type') ?? '').startsWith(type), `${href}: ${res.headers.get('content-type')}`);
    const text = await res.text();
    if (type === 'text/csv') {
      const lines = text.trim().split('\n');
      assert.equal(lines[0].trim(), 't,x,y,theta,v,omega,wheel_right,wheel_left,tau_right,tau_left,x_ref,y_ref,theta_ref,e_x,e_y,e_theta,cost');
      assert.equal(lines.length, 31);
    } else {
      JSON.parse(text);
    }
  }
  const [download] = await Promise.all([page.waitForEvent('download'), page.click('[data-figure="4a"] [data-action="png"]')]);
  const pngPath = path.join(ARTIFACTS, `download-${download.suggestedFilename()}`);
  await download.saveAs(pngPath);
  const png = fs.readFileSync(pngPath);
  assert.equal(png.subarray(1, 4).toString(), 'PNG');
  assert.ok(png.length > 5000, 'figure PNG has content');
  await shot('small-online-done-1400');
});

test('a dropped stream resumes with nothing duplicated or lost, and the second run overlays the first', async () => {
  const first = await page.evaluate(() => window.cdnc.current.id);
  await setFields({ ...SMALL, 'trajectory.duration': 40, realtime_factor: 5, 'pso.seed': 4 });
  const id = await startRun();
  // 1. A real network drop: EventSource reconnects on its own and sends Last-Event-ID.
  await page.waitForFunction(() => window.cdnc.current.length >= 10, null, { timeout: 30000 });
  const cutAt = await page.evaluate(() => window.cdnc.current.lastEventId);
  const cut = relay.cut();
  assert.ok(cut >= 1, 'the event stream went through the relay');
  dropsCaused += cut;
  await page.waitForFunction((n) => window.cdnc.current.lastEventId > n + 5, cutAt, { timeout: 15000 });
  // 2. The page's own reopen (what it does when the browser gives up): ?last_event_id= cursor.
  await page.waitForFunction(() => window.cdnc.current.length >= 60, null, { timeout: 30000 });
  await page.evaluate((rid) => window.cdnc.streams.get(rid)?.drop(), id);
  assert.equal(await waitStatus(['done', 'failed', 'cancelled'], 60000), 'done');
  const r = await page.evaluate(() => {
    const c = window.cdnc.current;
    return { n: c.length, gaps: c.gaps, duplicates: c.duplicates, t: c.cols.t, compare: window.cdnc.compare?.id, last: c.lastEventId, connects: c.connects };
  });
  assert.equal(r.n, 100);
  assert.equal(r.gaps, 0, 'no event id skipped');
  assert.equal(r.duplicates, 0, 'the server resumed after the last id: nothing sent twice');
  assert.equal(r.connects, 2, 'the network drop was healed by EventSource itself, the page reopened once');
  for (let k = 0; k < r.n; k++) assert.ok(Math.abs(r.t[k] - 0.4 * k) < 1e-9, `sample ${k} once and in order`);
  // The server's own log, read in one go, has exactly as many events as the page applied.
  const log = await (await fetch(`${base}/api/runs/${id}/events`)).text();
  const ids = [...log.matchAll(/^id: *(\d+)/gm)].map((m) => Number(m[1]));
  assert.equal(ids.length, r.last, 'the page applied every event of the log');
  assert.equal(ids[ids.length - 1], r.last);
  if (server) {
    const subscriptions = serverLog.split('\n').filter((l) => l.includes(`/api/runs/${id}/events`)).length;
    assert.ok(subscriptions >= 3, `three subscriptions in the server log (${subscriptions})`);
  }
  assert.equal(r.compare, first, 'the previous run is overlaid');
  await page.waitForFunction(() => document.querySelector('[data-figure="8"]').dataset.points === '100');
  const cmp = await page.evaluate((ids) => ids.map((f) => Number(document.querySelector(`[data-figure="${f}"]`).dataset.comparePoints)), FIGURES);
  for (const [i, f] of FIGURES.entries()) assert.equal(cmp[i], 30, `figure ${f} overlays the 30 samples of the first run`);
  await shot('overlay-two-runs-1400');
});

test('stop cancels a running run', async () => {
  await page.click('[data-action="clear-compare"]');
  await setFields({ ...SMALL, 'trajectory.duration': 60, realtime_factor: 2 });
  const id = await startRun();
  await page.waitForFunction(() => window.cdnc.current.length >= 3, null, { timeout: 30000 });
  assert.equal(await status(), 'running');
  assert.ok(await page.isEnabled('[data-action="stop"]'));
  const t0 = Date.now();
  await page.click('[data-action="stop"]');
  assert.equal(await waitStatus(['cancelled', 'done', 'failed'], 5000), 'cancelled');
  const ms = Date.now() - t0;
  const info = await (await fetch(`${base}/api/runs/${id}`)).json();
  assert.equal(info.status, 'cancelled');
  const n = await page.evaluate(() => window.cdnc.current.length);
  assert.ok(n < 150, `stopped early (${n} of 150 samples)`);
  assert.ok(await page.isDisabled('[data-action="stop"]'));
  assert.equal(await page.getAttribute('[data-download="csv"]', 'aria-disabled'), 'true');
  console.log(`# cancelled after ${n} samples, status shown ${ms} ms after the click`);
  await shot('cancelled-1400');
});

test('an offline run draws best MSE against iteration in figure 8', async () => {
  await setFields({ ...SMALL, 'tuning.mode': 'offline', 'pso.particles': 5, 'pso.iterations': 6 });
  await startRun();
  assert.equal(await waitStatus(['done', 'failed', 'cancelled'], 60000), 'done');
  await page.waitForFunction(() => document.querySelector('[data-figure="7"]').dataset.points === '30');
  const r = await page.evaluate(() => ({ it: window.cdnc.current.iter, mode: window.cdnc.current.mode }));
  assert.equal(r.mode, 'offline');
  assert.equal(r.it.iteration.length, 6);
  for (let i = 1; i < r.it.best_mse.length; i++) assert.ok(r.it.best_mse[i] <= r.it.best_mse[i - 1], 'best MSE never increases');
  const pts = await points();
  assert.equal(pts['8'], 6);
  for (const f of TIME_FIGURES) assert.equal(pts[f], 30, f);
  assert.match(await page.textContent('[data-fig8-mode]'), /iteration/);
  assert.ok(await inkedPixels('8') > 100);
  await shot('offline-1400');
  await page.locator('[data-figure="8"]').screenshot({ path: path.join(ARTIFACTS, 'offline-fig8.png') });
});

test('the default run animates visibly and finishes within 20 s', async () => {
  await page.click('[data-action="reset"]');
  await page.click('[data-action="clear-compare"]').catch(() => {});
  const t0 = Date.now();
  await startRun();
  // Watch figure 4a grow: many distinct, increasing sample counts over several seconds.
  const seen = [];
  let midShot = false;
  while (Date.now() - t0 < 25000) {
    const s = await status();
    const p = Number(await page.getAttribute('[data-figure="4a"]', 'data-points'));
    if (seen[seen.length - 1] !== p) seen.push(p);
    if (!midShot && p > 100) { await shot('default-run-midway-1400'); midShot = true; }
    if (['done', 'failed', 'cancelled'].includes(s)) break;
    await page.waitForTimeout(200);
  }
  const elapsed = (Date.now() - t0) / 1000;
  assert.equal(await status(), 'done', `status after ${elapsed} s`);
  assert.ok(elapsed <= 20, `default run took ${elapsed.toFixed(1)} s`);
  assert.ok(elapsed >= 3, `default run animates over time (${elapsed.toFixed(1)} s)`);
  assert.ok(seen.length >= 15, `4a redrew with ${seen.length} distinct sample counts`);
  for (let i = 1; i < seen.length; i++) assert.ok(seen[i] > seen[i - 1], 'samples only grow');
  await page.waitForFunction(() => document.querySelector('[data-figure="8"]').dataset.points === '300');
  const pts = await points();
  for (const f of FIGURES) assert.equal(pts[f], 300, f);
  console.log(`# default run: ${elapsed.toFixed(1)} s, ${seen.length} distinct frames sampled`);
  await shot('default-run-done-1400');
  await shot('default-run-done-1400-full', true);
  for (const f of ['4a', '7', '8']) await page.locator(`[data-figure="${f}"]`).screenshot({ path: path.join(ARTIFACTS, `default-fig${f}.png`) });
});

test('layout at 1400x1000: two figure columns, no horizontal scrolling', async () => {
  const m = await page.evaluate(() => {
    const box = (f) => document.querySelector(`[data-figure="${f}"]`).getBoundingClientRect();
    return { scroll: document.documentElement.scrollWidth, a: box('4a'), b: box('4b'), five: box('5') };
  });
  assert.ok(m.scroll <= 1400, `page width ${m.scroll}`);
  assert.ok(m.b.left > m.a.right - 1, '4b beside 4a');
  assert.ok(m.five.left > m.a.right - 1, '5 beside 4a');
  // Equal axis scales in 4a: one metre spans as many pixels in x as in y.
  const ratio = await page.evaluate(() => {
    const u = window.cdnc.figures.items['4a'].u;
    return (u.bbox.width / (u.scales.x.max - u.scales.x.min)) / (u.bbox.height / (u.scales.y.max - u.scales.y.min));
  });
  assert.ok(Math.abs(ratio - 1) < 1e-6, `x/y pixel per metre ratio ${ratio}`);
});

test('past runs can be reopened', async () => {
  await refreshAndOpenOldest();
});

async function refreshAndOpenOldest() {
  await page.click('[data-action="refresh-runs"]');
  await page.waitForFunction(() => document.querySelectorAll('[data-runs] li[data-run-id]').length >= 5);
  const ids = await page.$$eval('[data-runs] li[data-run-id]', (lis) => lis.map((li) => li.dataset.runId));
  const oldest = ids[ids.length - 1];
  await page.click(`[data-runs] li[data-run-id="${oldest}"] [data-action="open"]`);
  await page.waitForFunction((id) => window.cdnc.current.id === id && window.cdnc.current.status === 'done', oldest, { timeout: 10000 });
  await page.waitForFunction(() => document.querySelector('[data-figure="4a"]').dataset.points === '30');
  assert.equal(await status(), 'done');
}

test('readable on a 390x844 phone screen', async () => {
  await page.setViewportSize({ width: 390, height: 844 });
  // Reopen the default run (newest done with 300 samples) in the narrow layout.
  const ids = await page.$$eval('[data-runs] li[data-run-id]', (lis) => lis.map((li) => li.dataset.runId));
  await page.click(`[data-runs] li[data-run-id="${ids[0]}"] [data-action="open"]`);
  await page.waitForFunction(() => document.querySelector('[data-figure="4a"]').dataset.points === '300', null, { timeout: 10000 });
  await page.waitForTimeout(300);
  const m = await page.evaluate((figs) => ({
    scroll: document.documentElement.scrollWidth,
    panels: figs.map((f) => {
      const r = document.querySelector(`[data-figure="${f}"]`).getBoundingClientRect();
      const c = document.querySelector(`[data-figure="${f}"] canvas`).getBoundingClientRect();
      return { f, left: r.left, right: r.right, cw: c.width, ch: c.height };
    }),
    form: document.querySelector('[data-form]').getBoundingClientRect().width,
  }), FIGURES);
  assert.ok(m.scroll <= 390, `no horizontal scrolling (page ${m.scroll} px wide)`);
  for (const p of m.panels) {
    assert.ok(p.left >= 0 && p.right <= 390, `figure ${p.f} inside the screen (${p.left}..${p.right})`);
    assert.ok(p.cw >= 300 && p.ch >= 150, `figure ${p.f} canvas ${p.cw}x${p.ch}`);
  }
  assert.ok(m.form <= 390);
  await page.evaluate(() => window.scrollTo(0, 0));
  await shot('phone-390-top');
  await page.locator('[data-figure="4a"]').scrollIntoViewIfNeeded();
  await shot('phone-390-fig4a');
  await page.locator('[data-figure="8"]').scrollIntoViewIfNeeded();
  await shot('phone-390-fig8');
  await shot('phone-390-full', true);
  await page.setViewportSize({ width: 1400, height: 1000 });
});

test('the console has no errors', async () => {
  // Chromium logs the 400 we provoked and the event stream we cut; anything else is a failure.
  const provoked400 = consoleErrors.filter((t) => /status of 400/.test(t));
  const provokedDrops = consoleErrors.filter((t) => /net::ERR_(INCOMPLETE_CHUNKED_ENCODING|CONNECTION_(RESET|CLOSED)|EMPTY_RESPONSE)/.test(t));
  const unexpected = consoleErrors.filter((t) => !provoked400.includes(t) && !provokedDrops.includes(t));
  console.log(`# console errors: ${JSON.stringify(consoleErrors)}`);
  assert.ok(provoked400.length <= expectedHttpErrors, `400 lines: ${provoked400.length}`);
  assert.ok(provokedDrops.length <= dropsCaused, `dropped-connection lines: ${provokedDrops.length} for ${dropsCaused} cut`);
  assert.deepEqual(unexpected, []);
});
