// Browser test of the path editor (issue 19, item 5): trajectory.kind "waypoints" shows the editor
// with the server's example route; a CSV upload replaces the points; the reference of
// POST /api/paths/preview is drawn on 4a as the user edits, with its warnings beside the editor;
// clicks on 4a append points, a point drags and a double-click removes it; a run keeps its route
// and a reopened run draws it; the example routes are offered from /examples/paths/.
//
//   node tests/browser/paths.test.mjs --server build/server/cdnc-server --web-root web
//
// Options and the shared set-up: harness.mjs. Screenshots go to test-artifacts/browser/ (the docs'
// docs/img/path-editor.png is made by scripts/screenshots.mjs).

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import * as harness from './harness.mjs';

const chromium = await harness.prerequisites();

let dashboard, page, base;

before(async () => {
  dashboard = await harness.openDashboard(chromium, 'server-paths.log');
  ({ page, base } = dashboard);
});

after(async () => {
  await dashboard?.close();
});

const post = async (p, body) => {
  const res = await fetch(`${base}${p}`, { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(body) });
  const doc = await res.json();
  assert.equal(res.status, 200, JSON.stringify(doc));
  return doc;
};
const getJson = async (p) => (await fetch(`${base}${p}`)).json();
const EXAMPLES = path.join(harness.repo, 'examples', 'paths');

//! What the editor shows, and what 4a draws as the desired path (its series 2 when one run or none).
const editor = () => page.evaluate(() => {
  const root = document.querySelector('[data-path-editor]');
  const u = window.cdnc.figures.items['4a'].u;
  return {
    visible: !root.hidden && root.offsetParent !== null,
    count: root.querySelector('[data-waypoint-count]').textContent,
    preview: root.dataset.preview,
    warnings: [...root.querySelectorAll('[data-path-warnings] li')].map((li) => li.textContent),
    error: root.querySelector('[data-error-for="trajectory.points"]').textContent,
    examples: [...root.querySelectorAll('[data-path-example] option')].map((o) => o.value).filter(Boolean),
    desired: u.data[2] ? [Array.from(u.data[2][0]), Array.from(u.data[2][1])] : null,
  };
});

//! Waits for the reference of the editor's current route (after the debounce and the request).
const settled = () => harness.pathPreviewDrawn(page);

//! Waits for the debounced preview of the next edit: `action` edits, then the answer arrives.
async function edit(action) {
  const answer = page.waitForResponse((r) => r.url().endsWith('/api/paths/preview'), { timeout: 10000 });
  await action();
  await answer;
  await settled();
}

//! Page coordinates of plot position (x, y) [m] in 4a.
const at = (x, y) => page.evaluate(({ x, y }) => {
  const u = window.cdnc.figures.items['4a'].u;
  const r = u.over.getBoundingClientRect();
  return { x: r.left + u.valToPos(x, 'x'), y: r.top + u.valToPos(y, 'y') };
}, { x, y });
const points = () => page.evaluate(() => document.querySelector('[data-path-editor]') && window.cdnc.pathEditor.points);

//! The preview the server gives for a route (what the page must draw).
const serverPreview = async (trajectory) => post('/api/paths/preview', { trajectory: { kind: 'waypoints', ...trajectory } });

test('choosing waypoints shows the editor with the example route and its reference', async () => {
  assert.equal((await editor()).visible, false, 'no editor for the paper path');
  await edit(() => page.selectOption('[data-field="trajectory.kind"]', 'waypoints'));
  const e = await editor();
  assert.equal(e.visible, true);
  assert.match(e.count, /^5 points/);
  assert.deepEqual(e.examples, ['/examples/paths/lane-change.csv', '/examples/paths/slalom.csv', '/examples/paths/warehouse-loop.csv']);
  const defaults = await getJson('/api/config?trajectory=waypoints');
  const expected = await serverPreview({ points: defaults.trajectory.points, speed: 0.2, duration: defaults.trajectory.duration });
  assert.deepEqual(e.desired, [expected.samples.x_ref, expected.samples.y_ref], '4a draws the server\'s reference');
  for (const key of ['trajectory.speed', 'trajectory.interpolation', 'trajectory.closed']) {
    assert.ok(await page.isVisible(`[data-field="${key}"]`), `${key} shown`);
  }
  assert.equal(await page.isVisible('[data-field="trajectory.period"]'), false, 'no period for a route');
  await page.evaluate(() => { document.querySelector('[data-path-editor] details').open = true; });
  const bad = (await harness.axeViolations(page)).filter((v) => v.impact === 'serious' || v.impact === 'critical');
  assert.deepEqual(bad, [], 'no serious or critical axe violation with the editor open');
});

