// Browser test of the swarm views (issue 12): the `swarm` figure (fitness band of the personal
// bests, log scale, and the diversity on a second axis), the `weights` figure (the driving global
// best, one named line per parameter), both live; and the side panel that shows, for a time picked
// in any time-axis figure, the weights at that sample and the swarm's state there; a run tuned by
// a pagmo optimiser (issue 33) shows its population under its own name, with the same figures.
//
//   node tests/browser/swarm.test.mjs --server build/server/cdnc-server --web-root web
//
// Options and the shared set-up: harness.mjs. Screenshots go to test-artifacts/browser/.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import * as harness from './harness.mjs';

const chromium = await harness.prerequisites();

let dashboard, browser, page, base, catalogue;

before(async () => {
  dashboard = await harness.openDashboard(chromium, 'server-swarm.log');
  ({ browser, page, base, catalogue } = dashboard);
});

after(async () => {
  await dashboard?.close();
});

const shot = (name, fullPage = false) => harness.shot(page, name, fullPage);
const getJson = async (p) => (await fetch(`${base}${p}`)).json();

// 20 s at Ts = 0.4 s: 50 samples; paced (factor 4: about 5 s) so that drawing can be seen part-way.
const SHORT = {
  'trajectory.kind': 'paper', 'trajectory.duration': 20, 'tuning.mode': 'online', 'tuning.horizon': 5,
  'pso.particles': 5, 'pso.iterations': 3, 'pso.seed': 7, realtime_factor: 4, 'controller.kind': 'cdnc',
};
const SAMPLES = 50;

async function startRun(fields) {
  await harness.setFields(page, fields);
  const [response] = await Promise.all([
    page.waitForResponse((r) => r.url().endsWith('/api/runs') && r.request().method() === 'POST'),
    page.click('[data-action="start"]'),
  ]);
  assert.equal(response.status(), 201);
  return String((await response.json()).id);
}

const waitDone = (id) => page.waitForFunction((rid) => window.cdnc.current?.id === rid && window.cdnc.current.status === 'done',
  id, { timeout: 60000 });

//! What the two swarm figures draw: their uPlot data and series labels.
const drawn = (fig) => page.evaluate((f) => {
  const u = window.cdnc.figures.items[f].u;
  return { data: u.data.map((col) => Array.from(col ?? [])), labels: u.series.slice(1).map((s) => s.label),
    scales: Object.fromEntries(Object.entries(u.scales).map(([k, s]) => [k, { distr: s.distr ?? 1 }])),
    bands: (u.bands ?? []).map((b) => b.series), points: Number(document.querySelector(`[data-figure="${f}"]`).dataset.points) };
}, fig);

//! Moves the mouse to time t in a figure's plot area (a hover).
async function hoverAt(fig, t, click = false) {
  await page.locator(`[data-figure="${fig}"] .u-over`).scrollIntoViewIfNeeded();
  const { x, y } = await page.evaluate(({ f, t }) => {
    const u = window.cdnc.figures.items[f].u;
    const r = u.over.getBoundingClientRect();
    return { x: r.left + u.valToPos(t, 'x'), y: r.top + r.height / 2 };
  }, { f: fig, t });
  await page.mouse.move(x, y);
  if (click) await page.mouse.click(x, y);
}

const panel = () => page.evaluate(() => {
  const root = document.querySelector('[data-inspect]');
  return {
    at: root.querySelector('[data-inspect-at]').textContent,
    index: Number(root.dataset.index),
    pinned: root.dataset.pinned,
    state: Object.fromEntries([...root.querySelectorAll('[data-inspect-swarm] dd')].map((d) => [d.dataset.key, Number(d.dataset.value)])),
    weights: [...root.querySelectorAll('[data-inspect-weights] tr[data-param]')].map((tr) => [tr.dataset.param, Number(tr.querySelector('td').dataset.value)]),
  };
});

let onlineId, result;

