// Browser test of the dashboard's first hour (issue 24) and of the first study (issue 17, item 2):
// state from the server after a reload, colours that stay, every error at once, failures
// explained, a steady page, a phone layout, and axe-core's accessibility rules in the idle,
// running, compare and study states.
//
//   node tests/browser/firsthour.test.mjs --server build/server/cdnc-server --web-root web

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import * as harness from './harness.mjs';

const chromium = await harness.prerequisites();
let dash, page, base;
let provoked400 = 0;

before(async () => { dash = await harness.openDashboard(chromium, 'server-firsthour.log'); ({ page, base } = dash); });
after(async () => { await dash?.close(); });

const getJson = async (p) => (await fetch(`${base}${p}`)).json();
const postJson = async (p, body) => (await fetch(`${base}${p}`, {
  method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(body) })).json();
async function waitDone(id, ms = 60000) {
  const end = Date.now() + ms;
  for (;;) {
    const run = await getJson(`/api/runs/${id}`);
    if (['done', 'failed', 'cancelled', 'interrupted'].includes(run.status)) return run;
    assert.ok(Date.now() < end, `run ${id} finished in time`);
    await new Promise((r) => setTimeout(r, 100));
  }
}
//! Loads the dashboard afresh at `hash` (a hash change alone would not reload it).
async function openAt(hash = '') {
  await page.goto('about:blank');
  await page.goto(`${base}/${hash}`);
  await page.waitForSelector('body[data-ready="true"]', { timeout: 10000 });
}
const errorsShown = () => page.$$eval('[data-error-for]', (slots) => slots
  .filter((s) => s.textContent).map((s) => [s.dataset.errorFor, s.textContent]));

//! axe-core on the page as it is: no serious or critical violation (the others are printed).
async function axe(state) {
  const result = await harness.axeViolations(page);
  const bad = result.filter((v) => v.impact === 'serious' || v.impact === 'critical');
  console.log(`# axe ${state}: ${result.length} violation(s)${result.length ? ` ${JSON.stringify(result)}` : ''}`);
  assert.deepEqual(bad, [], `no serious or critical axe violation (${state})`);
}

test('idle: accessible, and the scorecard has its place before any run', async () => {
  await axe('idle');
  const before = await page.evaluate(() => document.querySelector('[data-figure="4a"]').getBoundingClientRect().top);
  assert.ok(await page.isVisible('[data-scorecard]'), 'the scorecard is laid out before the first run');
  // A short run at full speed: the figure under the scorecard must not move when it starts or ends.
  await harness.setFields(page, { 'trajectory.duration': 8, realtime_factor: 0 });
  await page.click('[data-action="start"]');
  await page.waitForFunction(() => window.cdnc.current?.status === 'done' && window.cdnc.current.metrics, null, { timeout: 30000 });
  await harness.shot(page, 'firsthour-after-short-run');
  const afterTop = await page.evaluate(() => document.querySelector('[data-figure="4a"]').getBoundingClientRect().top);
  assert.ok(Math.abs(afterTop - before) <= 2, `figure 4a stays put (${before} → ${afterTop} px)`);
});

