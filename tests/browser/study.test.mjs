// Browser test of the robustness study view (issue 11): "Robustness study…" reveals it prefilled
// with the form's configuration and the last finished run's weights (mass and inertia ±30 %,
// start ±0.3 m / ±0.5 rad, disturbance amplitude 0–0.05, 200 trials); "Start study" runs it on the
// server and the three figures fill live; the status ends in "done"; the counts agree with
// GET /api/studies/{id}/trials.
//
//   node tests/browser/study.test.mjs --server build/server/cdnc-server --web-root web

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import * as harness from './harness.mjs';

const chromium = await harness.prerequisites();
let server, browser, page, base;

before(async () => {
  server = await harness.startServer('server-study.log');
  base = server.base;
  browser = await harness.launchBrowser(chromium);
  ({ page } = browser);
});

after(async () => {
  await browser?.close();
  await server?.stop();
});

const getJson = async (p) => (await fetch(`${base}${p}`)).json();

//! Pixels of a figure's canvas whose colour is near `hex` (within `tol` per channel sum).
const pixelsNear = (fig, hex, tol = 90) => page.evaluate(({ fig, hex, tol }) => {
  const canvas = document.querySelector(`[data-figure="${fig}"] canvas`);
  const ctx = canvas.getContext('2d');
  const { data } = ctx.getImageData(0, 0, canvas.width, canvas.height);
  const want = [1, 3, 5].map((i) => parseInt(hex.slice(i, i + 2), 16));
  let n = 0;
  for (let i = 0; i < data.length; i += 4) {
    if (data[i + 3] > 0 && Math.abs(data[i] - want[0]) + Math.abs(data[i + 1] - want[1]) + Math.abs(data[i + 2] - want[2]) < tol) n++;
  }
  return n;
}, { fig, hex, tol });

