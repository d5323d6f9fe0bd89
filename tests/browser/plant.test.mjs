// Browser test of the form's Plant section (docs/plant.md): its fields reach the run's
// configuration (an empty real-robot value as null, the nominal one), a field off the plant's
// grid is refused beside itself in one round, a noisy sensor's measured pose is drawn on fig. 4a
// as faint dots, and "Model vs MuJoCo" starts the same settings on both engines side by side.
//
//   node tests/browser/plant.test.mjs --server build/server/cdnc-server --web-root web
//
// Options and the shared set-up: harness.mjs. Screenshots go to test-artifacts/browser/.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import * as harness from './harness.mjs';

const chromium = await harness.prerequisites();
let dashboard, page, base;

before(async () => {
  dashboard = await harness.openDashboard(chromium, 'server-plant.log');
  ({ page, base } = dashboard);
});

after(async () => {
  await dashboard?.close();
});

const getJson = async (p) => (await fetch(`${base}${p}`)).json();
// 12 s at Ts = 0.4 s: 30 samples of Kanayama on line, quick.
const SHORT = {
  'controller.kind': 'kanayama', 'trajectory.kind': 'paper', 'trajectory.duration': 12, 'tuning.mode': 'online',
  'tuning.horizon': 5, 'pso.particles': 4, 'pso.iterations': 2, realtime_factor: 0,
};

async function doneRun() {
  await page.waitForFunction(() => window.cdnc.current?.status === 'done', null, { timeout: 60000 });
  return page.evaluate(() => window.cdnc.current.id);
}

test('the Plant section reaches the run, and the sensor\'s noisy pose is drawn on fig. 4a', async () => {
  await harness.setFields(page, SHORT);
  await page.waitForFunction(() => document.querySelector('[data-field="tuning.horizon"]') !== null);
  for (const key of ['plant.engine', 'plant.sensing.position_noise', 'plant.sensing.heading_noise', 'plant.sensing.latency',
    'plant.actuator.latency', 'plant.actuator.time_constant', 'plant.robot.mass', 'plant.robot.wheel_radius']) {
    assert.ok(await page.isVisible(`[data-field="${key}"]`), `${key} is shown`);
  }
  assert.equal(await page.isVisible('[data-field="plant.mujoco.friction"]'), false, 'friction belongs to MuJoCo');
  await harness.setFields(page, { 'plant.sensing.position_noise': 0.02, 'plant.sensing.latency': 0.08,
    'plant.actuator.time_constant': 0.05, 'plant.robot.mass': 12 });
  await page.fill('[data-field="plant.robot.wheel_radius"]', '');
  await page.click('[data-action="start"]');
  const id = await doneRun();
  const plant = (await getJson(`/api/runs/${id}`)).config.plant;
  assert.equal(plant.sensing.position_noise, 0.02);
  assert.equal(plant.sensing.latency, 0.08);
  assert.equal(plant.actuator.time_constant, 0.05);
  assert.equal(plant.robot.mass, 12);
  assert.equal(plant.robot.wheel_radius, null, 'an empty real wheel radius is the nominal one');
  // Fig. 4a: the real path, the reference and the measured dots, in that order.
  const series = await page.evaluate(() => {
    const u = window.cdnc.figures.items['4a'].u;
    return u.series.slice(1).map((s) => ({ label: s.label, width: s.width, points: Boolean(s.points?.show) }));
  });
  const measured = series.find((s) => s.label.startsWith('measured'));
  assert.ok(measured, `a measured series on 4a: ${JSON.stringify(series)}`);
  assert.equal(measured.width, 0, 'dots, no line');
  assert.equal(measured.points, true);
  const counts = await page.evaluate(() => {
    const run = window.cdnc.current;
    return { x: run.cols.x_meas.filter((v) => v !== null).length, n: run.sampleCount };
  });
  assert.equal(counts.x, counts.n, 'every sample has its measurement');
  await harness.shot(page, 'plant-measured');
});

test('a latency off the plant\'s grid is refused beside its field, before anything runs', async () => {
  const before = (await getJson('/api/runs')).runs?.length ?? 0;
  await harness.setFields(page, { 'plant.sensing.latency': 0.05, 'plant.robot.mass': -1 });
  await page.click('[data-action="start"]');
  await page.waitForFunction(() => document.querySelector('[data-error-for="plant.sensing.latency"]').textContent.length > 0);
  const text = await page.textContent('[data-error-for="plant.sensing.latency"]');
  assert.match(text, /multiple of the plant's step/);
  assert.match(await page.textContent('[data-error-for="plant.robot.mass"]'), /greater than 0/, 'both in one round');
  assert.equal((await getJson('/api/runs')).runs?.length ?? 0, before, 'nothing was started');
  await harness.setFields(page, { 'plant.sensing.latency': 0, 'plant.robot.mass': '', 'plant.sensing.position_noise': 0,
    'plant.actuator.time_constant': 0 });
});

test('Model vs MuJoCo runs the same settings on both engines, side by side', async () => {
  await page.click('[data-action="compare-engines"]');
  await page.waitForFunction(() => window.cdnc.shown.length === 2, null, { timeout: 10000 });
  await page.waitForFunction(() => window.cdnc.shown.every((r) => r.status === 'done'), null, { timeout: 90000 });
  const ids = await page.evaluate(() => window.cdnc.shown.map((r) => r.id));
  const engines = await Promise.all(ids.map(async (id) => (await getJson(`/api/runs/${id}`)).config.plant.engine));
  assert.deepEqual(engines, ['model', 'mujoco']);
  const mujoco = await getJson(`/api/runs/${ids[1]}/result`);
  assert.ok(mujoco.warnings.some((w) => w.field === 'disturbance.amplitude'), 'MuJoCo says it applies no disturbance');
  const rows = await page.evaluate(() => document.querySelectorAll('[data-scorecard] tbody tr, .scorecard tbody tr').length);
  assert.ok(rows >= 2, `the scorecard has a row a run (${rows})`);
  await harness.shot(page, 'plant-engines');
});
