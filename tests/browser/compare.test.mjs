// Browser test of the controller comparison (issue 8): the kind selector and its PSO box, a run of
// a baseline kind, "Compare controllers" (four runs drawn together in every figure, one colour per
// run, live), the scorecard against GET /api/runs/{id}, its CSV download, a fourth run overlaid
// from the past-runs list, and both layouts.
//
//   node tests/browser/compare.test.mjs --server build/server/cdnc-server --web-root web
//
// Options and the shared set-up: harness.mjs. Screenshots and downloads go to test-artifacts/browser/.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import * as harness from './harness.mjs';

const { ARTIFACTS, FIGURES } = harness;
const METRICS = ['mse', 'rms_position', 'max_position', 'rms_heading', 'iae_position', 'effort', 'saturated', 'wheel_limited'];
const KINDS = ['cdnc', 'kanayama', 'ramsete', 'mpc'];  // mpc: issue 20
const chromium = await harness.prerequisites();

let dashboard, browser, page, base, catalogue;
let provoked400 = 0;   // "Failed to load resource ... 400" lines we cause on purpose

before(async () => {
  dashboard = await harness.openDashboard(chromium, 'server-compare.log');
  ({ browser, page, base, catalogue } = dashboard);
});

after(async () => {
  await dashboard?.close();
});

const shot = (name, fullPage = false) => harness.shot(page, name, fullPage);
const getJson = async (p) => (await fetch(`${base}${p}`)).json();

// 20 s at Ts = 0.4 s: 50 samples, of which 26 are settled (t ≥ 10 s).
const SHORT = {
  'trajectory.kind': 'paper', 'trajectory.duration': 20, 'tuning.mode': 'online', 'tuning.horizon': 5,
  'pso.particles': 5, 'pso.iterations': 3, 'pso.seed': 7, realtime_factor: 4,
};
const SAMPLES = 50;

//! The box the form shows: parameter names, units and the lower/upper inputs' values.
const boxShown = () => page.evaluate(() => {
  const box = document.querySelector('[data-box]');
  return {
    kind: box.dataset.boxKind,
    visible: !box.hidden && box.offsetParent !== null,
    rows: [...box.querySelectorAll('[data-box-rows] tr')].map((tr) => ({
      name: tr.dataset.param,
      unit: tr.querySelector('th .unit').textContent,
      lower: tr.querySelector('[data-bound="lower"]').value,
      upper: tr.querySelector('[data-bound="upper"]').value,
    })),
  };
});

//! For each figure: the series of each shown run (label and colour), and what the panel reports.
const seriesByFigure = () => page.evaluate((figs) => Object.fromEntries(figs.map((f) => {
  const u = window.cdnc.figures.items[f].u;
  const panel = document.querySelector(`[data-figure="${f}"]`);
  return [f, {
    series: u.series.slice(1).map((s) => ({ label: s.label, stroke: typeof s.stroke === 'function' ? s.stroke(u, 1) : s.stroke })),
    legend: panel.querySelector('.u-legend')?.textContent ?? '',
    runPoints: panel.dataset.runPoints,
    runs: Number(panel.dataset.runs),
  }];
})), FIGURES);

//! Pixels of the plot area whose colour is within `tol` of each given colour (hex).
const pixelsOfColours = (fig, colours, tol = 60) => page.evaluate(({ fig, colours, tol }) => {
  const u = window.cdnc.figures.items[fig].u;
  const { left, top, width, height } = u.bbox;
  const img = u.ctx.getImageData(left, top, width, height).data;
  const rgb = colours.map((h) => [1, 3, 5].map((i) => parseInt(h.slice(i, i + 2), 16)));
  const counts = colours.map(() => 0);
  for (let p = 0; p < img.length; p += 4) {
    if (img[p + 3] < 200) continue;
    rgb.forEach(([r, g, b], k) => {
      if (Math.abs(img[p] - r) + Math.abs(img[p + 1] - g) + Math.abs(img[p + 2] - b) <= tol) counts[k]++;
    });
  }
  return counts;
}, { fig, colours, tol });