test('the study view: prefilled, started, drawn live, done', async () => {
  // A finished Kanayama run whose tuned gains the study must take.
  const created = await (await fetch(`${base}/api/runs`, {
    method: 'POST', headers: { 'Content-Type': 'application/json' },
    body: JSON.stringify({ controller: { kind: 'kanayama' }, trajectory: { duration: 40 }, tuning: { mode: 'offline' },
      pso: { particles: 4, iterations: 2 } }),
  })).json();
  for (let i = 0; i < 200; i++) {
    if ((await getJson(`/api/runs/${created.id}`)).status === 'done') break;
    await new Promise((r) => setTimeout(r, 100));
  }
  const run = await getJson(`/api/runs/${created.id}`);
  assert.equal(run.status, 'done');
  assert.equal(run.weights.length, 5);

  await page.goto(`${base}/`);
  await page.waitForSelector('body[data-ready="true"]', { timeout: 10000 });
  assert.equal(await page.isVisible('[data-study]'), false, 'the study view starts hidden');
  await harness.setFields(page, { 'controller.kind': 'kanayama' });
  await harness.setFields(page, { 'trajectory.duration': 40, 'robot.mass': 12 });
  // No run on screen: a study of the form's settings (issue 32: not the newest run on the server).
  await page.click('[data-action="open-study"]');
  await page.waitForSelector('[data-study]:not([hidden])');
  await page.waitForFunction(() => document.querySelector('[data-study]').dataset.ready === 'true');
  const formDoc = JSON.parse(await page.inputValue('[data-study-doc]'));
  assert.equal(formDoc.run, undefined);
  assert.equal(formDoc.base.controller.kind, 'kanayama');
  assert.equal(formDoc.base.trajectory.duration, 40, 'the form\'s configuration');
  assert.equal(formDoc.base.weights, undefined, 'no weights of another run');
  const formVariations = Object.fromEntries(formDoc.variations.map((v) => [v.field, v.uniform]));
  assert.deepEqual(formVariations['robot.mass'], [8.4, 15.6]);          // 12 ± 30 %
  // The form tunes online (its default mode): so does every trial, as Start would run it.
  assert.equal(formDoc.tune, true);
  assert.equal(await page.textContent('[data-study-mode]'),
    'The form\'s settings (kanayama, no done run on screen). Every trial re-tunes the kanayama online, as the form says ("tune": true): 200 trials.');

  // The run on screen: studied by its id, its configuration and weights.
  await page.evaluate((id) => { location.hash = `#run=${id}`; }, String(created.id));
  await page.waitForFunction((id) => window.cdnc.current?.id === id && window.cdnc.current.status === 'done', String(created.id));
  await page.click('[data-action="open-study"]');
  await page.waitForFunction((id) => document.querySelector('[data-study-mode]').dataset.source === id, String(created.id));
  const doc = JSON.parse(await page.inputValue('[data-study-doc]'));
  assert.equal(doc.trials, 200);
  assert.equal(doc.run, String(created.id), 'the run on screen, by its id');
  assert.equal(doc.base, undefined, 'the server takes the run\'s configuration and weights');
  // An offline-tuned run has one set of weights: every trial runs them, and the panel says so.
  assert.equal(doc.tune, undefined);
  assert.equal(await page.textContent('[data-study-mode]'),
    `Run ${created.id} on screen (kanayama), by its id: its configuration and weights. Every trial runs its fixed weights (tuned offline): 200 trials.`);
  const byField = Object.fromEntries(doc.variations.map((v) => [v.field, v.uniform]));
  assert.deepEqual(byField['robot.mass'], [7, 13]);              // the run's 10 ± 30 %
  assert.deepEqual(byField['robot.inertia'], [0.238, 0.442]);    // 0.34 ± 30 %
  assert.deepEqual(byField['initial_pose.x'], [-0.1, 0.5]);      // 0.2 ± 0.3
  assert.deepEqual(byField['initial_pose.y'], [-0.3, 0.3]);
  assert.deepEqual(byField['initial_pose.theta'], [-0.5, 0.5]);
  assert.deepEqual(byField['disturbance.amplitude'], [0, 0.05]);
  // A limit at the median RMS of the same trials (a first study over the API: the draws depend
  // only on the seed), so that about half fail and are drawn red.
  const probe = await (await fetch(`${base}/api/studies`, { method: 'POST', headers: { 'Content-Type': 'application/json' },
    body: JSON.stringify(doc) })).json();
  let probed;
  for (let i = 0; i < 600; i++) {
    probed = await getJson(`/api/studies/${probe.id}`);
    if (probed.status === 'done') break;
    await new Promise((r) => setTimeout(r, 100));
  }
  assert.equal(probed.status, 'done');
  doc.failure = { rms_position: probed.summary.metrics.rms_position.p50 };
  await page.fill('[data-study-doc]', JSON.stringify(doc, null, 1));

  await page.click('[data-action="start-study"]');
  // Live: some trials drawn before the end.
  await page.waitForFunction(() => Number(document.querySelector('[data-study]').dataset.trials) > 0, null, { timeout: 30000 });
  await page.waitForFunction(() => document.querySelector('[data-study-status]').textContent.includes('done'), null, { timeout: 90000 });
  await harness.shot(page, 'study-done', true);
  const status = await page.textContent('[data-study-status]');
  const id = status.match(/study (\d+)/)[1];
  assert.notEqual(id, probe.id);
  const lines = (await (await fetch(`${base}/api/studies/${id}/trials`)).text()).trim().split('\n').map((l) => JSON.parse(l));
  assert.equal(lines.length, 200);
  const failed = lines.filter((l) => l.failed).length;
  assert.match(status, new RegExp(`200/200 trials \\(100 %\\) · ${failed} failed`));
  assert.ok(failed > 50 && failed < 150, `about half the trials fail the median limit (${failed})`);

  const points = (fig) => page.$eval(`[data-figure="${fig}"]`, (e) => Number(e.dataset.points));
  assert.equal(await points('study-hist'), 200);
  assert.equal(await points('study-scatter'), 200);
  assert.equal(await points('study-paths'), 100);
  assert.ok(await pixelsNear('study-hist', '#1f6fb4') > 100, 'histogram bars');
  // Red: the failure limit line (a few hundred pixels) and, stacked under the blue, the failed
  // part of each bar (issue 24: bars were all blue when every trial failed).
  // The "failure limit" label stays clear of its own line: its box beside the line, its text in the box.
  const label = await page.evaluate(() => {
    const panel = document.querySelector('[data-figure="study-hist"]');
    const canvas = panel.querySelector('canvas');
    const x = Number(panel.dataset.limitX);
    const [x0, x1, top] = panel.dataset.limitLabel.split(',').map(Number);
    const band = Math.round(16 * devicePixelRatio);   // the label's row, under the plot's top
    const { data, width } = canvas.getContext('2d').getImageData(0, Math.round(top), canvas.width, band);
    // Red pixels (the text) inside the label's white box: a label drawn off its box (as uPlot's
    // right alignment drew it, over its line) leaves the box empty.
    let inside = 0;
    for (let y = 0; y < band; y++) {
      for (let c = Math.ceil(x0); c <= Math.floor(x1); c++) {
        const p = (y * width + c) * 4;
        if (data[p + 3] > 200 && data[p] > 150 && data[p + 1] < 110 && data[p + 2] < 110) inside++;
      }
    }
    return { x, x0, x1, inside };
  });
  assert.ok(label.x1 < label.x || label.x0 > label.x, `the label's box is beside the line: ${JSON.stringify(label)}`);
  assert.ok(label.inside > 30, `the label's text is inside its box, clear of the line: ${JSON.stringify(label)}`);
  const red = await pixelsNear('study-hist', '#c0392b');
  console.log(`# histogram: ${red} red pixels`);
  assert.ok(red > 1500, `failed trials in red in the histogram (${red} red pixels)`);
  assert.ok(await pixelsNear('study-scatter', '#c0392b') > 20, 'failed trials in red');
  assert.ok(await pixelsNear('study-scatter', '#1f6fb4') > 20, 'passed trials in blue');
  assert.ok(await pixelsNear('study-paths', '#e8710a') > 50, 'the reference path');
  // Faint: the canvas is transparent, so a path's pixels keep its colour at a low alpha.
  const faint = await page.evaluate(() => {
    const canvas = document.querySelector('[data-figure="study-paths"] canvas');
    const { data } = canvas.getContext('2d').getImageData(0, 0, canvas.width, canvas.height);
    let n = 0;
    for (let i = 0; i < data.length; i += 4) {
      if (data[i + 3] > 10 && data[i + 3] < 200) n++;
    }
    return n;
  });
  assert.ok(faint > 500, `faint (semi-transparent) trial paths: ${faint} pixels`);

  // The summary line and the field selector follow the study.
  const fields = await page.$$eval('[data-study-field] option', (os) => os.map((o) => o.value));
  assert.deepEqual(fields, doc.variations.map((v) => v.field));
  await page.selectOption('[data-study-field]', 'robot.inertia');
  await page.selectOption('[data-study-metric]', 'mse');
  const summary = (await getJson(`/api/studies/${id}`)).summary;
  const rho = summary.sensitivity['robot.inertia'].mse.toFixed(2);
  // The line is redrawn on the next animation frame after the selection.
  await page.waitForFunction((want) => document.querySelector('[data-study-summary]').textContent.includes(want),
    `Spearman ρ with robot.inertia: ${rho}`, { timeout: 5000 });
  assert.match(await page.textContent('[data-study-summary]'), new RegExp(`^mse: mean ${summary.metrics.mse.mean.toPrecision(3)}`));
  await harness.shot(page, 'study-mse-inertia', true);
  assert.deepEqual(browser.errors, []);
});