test('an online run draws the swarm band and the weights live, equal to the result document', async () => {
  onlineId = await startRun(SHORT);
  // Live: part of the run is drawn before it is done.
  await page.waitForFunction(() => {
    const p = Number(document.querySelector('[data-figure="swarm"]').dataset.points);
    return p >= 5 && window.cdnc.current?.status === 'running';
  }, null, { timeout: 30000 });
  const partial = await drawn('weights');
  assert.ok(partial.points > 0 && partial.points < SAMPLES, `weights drawn part-way (${partial.points})`);
  await shot('swarm-streaming-1400');
  await waitDone(onlineId);
  await page.waitForFunction((n) => document.querySelector('[data-figure="swarm"]').dataset.points === String(n), SAMPLES);
  result = await getJson(`/api/runs/${onlineId}/result`);
  const sw = result.swarm;
  assert.equal(sw.t.length, SAMPLES);

  const swarm = await drawn('swarm');
  assert.deepEqual(swarm.labels, ['worst', 'mean', 'best', 'diversity']);
  assert.deepEqual(swarm.data[0], sw.t);
  const pos = (a) => a.map((v) => (v > 0 ? v : null));
  assert.deepEqual(swarm.data[1], pos(sw.worst_fitness));
  assert.deepEqual(swarm.data[2], pos(sw.mean_fitness));
  assert.deepEqual(swarm.data[3], pos(sw.best_fitness));
  assert.deepEqual(swarm.data[4], sw.diversity);
  assert.equal(swarm.scales.y.distr, 3, 'fitness on a log scale');
  assert.ok('div' in swarm.scales, 'diversity on its own scale');
  assert.deepEqual(swarm.bands, [[1, 3]], 'a band from worst to best');
  for (let k = 0; k < SAMPLES; k++) assert.ok(sw.best_fitness[k] <= sw.mean_fitness[k] && sw.mean_fitness[k] <= sw.worst_fitness[k]);

  const weights = await drawn('weights');
  assert.deepEqual(weights.labels, catalogue.get('cdnc').parameters, 'one line per parameter, named as GET /api/controllers');
  assert.equal(weights.labels.length, 17);
  assert.deepEqual(weights.data[0], sw.t);
  for (let i = 0; i < 17; i++) assert.deepEqual(weights.data[i + 1], sw.best_weights.map((w) => w[i]), `line ${weights.labels[i]}`);
  assert.deepEqual(sw.best_weights.at(-1), result.weights, 'the last driving weights are the result\'s');
  await page.locator('[data-figure="swarm"]').screenshot({ path: `${harness.ARTIFACTS}/swarm-fig-swarm.png` });
  await page.locator('[data-figure="weights"]').screenshot({ path: `${harness.ARTIFACTS}/swarm-fig-weights.png` });
});

test('hovering a time in any time-axis figure shows that sample\'s weights and swarm state; a click pins it', async () => {
  const sw = result.swarm;
  const names = catalogue.get('cdnc').parameters;
  const expect = (k) => ({ weights: names.map((n, i) => [n, sw.best_weights[k][i]]),
    state: { best_fitness: sw.best_fitness[k], mean_fitness: sw.mean_fitness[k], worst_fitness: sw.worst_fitness[k], diversity: sw.diversity[k] } });
  for (const [fig, k] of [['5', 12], ['7', 30], ['swarm', 41], ['weights', 7], ['4b', 0]]) {
    await hoverAt(fig, sw.t[k]);
    await page.waitForFunction((n) => Number(document.querySelector('[data-inspect]').dataset.index) === n, k, { timeout: 3000 });
    const p = await panel();
    assert.match(p.at, new RegExp(`sample ${k}\\b`), `figure ${fig}: heading names sample ${k}`);
    assert.deepEqual(p.weights, expect(k).weights, `figure ${fig}, sample ${k}: the weights`);
    assert.deepEqual(p.state, expect(k).state, `figure ${fig}, sample ${k}: the swarm`);
  }
  // A click pins sample 20; hovering elsewhere leaves it; unpin lets the hover through again.
  await hoverAt('6a', sw.t[20], true);
  await page.waitForFunction(() => document.querySelector('[data-inspect]').dataset.pinned === 'true');
  await hoverAt('6b', sw.t[33]);
  await page.waitForTimeout(200);
  assert.equal((await panel()).index, 20, 'pinned');
  await shot('swarm-inspect-pinned-1400');
  await page.click('[data-action="unpin"]');
  await hoverAt('6b', sw.t[33]);
  await page.waitForFunction(() => Number(document.querySelector('[data-inspect]').dataset.index) === 33, null, { timeout: 3000 });
});

test('offline: the swarm figures run over PSO iterations; the run\'s samples show the final weights', async () => {
  const id = await startRun({ ...SHORT, 'tuning.mode': 'offline', 'pso.iterations': 6, realtime_factor: 0 });
  await waitDone(id);
  await page.waitForFunction(() => Number(document.querySelector('[data-figure="swarm"]').dataset.points) === 6);
  const doc = await getJson(`/api/runs/${id}/result`);
  const swarm = await drawn('swarm');
  assert.deepEqual(swarm.data[0], [1, 2, 3, 4, 5, 6]);
  assert.deepEqual(doc.swarm.iteration, [1, 2, 3, 4, 5, 6]);
  assert.deepEqual(swarm.data[3], doc.swarm.best_fitness);
  assert.match(await page.textContent('[data-figure="swarm"] figcaption'), /per PSO iteration/);
  await hoverAt('swarm', 3);
  await page.waitForFunction(() => Number(document.querySelector('[data-inspect]').dataset.index) === 2, null, { timeout: 3000 });
  assert.match((await panel()).at, /PSO iteration 3/);
  assert.deepEqual((await panel()).weights.map((w) => w[1]), doc.swarm.best_weights[2]);
  await hoverAt('5', 8);
  await page.waitForFunction(() => Number(document.querySelector('[data-inspect]').dataset.index) === 5, null, { timeout: 3000 });
  assert.match((await panel()).at, /final weights/);
  assert.deepEqual((await panel()).weights.map((w) => w[1]), doc.weights);
});