test('the controller selector offers the kinds of GET /api/controllers and shows each kind\'s box', async () => {
  const options = await page.$$eval('[data-field="controller.kind"] option', (os) => os.map((o) => o.value));
  assert.deepEqual(options, [...catalogue.keys()]);
  assert.deepEqual(options, KINDS);
  assert.equal(await page.inputValue('[data-field="controller.kind"]'), 'cdnc', 'the default configuration is cdnc');
  await page.click('details.more > summary');
  for (const kind of ['kanayama', 'ramsete', 'cdnc']) {
    await page.selectOption('[data-field="controller.kind"]', kind);
    const box = await boxShown();
    const want = catalogue.get(kind);
    assert.equal(box.kind, kind);
    assert.ok(box.visible, `${kind}: the box is shown under More`);
    assert.deepEqual(box.rows.map((r) => r.name), want.parameters, `${kind}: parameter names`);
    assert.deepEqual(box.rows.map((r) => Number(r.lower)), want.lower, `${kind}: lower bounds`);
    assert.deepEqual(box.rows.map((r) => Number(r.upper)), want.upper, `${kind}: upper bounds`);
    assert.deepEqual(box.rows.map((r) => r.unit), want.units.map((u) => (u && u !== '1' ? `[${u}]` : '')), `${kind}: units`);
    if (kind === 'kanayama') {
      await page.locator('[data-box]').screenshot({ path: path.join(ARTIFACTS, 'compare-box-kanayama.png') });
    }
  }
  // Each kind keeps its own box: a bound typed for kanayama is still there after a detour.
  await page.selectOption('[data-field="controller.kind"]', 'kanayama');
  await page.fill('[data-field="pso.upper[0]"]', '7.5');
  await page.selectOption('[data-field="controller.kind"]', 'ramsete');
  assert.equal((await boxShown()).rows[0].upper, String(catalogue.get('ramsete').upper[0]));
  await page.selectOption('[data-field="controller.kind"]', 'kanayama');
  assert.equal((await boxShown()).rows[0].upper, '7.5', 'kanayama\'s edited bound is kept');
  // "Defaults" refills the form from GET /api/config?kind=kanayama: the kind stays, its box comes back.
  await page.click('[data-action="reset"]');
  await page.waitForFunction(() => document.querySelector('[data-field="pso.upper[0]"]').value !== '7.5');
  assert.equal(await page.inputValue('[data-field="controller.kind"]'), 'kanayama');
  assert.equal((await boxShown()).rows[0].upper, String(catalogue.get('kanayama').upper[0]));
});

test('a server 400 on a box bound is shown under the box, the input marked', async () => {
  // kanayama is selected (the previous test); an upper bound below its lower bound of 0.
  await page.fill('[data-field="pso.upper[0]"]', '-1');
  const [response] = await Promise.all([
    page.waitForResponse((r) => r.url().endsWith('/api/runs') && r.request().method() === 'POST'),
    page.click('[data-action="start"]'),
  ]);
  provoked400++;
  assert.equal(response.status(), 400);
  const body = await response.json();
  assert.equal(body.field, 'pso.upper[0]');
  await page.waitForFunction(() => document.querySelector('[data-error-for="pso.box"]').textContent.length > 0);
  assert.equal(await page.textContent('[data-error-for="pso.box"]'), body.error);
  assert.equal(await page.getAttribute('[data-field="pso.upper[0]"]', 'aria-invalid'), 'true');
  assert.equal(await page.textContent('[data-error-for=""]'), '', 'not shown form-wide');
  await page.locator('[data-box]').screenshot({ path: path.join(ARTIFACTS, 'compare-box-400.png') });
  await page.click('[data-action="reset"]');
  await page.waitForFunction(() => document.querySelector('[data-error-for="pso.box"]').textContent === '');
  // "Defaults" refills the form once GET /api/config answers: wait for it, or the refill lands on
  // the next test's edits (seen on a busy machine).
  await page.waitForFunction(() => document.querySelector('[data-field="pso.upper[0]"]').value !== '-1');
});