test('every error at once: the form\'s own with the server\'s ranges, then all of the server\'s; numbers as people type them', async () => {
  await page.click('[data-action="reset"]');
  await page.waitForTimeout(200);
  // The form refuses what is not a number, every field at once, and says why; nothing is sent.
  let posts = 0;
  const count = (r) => { if (r.url().endsWith('/api/runs') && r.method() === 'POST') posts++; };
  page.on('request', count);
  await harness.setFields(page, { 'robot.mass': '-5', 'pso.particles': '0', 'robot.inertia': 'abc', 'disturbance.amplitude': '1e' });
  await page.click('[data-action="start"]');
  await page.waitForTimeout(300);
  let shown = Object.fromEntries(await errorsShown());
  assert.match(shown['robot.inertia'] ?? '', /not a number/);
  assert.match(shown['disturbance.amplitude'] ?? '', /exponent has no digits/);
  assert.equal(posts, 0, 'nothing sent while a field is not a number');
  // In the same round (issue 32), the server's ranges of the rest: its dry run (POST
  // /api/paths/preview) names the negative mass and Particles = 0 beside the two above.
  provoked400++;
  await page.waitForFunction(() => document.querySelector('[data-error-for="robot.mass"]').textContent.length > 0);
  shown = Object.fromEntries(await errorsShown());
  assert.match(shown['robot.mass'] ?? '', /greater than 0/);
  assert.match(shown['pso.particles'] ?? '', /between 1 and 1000/);
  assert.match(shown['robot.inertia'] ?? '', /not a number/, 'the form\'s own errors stay');
  // Fixed as written: the server refuses both range errors in one answer, and both show.
  await harness.setFields(page, { 'robot.inertia': '3.4e-1', 'disturbance.amplitude': '-0.5e-2' });
  const [response] = await Promise.all([
    page.waitForResponse((r) => r.url().endsWith('/api/runs') && r.request().method() === 'POST'),
    page.click('[data-action="start"]'),
  ]);
  provoked400++;
  assert.equal(response.status(), 400);
  const body = await response.json();
  assert.deepEqual(body.errors.map((e) => e.field).sort(), ['pso.particles', 'robot.mass']);
  await page.waitForFunction(() => document.querySelector('[data-error-for="robot.mass"]').textContent.length > 0);
  shown = Object.fromEntries(await errorsShown());
  assert.equal(shown['robot.mass'], body.errors.find((e) => e.field === 'robot.mass').message);
  assert.equal(shown['pso.particles'], body.errors.find((e) => e.field === 'pso.particles').message);
  assert.equal(await page.getAttribute('[data-field="robot.mass"]', 'aria-invalid'), 'true');
  assert.equal(await page.getAttribute('[data-field="pso.particles"]', 'aria-invalid'), 'true');
  // An inverted box bound is named as its row (v11), not only as pso.upper[0].
  await harness.setFields(page, { 'robot.mass': '10', 'pso.particles': '20' });
  await page.click('details.more > summary');
  await page.fill('[data-field="pso.lower[0]"]', '5');
  const [boxResponse] = await Promise.all([
    page.waitForResponse((r) => r.url().endsWith('/api/runs') && r.request().method() === 'POST'),
    page.click('[data-action="start"]'),
  ]);
  provoked400++;
  assert.equal(boxResponse.status(), 400);
  await page.waitForFunction(() => document.querySelector('[data-error-for="pso.box"]').textContent.length > 0);
  assert.match(await page.textContent('[data-error-for="pso.box"]'), /^v11's upper bound/);
  await harness.shot(page, 'firsthour-errors', true);
  page.off('request', count);
  await page.click('[data-action="reset"]');
});

test('reload mid-run: Start, Stop and Compare come from the server, and Stop reaches the run', async () => {
  await page.click('[data-action="reset"]');
  await page.waitForTimeout(200);
  await harness.setFields(page, { 'trajectory.duration': 60, realtime_factor: 4 });   // 15 s of playback
  await page.click('[data-action="start"]');
  await page.waitForFunction(() => window.cdnc.current?.status === 'running' && window.cdnc.current.length > 3, null, { timeout: 20000 });
  const id = await page.evaluate(() => window.cdnc.current.id);
  await axe('running');
  // The swatch's own style: the key is rebuilt as the run's percentage moves.
  const keyColours = () => page.$$eval('[data-shown] li', (lis) => Object.fromEntries(lis.map((li) => [li.dataset.runId, li.querySelector('.swatch').style.backgroundColor])));
  await page.waitForFunction(() => document.querySelectorAll('[data-shown] li').length === 2);
  const coloursBefore = await keyColours();
  await page.reload();
  await page.waitForSelector('body[data-ready="true"]', { timeout: 10000 });
  await page.waitForFunction((i) => window.cdnc.current?.id === i, id);
  await page.waitForFunction(() => document.querySelectorAll('[data-shown] li').length === 2);
  assert.deepEqual(await keyColours(), coloursBefore, 'the reload keeps each run\'s colour (the address carries them)');
  assert.equal((await getJson(`/api/runs/${id}`)).status, 'running', 'still running on the server');
  assert.ok(await page.isDisabled('[data-action="start"]'), 'Start is disabled: a run of this page is running');
  assert.ok(await page.isDisabled('[data-action="compare"]'), 'Compare is disabled too');
  assert.ok(await page.isEnabled('[data-action="stop"]'), 'Stop is enabled');
  await harness.shot(page, 'firsthour-reloaded-mid-run');
  await page.click('[data-action="stop"]');
  const stopped = await waitDone(id, 10000);
  assert.equal(stopped.status, 'cancelled', 'Stop cancelled the run started before the reload');
  await page.waitForFunction(() => !document.querySelector('[data-action="start"]').disabled, null, { timeout: 10000 });
  assert.equal((await getJson('/api/runs')).runs.filter((r) => r.status === 'running').length, 0, 'nothing left running');
});

test('a run keeps its colour when an overlay is removed: key, scorecard and figures', async () => {
  const ids = [];
  for (let i = 0; i < 4; i++) ids.push(String((await postJson('/api/runs', { trajectory: { duration: 4 }, pso: { seed: i + 1 }, realtime_factor: 0 })).id));
  for (const id of ids) await waitDone(id);
  await openAt(`#runs=${ids.join(',')}`);
  await page.waitForFunction(() => window.cdnc.shown.length === 4 && window.cdnc.shown.every((r) => r.status === 'done'));
  await page.waitForFunction(() => document.querySelectorAll('[data-scorecard] thead th[data-run-id]').length === 4);
  await axe('compare');
  const colours = () => page.evaluate(() => {
    const css = (el) => getComputedStyle(el).backgroundColor;
    const key = Object.fromEntries([...document.querySelectorAll('[data-shown] li')].map((li) => [li.dataset.runId, css(li.querySelector('.swatch'))]));
    const card = Object.fromEntries([...document.querySelectorAll('[data-scorecard] thead th[data-run-id]')].map((th) => [th.dataset.runId, css(th.querySelector('.swatch'))]));
    const u = document.querySelector('[data-figure="4b"]');
    const legend = Object.fromEntries([...u.querySelectorAll('.u-legend .u-series')].map((tr) => [tr.textContent, getComputedStyle(tr.querySelector('.u-marker')).borderColor])
      .filter(([label]) => /run \d+/.test(label)).map(([label, c]) => [label.match(/run (\d+)/)[1], c]));
    return { key, card, legend };
  });
  const before = await colours();
  await page.click(`[data-shown] li[data-run-id="${ids[0]}"] [data-action="remove-shown"]`);
  await page.waitForFunction(() => window.cdnc.shown.length === 3);
  await page.waitForFunction(() => document.querySelectorAll('[data-scorecard] thead th[data-run-id]').length === 3);
  const afterRemoval = await colours();
  for (const id of ids.slice(1)) {
    assert.equal(afterRemoval.key[id], before.key[id], `run ${id}: key colour kept`);
    assert.equal(afterRemoval.card[id], before.card[id], `run ${id}: scorecard colour kept`);
    assert.equal(afterRemoval.legend[id], before.legend[id], `run ${id}: figure colour kept`);
  }
  assert.equal(new Set(Object.values(afterRemoval.key)).size, 3, 'three different colours');
  // The PNG of the weights figure draws the current run only, and says so in its name.
  const [download] = await Promise.all([page.waitForEvent('download'), page.click('[data-figure="weights"] [data-action="png"]')]);
  assert.equal(download.suggestedFilename(), `cdnc-run-${ids[1]}-figweights.png`);
  assert.equal(await page.getAttribute('[data-download="csv"]', 'download'), `cdnc-run-${ids[1]}.csv`);
  assert.equal(await page.getAttribute('[data-download="json"]', 'download'), `cdnc-run-${ids[1]}.json`);
});

test('a CDNC tuned offline that leaves the path is explained in the run panel and the scorecard', async () => {
  const created = await postJson('/api/runs', { tuning: { mode: 'offline' }, realtime_factor: 0 });
  const run = await waitDone(created.id);
  await openAt(`#run=${created.id}`);
  await page.waitForFunction(() => window.cdnc.current?.status === 'done' && window.cdnc.current.metrics);
  const rms = run.metrics?.rms_position;
  console.log(`# default CDNC offline: outcome ${run.outcome}, MSE ${run.mse}, RMS ${rms} m`);
  if (run.outcome === 'diverged' || rms > 1) {
    await page.waitForSelector('[data-run-failure]:not([hidden])');
    const text = await page.textContent('[data-run-failure]');
    assert.match(text, /tunes the CDNC online/);
    assert.equal(await page.getAttribute('[data-run-failure] a', 'href'), '/docs/tuning.md');
    assert.match(await page.textContent('[data-scorecard-failures]'), /tunes the CDNC online/);
  } else {
    assert.ok(await page.isHidden('[data-run-failure]'), 'a run that tracks carries no failure line');
  }
  // Tuning and playback have their own bars and words offline.
  assert.match(await page.textContent('[data-progress-label]'), /^tuning 100 %/);
  assert.match(await page.textContent('[data-playback-label]'), /^playback 100 %/);
});

test('the first study: prefilled from the default online run, it re-tunes in every trial, and most trials pass', async () => {
  await openAt();
  await harness.setFields(page, { realtime_factor: 0 });
  await page.click('[data-action="start"]');
  await page.waitForFunction(() => window.cdnc.current?.status === 'done', null, { timeout: 60000 });
  // Clicked at once: the button is disabled until the document is ready, and then it starts.
  await page.click('[data-action="open-study"]');
  await page.waitForSelector('[data-study]:not([hidden])');
  await page.waitForFunction(() => document.querySelector('[data-study]').dataset.ready === 'true');
  const doc = JSON.parse(await page.inputValue('[data-study-doc]'));
  assert.equal(doc.tune, true, 'an online run is re-tuned in every trial');
  assert.equal(doc.run, await page.evaluate(() => window.cdnc.current.id), 'a study of the run on screen, by its id');
  assert.equal(doc.base?.weights, undefined, 'no one sample\'s weights');
  assert.match(await page.textContent('[data-study-mode]'), /re-tunes the cdnc online/);
  const t0 = Date.now();
  await page.click('[data-action="start-study"]');
  await page.waitForFunction(() => /trials \(\d+ %\)/.test(document.querySelector('[data-study-status]').textContent), null, { timeout: 10000 });
  await page.waitForFunction(() => Number(document.querySelector('[data-study]').dataset.trials) > 0, null, { timeout: 60000 });
  await axe('study');
  await page.waitForFunction(() => document.querySelector('[data-study-status]').textContent.includes('done'), null, { timeout: 180000 });
  const seconds = (Date.now() - t0) / 1000;
  const status = await page.textContent('[data-study-status]');
  const [, done, total, failed] = status.match(/(\d+)\/(\d+) trials .* (\d+) failed/).map(Number);
  console.log(`# prefilled study: ${status} in ${seconds.toFixed(1)} s`);
  assert.equal(done, total);
  assert.ok(failed < total / 2, `most trials pass (${failed} of ${total} failed)`);
  await harness.shot(page, 'firsthour-study', true);
});

test('a phone: tapping a figure shows the "At …" panel in view; controls are not cut off', async () => {
  await page.setViewportSize({ width: 390, height: 844 });
  const ids = (await getJson('/api/runs')).runs.filter((r) => r.status === 'done' && r.kind === 'cdnc').map((r) => String(r.id));
  await openAt(`#run=${ids[0]}`);
  await page.waitForFunction(() => window.cdnc.current?.status === 'done' && window.cdnc.current.swarm.x.length > 0, null, { timeout: 20000 });
  const select = await page.$eval('[data-field="trajectory.kind"]', (s) => ({ scroll: s.scrollWidth, client: s.clientWidth }));
  assert.ok(select.scroll <= select.client + 1, `the Path selector shows its choice (${select.scroll} > ${select.client})`);
  await page.locator('[data-figure="6a"]').scrollIntoViewIfNeeded();
  const box = await page.locator('[data-figure="6a"] .u-over').boundingBox();
  await page.mouse.click(box.x + box.width * 0.4, box.y + box.height * 0.5);
  await page.waitForFunction(() => document.querySelector('[data-inspect]').dataset.pinned === 'true');
  await page.waitForFunction(() => Number(document.querySelector('[data-inspect]').dataset.index) >= 0);
  const r = await page.evaluate(() => document.querySelector('[data-inspect]').getBoundingClientRect().toJSON());
  assert.ok(r.top >= 0 && r.bottom <= 844 + 1 && r.height > 60, `the panel is in view (${Math.round(r.top)}..${Math.round(r.bottom)})`);
  await harness.shot(page, 'firsthour-phone-tap');
  await page.click('[data-action="close-inspect"]');
  assert.equal(await page.getAttribute('[data-inspect]', 'data-pinned'), 'false');
  await page.setViewportSize({ width: 1400, height: 1000 });
});

test('past runs show their tuning mode and label, and filter by label', async () => {
  const labelled = await postJson('/api/runs', { label: 'demo-label', trajectory: { duration: 4 }, tuning: { mode: 'offline' }, realtime_factor: 0 });
  await waitDone(labelled.id);
  await openAt();
  await page.fill('[data-runs-filter]', 'demo-label');
  await page.press('[data-runs-filter]', 'Enter');
  await page.waitForFunction(() => [...document.querySelectorAll('[data-runs] li[data-run-id]')].length === 1);
  const li = `[data-runs] li[data-run-id="${labelled.id}"]`;
  await page.waitForFunction((sel) => document.querySelector(sel)?.dataset.mode === 'offline', li);
  assert.match(await page.textContent(li), /offline/);
  assert.match(await page.textContent(li), /demo-label/);
  await page.fill('[data-runs-filter]', '');
  await page.press('[data-runs-filter]', 'Enter');
  await page.waitForFunction(() => document.querySelectorAll('[data-runs] li[data-run-id]').length > 1);
});

test('no console errors but the 400s provoked; the favicon is served', async () => {
  const icon = await fetch(`${base}/favicon.ico`);
  assert.equal(icon.status, 200);
  assert.match(icon.headers.get('content-type'), /image\/svg\+xml/);
  const errors = dash.browser.errors;
  const of400 = errors.filter((t) => /status of 400/.test(t));
  console.log(`# console errors: ${JSON.stringify(errors)}`);
  assert.ok(of400.length <= provoked400, `400 lines: ${of400.length} for ${provoked400} provoked`);
  assert.deepEqual(errors.filter((t) => !of400.includes(t)), []);
});