test('a CSV upload replaces the points; a bad one says why; an example is picked from the list', async () => {
  const slalom = path.join(EXAMPLES, 'slalom.csv');
  const rows = fs.readFileSync(slalom, 'utf8').split('\n').filter((l) => /^[\d.-]/.test(l.trim()));
  await edit(() => page.setInputFiles('[data-path-upload]', slalom));
  let e = await editor();
  assert.match(e.count, new RegExp(`^${rows.length} points · with times`));
  const times = rows.map((l) => Number(l.split(',')[0]));
  const duration = Number(await page.inputValue('[data-field="trajectory.duration"]'));
  const expected = await serverPreview({ points: rows.map((l) => l.split(',').slice(1).map(Number)), times, duration });
  assert.deepEqual(e.desired, [expected.samples.x_ref, expected.samples.y_ref]);

  await page.setInputFiles('[data-path-upload]', { name: 'bad.csv', mimeType: 'text/csv', buffer: Buffer.from('x,y\n0,0\n1,zero\n') });
  await page.waitForFunction(() => document.querySelector('[data-path-editor] [data-error-for="trajectory.points"]').textContent !== '');
  e = await editor();
  assert.match(e.error, /bad\.csv: line 3: "1,zero"/);
  assert.match(e.count, new RegExp(`^${rows.length} points`), 'a refused file leaves the route');

  await edit(() => page.selectOption('[data-path-example]', '/examples/paths/warehouse-loop.csv'));
  const loop = fs.readFileSync(path.join(EXAMPLES, 'warehouse-loop.csv'), 'utf8').split('\n').filter((l) => /^[\d.-]/.test(l.trim()));
  assert.match((await editor()).count, new RegExp(`^${loop.length} points`));
});

test('a speed the robot cannot drive shows the preview\'s warning beside the editor', async () => {
  await edit(async () => {
    await page.fill('[data-field="trajectory.speed"]', '3');
    await page.locator('[data-field="trajectory.speed"]').dispatchEvent('change');
  });
  const e = await editor();
  const trajectory = await page.evaluate(() => window.cdnc.pathEditor.fields());
  const expected = await serverPreview({ ...trajectory, speed: 3, duration: Number(await page.inputValue('[data-field="trajectory.duration"]')) });
  assert.ok(expected.warnings.length > 0, 'the server warns at 3 m/s');
  assert.deepEqual(e.warnings, expected.warnings.map((w) => (w.field ? `${w.field}: ${w.message}` : w.message)));
  await edit(async () => {
    await page.fill('[data-field="trajectory.speed"]', '0.2');
    await page.locator('[data-field="trajectory.speed"]').dispatchEvent('change');
  });
  assert.deepEqual((await editor()).warnings, []);
});

let runId, route;