test('a kanayama run names its five gains', async () => {
  const id = await startRun({ ...SHORT, 'controller.kind': 'kanayama', realtime_factor: 0 });
  await waitDone(id);
  await page.waitForFunction((n) => document.querySelector('[data-figure="weights"]').dataset.points === String(n), SAMPLES);
  const weights = await drawn('weights');
  assert.deepEqual(weights.labels, ['k_x', 'k_y', 'k_theta', 'k_v', 'k_omega']);
  await hoverAt('4b', 10);
  await page.waitForFunction(() => Number(document.querySelector('[data-inspect]').dataset.index) === 25, null, { timeout: 3000 });
  assert.deepEqual((await panel()).weights.map((w) => w[0]), ['k_x', 'k_y', 'k_theta', 'k_v', 'k_omega']);
  await shot('swarm-kanayama-1400', true);
});

test('a CMA-ES run shows its population named for what it is; the PSO words stay PSO\'s', async () => {
  const title = () => page.textContent('[data-figure="swarm"] [data-caption-title]');
  assert.equal(await title(), 'Swarm · fitness of the personal bests and diversity', 'a PSO run: the swarm');
  // 5 × 4 = 20 evaluations a sample: one generation of CMA-ES's default population of 20.
  const id = await startRun({ ...SHORT, 'pso.iterations': 4, 'tuning.optimizer': 'cmaes', realtime_factor: 0 });
  await waitDone(id);
  await page.waitForFunction((n) => document.querySelector('[data-figure="swarm"]').dataset.points === String(n), SAMPLES);
  const doc = await getJson(`/api/runs/${id}/result`);
  assert.equal(doc.optimizer, 'cmaes');
  const swarm = await drawn('swarm');
  assert.deepEqual(swarm.labels, ['worst', 'mean', 'best', 'diversity']);
  assert.deepEqual(swarm.data[3], doc.swarm.best_fitness.map((v) => (v > 0 ? v : null)));
  assert.equal(await title(), 'Population (CMA-ES) · fitness of the incumbent and the population, and diversity');
  const caption = await page.textContent('[data-figure="swarm"] figcaption');
  assert.match(caption, /incumbent/);
  assert.doesNotMatch(caption, /swarm|particle|personal best/i, 'no swarm words for a CMA-ES population');
  assert.match(await page.textContent('[data-figure="weights"] figcaption'), /the incumbent that drives each sample/);
  await hoverAt('5', doc.swarm.t[10]);
  await page.waitForFunction(() => Number(document.querySelector('[data-inspect]').dataset.index) === 10, null, { timeout: 3000 });
  const p = await panel();
  assert.match(p.at, /sample 10 · CMA-ES population/);
  assert.deepEqual(p.state, { best_fitness: doc.swarm.best_fitness[10], mean_fitness: doc.swarm.mean_fitness[10],
    worst_fitness: doc.swarm.worst_fitness[10], diversity: doc.swarm.diversity[10] }, 'the same keys and figures as a swarm');
  const terms = await page.$$eval('[data-inspect-swarm] dt', (dts) => dts.map((d) => d.textContent));
  assert.deepEqual(terms, ['incumbent fitness', 'population mean fitness', 'population worst fitness', 'diversity']);
  await shot('swarm-cmaes-population-1400');

  // Off line: its generations.
  const off = await startRun({ ...SHORT, 'tuning.mode': 'offline', 'pso.iterations': 12, 'tuning.optimizer': 'cmaes', realtime_factor: 0 });
  await waitDone(off);
  const offDoc = await getJson(`/api/runs/${off}/result`);
  const generations = offDoc.swarm.iteration.length;
  assert.ok(generations >= 2, `${generations} generations`);
  await page.waitForFunction((n) => Number(document.querySelector('[data-figure="swarm"]').dataset.points) === n, generations);
  assert.match(await page.textContent('[data-figure="swarm"] figcaption'), /per CMA-ES generation/);
  const axis = await page.evaluate(() => window.cdnc.figures.items.swarm.u.axes[0].label);
  assert.equal(axis, 'CMA-ES generation');
  await hoverAt('swarm', 2);
  await page.waitForFunction(() => Number(document.querySelector('[data-inspect]').dataset.index) === 1, null, { timeout: 3000 });
  assert.match((await panel()).at, /^CMA-ES generation 2$/);

  // Back to PSO: the swarm's words again, and the form sends no optimiser for it.
  await harness.setFields(page, { 'tuning.optimizer': 'pso' });
  const [request] = await Promise.all([
    page.waitForRequest((r) => r.url().endsWith('/api/runs') && r.method() === 'POST'),
    startRun({ ...SHORT, realtime_factor: 0 }),
  ]);
  assert.equal(JSON.parse(request.postData()).tuning.optimizer, undefined, 'a PSO run\'s request is as it was');
  await page.waitForFunction(() => window.cdnc.current?.status === 'done', null, { timeout: 60000 });
  await page.waitForFunction(() => document.querySelector('[data-figure="swarm"] [data-caption-title]').textContent.startsWith('Swarm'));
});

test('the console has no errors', async () => {
  assert.deepEqual(browser.errors, []);
});