test('a box bound that is not a number is refused beside the box, before any request', async () => {
  await page.fill('[data-field="pso.lower[1]"]', '');
  let posted = false;
  const watch = (r) => { if (r.url().endsWith('/api/runs') && r.method() === 'POST') posted = true; };
  page.on('request', watch);
  await page.click('[data-action="start"]');
  await page.waitForTimeout(200);
  page.off('request', watch);
  assert.equal(posted, false, 'no request with a broken box');
  // Named as its row, as the server names a bound (issue 24).
  assert.match(await page.textContent('[data-error-for="pso.box"]'), /^k_y's lower bound \(pso\.lower\[1\]\): a number is required/);
  assert.equal(await page.getAttribute('[data-field="pso.lower[1]"]', 'aria-invalid'), 'true');
  await page.click('[data-action="reset"]');
  await page.waitForFunction(() => document.querySelector('[data-error-for="pso.box"]').textContent === '');
  await page.waitForFunction(() => document.querySelector('[data-field="pso.lower[1]"]').value !== '');
});

test('a kanayama run is a kanayama run on the server and draws every figure', async () => {
  await harness.setFields(page, { ...SHORT, realtime_factor: 0, 'controller.kind': 'kanayama' });
  const [response] = await Promise.all([
    page.waitForResponse((r) => r.url().endsWith('/api/runs') && r.request().method() === 'POST'),
    page.click('[data-action="start"]'),
  ]);
  assert.equal(response.status(), 201);
  const sent = JSON.parse(response.request().postData());
  assert.equal(sent.controller.kind, 'kanayama');
  assert.equal(sent.pso.lower.length, 5);
  const { id } = await response.json();
  await page.waitForFunction((rid) => window.cdnc.current?.id === String(rid) && window.cdnc.current.status === 'done'
    && window.cdnc.current.metrics, id, { timeout: 60000 });
  const info = await getJson(`/api/runs/${id}`);
  assert.equal(info.kind, 'kanayama');
  assert.equal(info.config.controller.kind, 'kanayama');
  await page.waitForFunction((n) => document.querySelector('[data-figure="8"]').dataset.points === String(n), SAMPLES);
  const figs = await seriesByFigure();
  for (const f of FIGURES) assert.equal(figs[f].runPoints, String(SAMPLES), `figure ${f} draws the kanayama run`);
  assert.match(await page.textContent('[data-run-id]'), /kanayama/);
  // One run: a one-column scorecard, nothing marked best (there is nothing to compare with).
  assert.equal(await page.$$eval('[data-scorecard] thead th[data-run-id]', (t) => t.length), 1);
  assert.equal(await page.$$eval('[data-scorecard] td.best', (t) => t.length), 0);
  await shot('compare-kanayama-single-1400');
});

let group, ids;

test('Compare controllers starts one run per kind with the form\'s settings and draws them live', async () => {
  await page.click('[data-action="reset"]');
  await page.selectOption('[data-field="controller.kind"]', 'cdnc');
  await harness.setFields(page, SHORT);
  const [response] = await Promise.all([
    page.waitForResponse((r) => r.url().endsWith('/api/compare') && r.request().method() === 'POST'),
    page.click('[data-action="compare"]'),
  ]);
  assert.equal(response.status(), 201);
  const sent = JSON.parse(response.request().postData());
  assert.equal(sent.controller?.kind, undefined, 'no kind in a comparison');
  assert.equal(sent.pso.lower, undefined, 'no box in a comparison (each kind has its own)');
  assert.equal(sent.trajectory.duration, 20);
  assert.equal(sent.pso.seed, 7);
  ({ group, runs: ids } = await response.json());
  ids = ids.map(String);
  assert.equal(ids.length, 4);
  for (const [i, id] of ids.entries()) {
    const info = await getJson(`/api/runs/${id}`);
    assert.equal(info.kind, KINDS[i], `run ${id} kind`);
    assert.equal(info.group, group);
    assert.equal(info.config.pso.seed, 7, 'same seed');
    assert.equal(info.config.trajectory.duration, 20, 'same path');
  }
  await page.waitForFunction((want) => window.cdnc.shown.map((r) => r.id).join() === want.join(), ids);

  // Live: part-way through, the figures already hold samples of the runs, and not all are done.
  await page.waitForFunction(() => window.cdnc.shown.some((r) => r.length > 5), null, { timeout: 30000 });
  // The figures draw on the next animation frame after the samples arrive (two frames: drawn).
  await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
  const mid = await page.evaluate(() => window.cdnc.shown.map((r) => ({ n: r.length, status: r.status })));
  assert.ok(mid.some((r) => r.status !== 'done'), `still streaming: ${JSON.stringify(mid)}`);
  const midFig = (await seriesByFigure())['6a'];
  assert.equal(midFig.runs, 4, 'four runs in figure 6a while streaming');
  assert.ok(midFig.runPoints.split(',').map(Number).some((n) => n > 5 && n < SAMPLES), `6a part-way: ${midFig.runPoints}`);
  await page.evaluate(() => window.scrollTo(0, 0));
  await shot('compare-streaming-1400');

  await page.waitForFunction(() => window.cdnc.shown.length === 4 && window.cdnc.shown.every((r) => r.status === 'done' && r.metrics),
    null, { timeout: 120000 });
  await page.waitForFunction((n) => document.querySelector('[data-figure="8"]').dataset.runPoints === [n, n, n, n].join(), SAMPLES);
});

test('every figure draws the four runs, each in its own colour, the legend naming run and kind', async () => {
  const figs = await seriesByFigure();
  const colourOf = {};
  for (const f of FIGURES) {
    const { series, legend, runPoints, runs } = figs[f];
    assert.equal(runs, 4, `figure ${f}: four runs`);
    assert.equal(runPoints, [SAMPLES, SAMPLES, SAMPLES, SAMPLES].join(), `figure ${f}: every sample of every run`);
    const strokes = ids.map((id, i) => {
      const name = `run ${id} (${KINDS[i]})`;
      const own = series.filter((s) => s.label.includes(name));
      assert.ok(own.length >= 1, `figure ${f}: a series for ${name}`);
      assert.ok(legend.includes(name), `figure ${f}: the legend names ${name}`);
      const set = new Set(own.map((s) => s.stroke));
      assert.equal(set.size, 1, `figure ${f}: ${name} has one colour`);
      return [...set][0];
    });
    assert.equal(new Set(strokes).size, 4, `figure ${f}: four different colours ${strokes}`);
    // The same run has the same colour in every figure.
    strokes.forEach((c, i) => { colourOf[i] ??= c; assert.equal(c, colourOf[i], `figure ${f}: colour of run ${ids[i]}`); });
    // And the colours are really painted (the line of each run is visible somewhere).
    const counts = await pixelsOfColours(f, strokes);
    counts.forEach((n, i) => assert.ok(n > 30, `figure ${f}: ${n} pixels in the colour of run ${ids[i]}`));
  }
  // The run panel's key shows the same colours.
  const key = await page.$$eval('[data-shown] li', (lis) => lis.map((li) => ({
    id: li.dataset.runId, kind: li.dataset.kind, colour: getComputedStyle(li.querySelector('.swatch')).backgroundColor })));
  assert.deepEqual(key.map((k) => k.id), ids);
  assert.deepEqual(key.map((k) => k.kind), KINDS);
  const hex = (rgb) => `#${rgb.match(/\d+/g).slice(0, 3).map((v) => Number(v).toString(16).padStart(2, '0')).join('')}`;
  assert.deepEqual(key.map((k) => hex(k.colour)), [0, 1, 2, 3].map((i) => colourOf[i]));
  await page.evaluate(() => window.scrollTo(0, 0));
  await shot('compare-done-1400');
  await shot('compare-done-1400-full', true);
  for (const f of ['4a', '5', '7', '8']) await page.locator(`[data-figure="${f}"]`).screenshot({ path: path.join(ARTIFACTS, `compare-fig${f}.png`) });
  // A figure's PNG of a comparison is named after the four runs.
  const [download] = await Promise.all([page.waitForEvent('download'), page.click('[data-figure="7"] [data-action="png"]')]);
  assert.equal(download.suggestedFilename(), `cdnc-run-${ids.join('-')}-fig7.png`);
  const file = path.join(ARTIFACTS, `download-${download.suggestedFilename()}`);
  await download.saveAs(file);
  const png = fs.readFileSync(file);
  assert.equal(png.subarray(1, 4).toString(), 'PNG');
  assert.ok(png.length > 5000, 'the PNG has content');
});

//! The scorecard as the page shows it.
const scorecardShown = () => page.evaluate(() => {
  const root = document.querySelector('[data-scorecard]');
  return {
    heads: [...root.querySelectorAll('thead th[data-run-id]')].map((th) => ({ id: th.dataset.runId, kind: th.dataset.kind, text: th.textContent })),
    rows: [...root.querySelectorAll('tbody tr[data-metric]')].map((tr) => ({
      metric: tr.dataset.metric,
      header: tr.querySelector('th').textContent,
      cells: [...tr.querySelectorAll('td')].map((td) => ({ value: td.dataset.value ?? null, text: td.textContent, best: td.classList.contains('best'),
        mark: !!td.querySelector('.mark'), aria: td.querySelector('.mark')?.getAttribute('aria-label') ?? null })),
    })),
  };
});

test('the scorecard has one column per run and the metrics of GET /api/runs/{id}, the best marked', async () => {
  const card = await scorecardShown();
  assert.equal(card.heads.length, 4);
  card.heads.forEach((h, i) => {
    assert.equal(h.id, ids[i]);
    assert.equal(h.kind, KINDS[i]);
    assert.match(h.text, new RegExp(`run ${ids[i]}.*${KINDS[i]}`));
  });
  assert.deepEqual(card.rows.map((r) => r.metric), METRICS);
  const infos = await Promise.all(ids.map((id) => getJson(`/api/runs/${id}`)));
  for (const info of infos) assert.deepEqual(Object.keys(info.metrics).sort(), [...METRICS].sort());
  for (const row of card.rows) {
    const want = infos.map((info) => info.metrics[row.metric]);
    row.cells.forEach((cell, i) => {
      if (want[i] === null) {
        assert.equal(cell.value, null, `${row.metric}/${ids[i]}: null`);
        assert.equal(cell.text, 'n/a');
        return;
      }
      assert.equal(Number(cell.value), want[i], `${row.metric} of run ${ids[i]}: data-value`);
      const shownNumber = Number(cell.text.replace('★', '').trim());
      assert.ok(Math.abs(shownNumber - want[i]) <= 5e-4 * Math.abs(want[i]) + 1e-12,
        `${row.metric} of run ${ids[i]}: shows ${cell.text} for ${want[i]}`);
    });
    // The best mark sits exactly on the lowest value(s): lower is better for every metric.
    const nums = want.filter((v) => v !== null);
    const min = Math.min(...nums);
    row.cells.forEach((cell, i) => {
      const isBest = nums.length >= 2 && want[i] === min;
      assert.equal(cell.best, isBest, `${row.metric}/${ids[i]}: best is ${isBest}`);
      assert.equal(cell.mark, isBest);
      if (isBest) assert.equal(cell.aria, 'best');
    });
    assert.ok(nums.length < 2 || row.cells.some((c) => c.best), `${row.metric}: a best mark`);
  }
  // Units in the row headers.
  const header = Object.fromEntries(card.rows.map((r) => [r.metric, r.header]));
  assert.match(header.rms_position, /\[m\]/);
  assert.match(header.iae_position, /\[m·s\]/);
  assert.match(header.effort, /\[N²·m²\]/);
  assert.match(header.rms_heading, /\[rad\]/);
  await page.locator('[data-scorecard]').screenshot({ path: path.join(ARTIFACTS, 'compare-scorecard-1400.png') });
});

test('the scorecard downloads as CSV with the server\'s numbers', async () => {
  const [download] = await Promise.all([page.waitForEvent('download'), page.click('[data-action="scorecard-csv"]')]);
  assert.equal(download.suggestedFilename(), `cdnc-run-${ids.join('-')}-scorecard.csv`);
  const file = path.join(ARTIFACTS, `download-${download.suggestedFilename()}`);
  await download.saveAs(file);
  const lines = fs.readFileSync(file, 'utf8').trim().split('\n');
  assert.equal(lines[0], ['metric', 'unit', ...ids.map((id, i) => `run ${id} (${KINDS[i]})`), 'best'].join(','));
  assert.equal(lines.length, 1 + METRICS.length);
  const infos = await Promise.all(ids.map((id) => getJson(`/api/runs/${id}`)));
  lines.slice(1).forEach((line, r) => {
    const cells = line.split(',');
    assert.equal(cells[0], METRICS[r]);
    const want = infos.map((info) => info.metrics[METRICS[r]]);
    want.forEach((v, i) => assert.equal(cells[2 + i], v === null ? '' : String(v), `${METRICS[r]} of run ${ids[i]} in the CSV`));
    const nums = want.filter((v) => v !== null);
    const best = nums.length >= 2 ? ids.filter((id, i) => want[i] === Math.min(...nums)).join(' ') : '';
    assert.equal(cells[2 + ids.length], best, `${METRICS[r]}: best column`);
  });
});

test('a comparison of four fills the overlays: no fifth run joins; the group reopens together', async () => {
  // Four kinds (issue 20) are the most the figures overlay: every overlay button is disabled.
  await page.click('[data-action="refresh-runs"]');
  const single = await page.$$eval('[data-runs] li[data-run-id]', (lis) => lis.filter((li) => !li.dataset.group).map((li) => li.dataset.runId));
  assert.ok(single.length >= 1, 'the kanayama run is in the list');
  assert.equal(await page.$$eval('[data-scorecard] thead th[data-run-id]', (t) => t.length), 4);
  const enabled = await page.$$eval('[data-runs] [data-action="overlay"]', (bs) => bs.filter((b) => !b.disabled).length);
  assert.equal(enabled, 0, 'no fifth overlay');
  await shot('compare-four-runs-1400');

  // Showing the single run alone, then the group button of any member shows the four runs again.
  await page.click(`[data-runs] li[data-run-id="${single[0]}"] [data-action="open"]`);
  await page.waitForFunction((id) => window.cdnc.shown.length === 1 && window.cdnc.shown[0].id === id, single[0]);
  await page.click(`[data-runs] li[data-run-id="${ids[1]}"] [data-action="open-group"]`);
  await page.waitForFunction((want) => window.cdnc.shown.map((r) => r.id).join() === want.join(), ids);
  const list = await getJson(`/api/runs?group=${group}`);
  assert.deepEqual(list.runs.map((r) => String(r.id)).sort(), [...ids].sort());
});

test('layouts: 1400x1000 without horizontal scrolling, 390x844 with the scorecard inside the screen', async () => {
  const wide = await page.evaluate(() => ({ scroll: document.documentElement.scrollWidth,
    card: document.querySelector('[data-scorecard]').getBoundingClientRect().toJSON(),
    a: document.querySelector('[data-figure="4a"]').getBoundingClientRect().toJSON(),
    b: document.querySelector('[data-figure="4b"]').getBoundingClientRect().toJSON() }));
  assert.ok(wide.scroll <= 1400, `page width ${wide.scroll}`);
  assert.ok(wide.b.left > wide.a.right - 1, '4b beside 4a');
  assert.ok(wide.card.bottom <= wide.a.top + 1, 'the scorecard above the figures');
  assert.ok(wide.card.bottom < 1000, 'the scorecard is visible without scrolling');

  await page.setViewportSize({ width: 390, height: 844 });
  await page.waitForTimeout(300);
  const m = await page.evaluate((figs) => ({
    scroll: document.documentElement.scrollWidth,
    card: document.querySelector('[data-scorecard]').getBoundingClientRect().toJSON(),
    table: document.querySelector('[data-scorecard] table').getBoundingClientRect().toJSON(),
    panels: figs.map((f) => document.querySelector(`[data-figure="${f}"]`).getBoundingClientRect().toJSON()),
  }), FIGURES);
  assert.ok(m.scroll <= 390, `no horizontal scrolling (page ${m.scroll} px wide)`);
  assert.ok(m.card.left >= 0 && m.card.right <= 390, 'scorecard inside the screen');
  assert.ok(m.table.right <= m.card.right + 0.5, `the four-run table fits the phone (${m.table.width} px)`);
  for (const [i, p] of m.panels.entries()) assert.ok(p.left >= 0 && p.right <= 390, `figure ${FIGURES[i]} inside the screen`);
  await page.locator('[data-scorecard]').scrollIntoViewIfNeeded();
  await shot('compare-phone-390-scorecard');
  await page.locator('[data-figure="4a"]').scrollIntoViewIfNeeded();
  await shot('compare-phone-390-fig4a');
  await page.locator('[data-figure="7"]').scrollIntoViewIfNeeded();
  await shot('compare-phone-390-fig7');
  await page.setViewportSize({ width: 1400, height: 1000 });
});

const ownServer = !harness.EXTERNAL || fs.existsSync(harness.SERVER);
test('a comparison the queue cannot take is refused whole, and the page says why',
  { skip: ownServer ? false : 'needs a cdnc-server binary to start with --max-queued 1' }, async () => {
  // A server that holds one running and one queued run cannot take a group of four: 503, no run.
  const small = await harness.startServer('server-compare-503.log', ['--max-runs', '1', '--max-queued', '1']);
  const other = await browser.context.newPage();
  try {
    await other.goto(`${small.base}/`);
    await other.waitForSelector('body[data-ready="true"]', { timeout: 10000 });
    await harness.setFields(other, SHORT);
    // Before any run the figures preview the form's settings: the time axes end at its 20 s.
    await other.waitForFunction(() => ['4b', '5', '6a', '6b', '7', '8'].every((f) => window.cdnc.figures.items[f].u.scales.x.max === 20),
      null, { timeout: 5000 });
    const [response] = await Promise.all([
      other.waitForResponse((r) => r.url().endsWith('/api/compare') && r.request().method() === 'POST'),
      other.click('[data-action="compare"]'),
    ]);
    assert.equal(response.status(), 503);
    const body = await response.json();
    await other.waitForFunction(() => document.querySelector('[data-error-for=""]').textContent.length > 0);
    assert.equal(await other.textContent('[data-error-for=""]'), body.error);
    assert.equal(await other.evaluate(() => window.cdnc.shown.length), 0, 'nothing shown');
    assert.deepEqual((await (await fetch(`${small.base}/api/runs`)).json()).runs, [], 'no run started');
    assert.ok(await other.isEnabled('[data-action="compare"]'), 'the button can be pressed again');
    assert.equal(await other.getAttribute('[data-scorecard]', 'data-empty'), 'true', 'an empty scorecard without runs');
    await other.screenshot({ path: path.join(ARTIFACTS, 'compare-503.png') });
  } finally {
    await other.close();
    await small.stop();
  }
});

test('the console has no errors', async () => {
  console.log(`# console errors: ${JSON.stringify(browser.errors)}`);
  const of400 = browser.errors.filter((t) => /status of 400/.test(t));
  assert.ok(of400.length <= provoked400, `400 lines: ${of400.length} for ${provoked400} provoked`);
  assert.deepEqual(browser.errors.filter((t) => !of400.includes(t)), []);
});