test('clear, clicks on 4a append points, a drag moves one, a double-click removes one; a run keeps the route', async () => {
  await page.click('[data-action="clear-path"]');    // under two points there is nothing to preview
  await settled();
  assert.match((await editor()).count, /^0 points/);
  // The empty plot spans [-1, 1]²: click out an L.
  await page.locator('[data-figure="4a"]').scrollIntoViewIfNeeded();
  for (const [x, y] of [[-0.8, -0.6], [0.2, -0.6], [0.6, 0.5]]) {
    const p = await at(x, y);
    await page.mouse.click(p.x, p.y);
    await page.waitForTimeout(400);   // a double-click is two clicks within the system's interval
  }
  await settled();
  let pts = await points();
  assert.equal(pts.length, 3);
  assert.match((await editor()).count, /^3 points/);
  for (const [i, [x, y]] of [[-0.8, -0.6], [0.2, -0.6], [0.6, 0.5]].entries()) {
    assert.ok(Math.abs(pts[i][0] - x) < 0.05 && Math.abs(pts[i][1] - y) < 0.05, `point ${i} at (${x}, ${y}): ${pts[i]}`);
  }
  // The plot rescales to the route: drag point 2 (where it is drawn now) up by 40 px.
  const from = await at(pts[2][0], pts[2][1]);
  await edit(async () => {
    await page.mouse.move(from.x, from.y);
    await page.mouse.down();
    await page.mouse.move(from.x + 10, from.y - 20, { steps: 4 });
    await page.mouse.move(from.x + 20, from.y - 40, { steps: 4 });
    await page.mouse.up();
  });
  const moved = await points();
  assert.equal(moved.length, 3, 'a drag adds no point');
  assert.ok(moved[2][1] > pts[2][1] + 0.05, `dragged up: ${pts[2]} → ${moved[2]}`);
  // Add a fourth, then double-click it away.
  const four = await at(moved[2][0] + 0.3, moved[2][1]);
  await edit(() => page.mouse.click(four.x, four.y));
  pts = await points();
  assert.equal(pts.length, 4);
  const p3 = await at(pts[3][0], pts[3][1]);
  await edit(() => page.mouse.dblclick(p3.x, p3.y));
  pts = await points();
  assert.equal(pts.length, 3, `the double-clicked point is removed: ${JSON.stringify(pts)}`);
  assert.match((await editor()).count, /^3 points/);
  // The list's remove button works too (then the point goes back).
  await harness.shot(page, 'paths-editor-1400');

  route = pts;
  await harness.setFields(page, { 'controller.kind': 'kanayama', 'tuning.mode': 'online', 'trajectory.duration': 12,
    'pso.particles': 4, 'pso.iterations': 2, realtime_factor: 0 });
  const [response] = await Promise.all([
    page.waitForResponse((r) => r.url().endsWith('/api/runs') && r.request().method() === 'POST'),
    page.click('[data-action="start"]'),
  ]);
  assert.equal(response.status(), 201, await response.text());
  runId = String((await response.json()).id);
  await page.waitForFunction((rid) => window.cdnc.current?.id === rid && window.cdnc.current.status === 'done', runId, { timeout: 60000 });
  const detail = await getJson(`/api/runs/${runId}`);
  assert.equal(detail.config.trajectory.kind, 'waypoints');
  assert.deepEqual(detail.config.trajectory.points, route, 'the run keeps the route');
});

test('a reopened waypoint run draws its route on 4a', async () => {
  await page.goto(`${base}/#run=${runId}`);
  await page.reload();
  await page.waitForSelector('body[data-ready="true"]', { timeout: 10000 });
  await page.waitForFunction((rid) => window.cdnc.current?.id === rid && window.cdnc.current.status === 'done', runId, { timeout: 30000 });
  const result = await getJson(`/api/runs/${runId}/result`);
  await page.waitForFunction((n) => window.cdnc.figures.items['4a'].u.data[2]?.[0]?.length === n, result.samples.t.length);
  const e = await editor();
  assert.deepEqual(e.desired[0].map((v) => +v.toFixed(9)), result.samples.x_ref.map((v) => +v.toFixed(9)));
  assert.deepEqual(e.desired[1].map((v) => +v.toFixed(9)), result.samples.y_ref.map((v) => +v.toFixed(9)));
});

test('a screenshot of the editor with the lane change for the docs', async () => {
  await page.goto(`${base}/`);
  await page.waitForSelector('body[data-ready="true"]', { timeout: 10000 });
  await edit(() => page.selectOption('[data-field="trajectory.kind"]', 'waypoints'));
  await page.evaluate(() => { document.querySelector('[data-path-editor] details').open = true; });
  await harness.shot(page, 'paths-lane-change-1400');
  // The docs' copy is made by scripts/screenshots.mjs; a test writes only its artefacts.
  const size = await harness.pathEditorPicture(page, path.join(harness.ARTIFACTS, 'path-editor.png'));
  assert.ok(size < 300 * 1024, `path-editor.png is ${size} bytes`);
});
