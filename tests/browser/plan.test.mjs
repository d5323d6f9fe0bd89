// Browser test of the plan overlay (issue 20, item 5): hovering over or pinning a time in a
// time-axis figure draws that sample's predicted path on figure 4a, dashed from the robot's pose —
// kind mpc's plan, an online-tuned run's prediction — and sets 4a's data-prediction-at to the
// sample's time; the same after the run is reopened from its address.
//
//   node tests/browser/plan.test.mjs --server build/server/cdnc-server --web-root web
//
// Options and the shared set-up: harness.mjs. Screenshots go to test-artifacts/browser/.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import * as harness from './harness.mjs';

const chromium = await harness.prerequisites();
const PREDICTION_COLOR = '#e0218a';   // figures.js PREDICTION_COLOR

let dashboard, page, base;

before(async () => {
  dashboard = await harness.openDashboard(chromium, 'server-plan.log');
  ({ page, base } = dashboard);
});

after(async () => {
  await dashboard?.close();
});

const shot = (name) => harness.shot(page, name);
const getJson = async (p) => (await fetch(`${base}${p}`)).json();

// 20 s at Ts = 0.4 s: 50 samples. MPC is tuned offline (a tiny swarm keeps it fast).
const SAMPLES = 50;
const MPC = {
  'controller.kind': 'mpc', 'trajectory.kind': 'paper', 'trajectory.duration': 20, 'tuning.mode': 'offline',
  'pso.particles': 3, 'pso.iterations': 2, 'pso.seed': 3, realtime_factor: 0,
};
const ONLINE = {
  'controller.kind': 'cdnc', 'trajectory.kind': 'paper', 'trajectory.duration': 20, 'tuning.mode': 'online',
  'tuning.horizon': 5, 'pso.particles': 5, 'pso.iterations': 3, 'pso.seed': 7, realtime_factor: 0,
};

async function startRun(fields) {
  await harness.setFields(page, fields);
  const [response] = await Promise.all([
    page.waitForResponse((r) => r.url().endsWith('/api/runs') && r.request().method() === 'POST'),
    page.click('[data-action="start"]'),
  ]);
  assert.equal(response.status(), 201, await response.text());
  return String((await response.json()).id);
}

const waitDone = (id) => page.waitForFunction((rid) => window.cdnc.current?.id === rid && window.cdnc.current.status === 'done'
  && window.cdnc.current.plans.t.length > 0, id, { timeout: 120000 });

//! Moves the mouse to time t in a figure's plot area; `click` pins it.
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

const predictionAt = () => page.evaluate(() => document.querySelector('[data-figure="4a"]').dataset.predictionAt ?? null);

//! The colour the current run's prediction is drawn in: magenta alone, the run's own colour
//! among several (issue 32: every shown run's plan, each in its colour).
const predictionColor = () => page.evaluate((magenta) => {
  const shown = window.cdnc.shown;
  return shown.length > 1 ? ['#1f6fb4', '#d55e00', '#1b9e57', '#8e44ad'][shown[0].colorSlot] : magenta;
}, PREDICTION_COLOR);

//! Pixels of 4a's plot area within `tol` of the prediction's colour.
const predictionPixels = async (tol = 60) => page.evaluate(({ hex, tol }) => {
  const u = window.cdnc.figures.items['4a'].u;
  const { left, top, width, height } = u.bbox;
  const img = u.ctx.getImageData(left, top, width, height).data;
  const [r, g, b] = [1, 3, 5].map((i) => parseInt(hex.slice(i, i + 2), 16));
  let n = 0;
  for (let p = 0; p < img.length; p += 4) {
    if (img[p + 3] >= 200 && Math.abs(img[p] - r) + Math.abs(img[p + 1] - g) + Math.abs(img[p + 2] - b) <= tol) n++;
  }
  return n;
}, { hex: await predictionColor(), tol });

//! The path the page holds for the sample at t.
const shownPath = (t) => page.evaluate((at) => window.cdnc.current.planAt(at)?.path ?? null, t);

//! Hovers sample k of the run in figure `fig` and checks the attribute, the pixels and the path.
async function checkHover(fig, t, k, expectedPath) {
  await hoverAt(fig, t[k]);
  await page.waitForFunction((want) => document.querySelector('[data-figure="4a"]').dataset.predictionAt === want,
    String(t[k]), { timeout: 5000 });
  assert.equal(await predictionAt(), String(t[k]));
  const pixels = await predictionPixels();
  assert.ok(pixels > 40, `the dashed predicted path is drawn on 4a (${pixels} px)`);
  assert.deepEqual(await shownPath(t[k]), expectedPath, `sample ${k}'s path is the result's`);
}

let mpcId;

test('an mpc run: hovering a time draws that sample\'s plan on 4a; a pin holds it', async () => {
  mpcId = await startRun(MPC);
  await waitDone(mpcId);
  const result = await getJson(`/api/runs/${mpcId}/result`);
  const t = result.samples.t;
  assert.equal(t.length, SAMPLES);
  assert.equal(result.plans.length, SAMPLES, 'one plan a sample');
  await page.waitForFunction((n) => window.cdnc.current.plans.t.length === n, SAMPLES);
  assert.equal(await predictionAt(), null, 'nothing shown before a time is picked');
  assert.equal(await predictionPixels(), 0, 'no prediction pixels before a time is picked');

  for (const [fig, k] of [['4b', 10], ['5', 30], ['7', 45]]) await checkHover(fig, t, k, result.plans[k].path);
  await shot('plan-mpc-hover');
  await page.locator('[data-figure="4a"]').screenshot({ path: `${harness.ARTIFACTS}/plan-mpc-fig4a.png` });

  // A click pins sample 20: hovering elsewhere leaves it.
  await hoverAt('6a', t[20], true);
  await page.waitForFunction((want) => document.querySelector('[data-figure="4a"]').dataset.predictionAt === want, String(t[20]));
  await hoverAt('6b', t[40]);
  await page.waitForTimeout(200);
  assert.equal(await predictionAt(), String(t[20]), 'the pinned time stays shown');
  await page.click('[data-inspect] [data-action="unpin"]');
  await checkHover('6b', t, 40, result.plans[40].path);
});

test('a reopened mpc run shows its plans too', async () => {
  await page.goto(`${base}/#run=${mpcId}`);
  await page.reload();
  await page.waitForSelector('body[data-ready="true"]', { timeout: 10000 });
  await waitDone(mpcId);
  const result = await getJson(`/api/runs/${mpcId}/result`);
  await page.waitForFunction((n) => window.cdnc.current.plans.t.length === n, SAMPLES);
  await checkHover('4b', result.samples.t, 25, result.plans[25].path);
});

test('an online cdnc run: hovering a time draws that sample\'s prediction on 4a', async () => {
  const id = await startRun(ONLINE);
  await waitDone(id);
  const result = await getJson(`/api/runs/${id}/result`);
  const t = result.samples.t;
  assert.equal(result.predictions.length, SAMPLES, 'one prediction a sample');
  await page.waitForFunction((n) => window.cdnc.current.plans.t.length === n, SAMPLES);
  for (const [fig, k] of [['4b', 5], ['6a', 35]]) await checkHover(fig, t, k, result.predictions[k]);
  await page.locator('[data-figure="4a"]').screenshot({ path: `${harness.ARTIFACTS}/plan-online-fig4a.png` });
});
