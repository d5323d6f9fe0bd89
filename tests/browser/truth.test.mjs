// Browser test of issue 32, "the dashboard tells the truth about every run", at 1400×900 and on a
// 390×844 phone: routes driven whole (the duration follows the route's last knot, a warning when
// it is set shorter, the examples' Closed and speed, 4a fitted to a new route and by "fit"); MPC
// shown as MPC (its label, its empty swarm figures saying why, the At panel, its only valid mode);
// a comparison's hover drawing every run's plan or prediction in its colour, with a legend; the
// study of the run on screen by its id and the form checked as Start checks it, in one round; the
// address as the page (history entries, Back, an edited address, a reopened run refilling the
// form with its route); the phone's layout (after Start the run panel at the top, nothing sticky
// over a figure, a compact strip under the tapped figure, the route's count next to 4a); the
// timeline of finished runs (slider, play/pause, speed, everything moving together, t= in the
// address); the pinned line staying drawn, the dashes in the legends, the console naming the
// failure.
//
//   node tests/browser/truth.test.mjs --server build/server/cdnc-server --web-root web
//
// Options and the shared set-up: harness.mjs. Screenshots go to test-artifacts/browser/truth-*.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import * as harness from './harness.mjs';

const chromium = await harness.prerequisites();

let server, base;
before(async () => {
  server = await harness.startServer('server-truth.log');
  base = server.base;
});
after(async () => { await server?.stop(); });

const SIZES = [['desktop', { width: 1400, height: 900 }], ['phone', { width: 390, height: 844 }]];
const getJson = async (p) => (await fetch(`${base}${p}`)).json();
const value = (page, key) => page.$eval(`[data-field="${key}"]`, (e) => e.value);
const frames = (page) => page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));

//! A fresh browser at `viewport` on the dashboard, ready; `warnings` collects console warnings.
async function openAt(viewport, hash = '') {
  const browser = await harness.launchBrowser(chromium, viewport);
  const warnings = [];
  browser.page.on('console', (m) => { if (m.type() === 'warning') warnings.push(m.text()); });
  await browser.page.goto(`${base}/${hash}`);
  await browser.page.waitForSelector('body[data-ready="true"]', { timeout: 15000 });
  return { ...browser, warnings };
}

//! The span of 4a's x axis [m].
const xSpan = (page) => page.evaluate(() => { const s = window.cdnc.figures.items['4a'].u.scales.x; return s.max - s.min; });

//! The number of points of example `name` (its rows of numbers).
const examplePoints = (name) => fs.readFileSync(path.join(harness.repo, 'examples', 'paths', `${name}${name === 'warehouse' ? '-loop' : ''}.csv`), 'utf8')
  .split('\n').filter((l) => /^\s*-?[\d.]/.test(l)).length;

async function pickExample(page, name) {
  const url = await page.$eval('[data-path-example]', (s, n) => [...s.options].find((o) => o.value.includes(n)).value, name);
  await page.selectOption('[data-path-example]', url);
  await page.waitForFunction((n) => document.querySelector('[data-waypoint-count]').textContent.startsWith(`${n} points`),
    examplePoints(name), { timeout: 10000 });
  await harness.pathPreviewDrawn(page);
}

//! Starts a run from the form; its id.
async function start(page) {
  const [response] = await Promise.all([
    page.waitForResponse((r) => r.url().endsWith('/api/runs') && r.request().method() === 'POST', { timeout: 15000 }),
    page.click('[data-action="start"]'),
  ]);
  assert.equal(response.status(), 201, await response.text());
  return String((await response.json()).id);
}
const waitDone = (page, id) => page.waitForFunction((rid) => window.cdnc.shown.some((r) => r.id === rid && r.status === 'done'),
  id, { timeout: 180000 });

//! The page x, y of time t in time figure `fig`.
async function pointAt(page, fig, t) {
  await page.locator(`[data-figure="${fig}"] .u-over`).scrollIntoViewIfNeeded();
  return page.evaluate(({ f, t }) => {
    const u = window.cdnc.figures.items[f].u;
    const r = u.over.getBoundingClientRect();
    return { x: r.left + u.valToPos(t, 'x'), y: r.top + r.height / 2 };
  }, { f: fig, t });
}

for (const [size, viewport] of SIZES) {
  test(`${size}: routes are driven whole, examples set how they are driven, 4a fits the route`, async () => {
    const { page, close, errors } = await openAt(viewport);
    try {
      await page.selectOption('[data-field="trajectory.kind"]', 'waypoints');
      await harness.pathPreviewDrawn(page);
      await pickExample(page, 'slalom');
      assert.equal(await value(page, 'trajectory.closed'), 'false');
      assert.equal(Number(await value(page, 'trajectory.duration')), 60, 'the slalom\'s last knot (its times) is the duration');
      const slalomSpan = await xSpan(page);
      await pickExample(page, 'warehouse');
      assert.equal(await value(page, 'trajectory.closed'), 'true', 'the warehouse loop is driven closed, as its file says');
      assert.equal(await value(page, 'trajectory.speed'), '0.2');
      const preview = await page.evaluate(() => window.cdnc.pathEditor.fields());
      const served = await (await fetch(`${base}/api/paths/preview`, { method: 'POST', headers: { 'Content-Type': 'application/json' },
        body: JSON.stringify({ trajectory: { kind: 'waypoints', ...preview, closed: true, speed: 0.2 } }) })).json();
      assert.ok(Math.abs(Number(await value(page, 'trajectory.duration')) - served.duration) < 1e-3,
        `the duration is the server's t_end ${served.duration}`);
      const loopSpan = await xSpan(page);
      assert.ok(loopSpan < slalomSpan * 0.8, `the view fits the 4 m loop (${loopSpan.toFixed(2)} m) rather than the 9 m slalom (${slalomSpan.toFixed(2)} m)`);

      // A duration set shorter: a warning says how much is left out; one click drives it whole.
      await page.fill('[data-field="trajectory.duration"]', '20');
      await page.waitForSelector('[data-duration-warning]:not([hidden])');
      const warning = await page.textContent('[data-duration-warning]');
      assert.match(warning, /Duration 20 s ends before the route: it drives about [\d.]+ m of [\d.]+ m/);
      if (size === 'phone') {
        // The count and the warnings next to 4a, where a phone taps.
        const status = await page.locator('[data-figure="4a"] [data-route-status]');
        assert.ok(await status.isVisible(), 'the route status sits under 4a on a phone');
        assert.match(await status.textContent(), new RegExp(`^${examplePoints('warehouse')} points.*Duration 20 s`, 's'));
      }
      await page.click('[data-duration-warning] [data-action="whole-route"]');
      assert.ok(Math.abs(Number(await value(page, 'trajectory.duration')) - served.duration) < 1e-3);
      assert.ok(await page.isHidden('[data-duration-warning]'));

      // Clicks grow the view; "fit" fits it to the route again.
      const before = await xSpan(page);
      const box = await page.locator('[data-figure="4a"] .u-over').boundingBox();
      await page.locator('[data-figure="4a"] .u-over').scrollIntoViewIfNeeded();
      const over = await page.locator('[data-figure="4a"] .u-over').boundingBox();
      await page.mouse.click(over.x + over.width - 3, over.y + 3);
      await frames(page);
      await page.evaluate(() => window.cdnc.pathEditor.remove(window.cdnc.pathEditor.points.length - 1));
      await harness.pathPreviewDrawn(page);
      assert.ok(box.width > 0);
      const grown = await xSpan(page);
      assert.ok(grown >= before - 1e-9, 'the view does not shrink under the pointer while clicking');
      await page.click('[data-figure="4a"] [data-action="fit"]');
      await frames(page);
      assert.ok(Math.abs((await xSpan(page)) - before) < 0.05 * before, 'fit returns to the route\'s view');

      // Start drives the whole loop: the run's configuration says so.
      await harness.setFields(page, { 'controller.kind': 'kanayama', realtime_factor: 0 });
      await page.waitForTimeout(300);
      const id = await start(page);
      const detail = await getJson(`/api/runs/${id}`);
      assert.equal(detail.config.trajectory.closed, true);
      assert.ok(Math.abs(detail.config.trajectory.duration - served.duration) < 1e-3, 'the run drives the whole loop');
      if (size === 'phone') {
        await page.waitForTimeout(200);
        const top = await page.$eval('section.run', (e) => e.getBoundingClientRect().top);
        assert.ok(top >= -1 && top < 120, `after Start the run panel is at the top of the phone's screen (top ${top})`);
        const sticky = await page.$eval('section.run', (e) => getComputedStyle(e).position);
        assert.notEqual(sticky, 'sticky', 'the run panel never covers a figure');
      }
      await harness.shot(page, `truth-route-${size}`);
      assert.deepEqual(errors, []);
    } finally { await close(); }
  });

  test(`${size}: MPC shown as MPC, a comparison's plans in every run's colour, a study of the run on screen`, async () => {
    const { page, close, errors } = await openAt(viewport);
    try {
      // Picking MPC loads its only valid mode.
      await page.selectOption('[data-field="controller.kind"]', 'mpc');
      await page.waitForTimeout(400);
      assert.equal(await value(page, 'tuning.mode'), 'offline');
      assert.ok(await page.$eval('[data-field="tuning.mode"] option[value="online"]', (o) => o.disabled), 'online is not offered for MPC');
      await harness.setFields(page, { 'controller.kind': 'cdnc' });
      await harness.setFields(page, { 'trajectory.duration': 6, 'tuning.mode': 'online', 'tuning.horizon': 5, 'pso.particles': 5,
        'pso.iterations': 3, realtime_factor: 0 });

      const [response] = await Promise.all([
        page.waitForResponse((r) => r.url().endsWith('/api/compare'), { timeout: 15000 }),
        page.click('[data-action="compare"]'),
      ]);
      assert.equal(response.status(), 201);
      const { runs } = await response.json();
      const ids = runs.map(String);
      await page.waitForFunction((n) => window.cdnc.shown.length === n && window.cdnc.shown.every((r) => r.status === 'done' && r.plans.t.length),
        ids.length, { timeout: 180000 });
      const mpcId = ids[3];

      // Hovering draws every run's plan or prediction, each in its colour, named in a legend.
      const t = await page.evaluate(() => { const c = window.cdnc.current.cols.t; return c[Math.floor(c.length / 2)]; });
      const p = await pointAt(page, '5', t);
      await page.mouse.move(p.x, p.y);
      await page.waitForFunction((n) => (document.querySelector('[data-figure="4a"]').dataset.predictions ?? '').split(',').length === n, ids.length);
      const legend = await page.$$eval('[data-plan-legend] > span', (s) => s.map((e) => ({ id: e.dataset.runId, text: e.textContent,
        color: e.querySelector('.dash').style.borderTopColor })));
      assert.deepEqual(legend.map((l) => l.id), ids);
      assert.equal(new Set(legend.map((l) => l.color)).size, ids.length, 'one colour a run');
      assert.match(legend[3].text, /^plan · run \d+ \(mpc\)/);
      assert.match(legend[0].text, /^prediction · run \d+ \(cdnc\)/);
      await harness.shot(page, `truth-compare-hover-${size}`);

      // The mpc run of an online comparison ran its default weights: said so, never "tuned online".
      await page.click('[data-action="refresh-runs"]');
      await page.waitForFunction((id) => document.querySelector(`[data-runs] li[data-run-id="${id}"] .mode`)?.textContent, mpcId);
      assert.equal(await page.textContent(`[data-runs] li[data-run-id="${mpcId}"] .mode`), 'default weights');
      await page.click(`[data-runs] li[data-run-id="${mpcId}"] [data-action="open"]`);
      await page.waitForFunction((id) => window.cdnc.current?.id === id && window.cdnc.shown.length === 1, mpcId);
      await frames(page);
      assert.match(await page.textContent('[data-run-detail]'), /^default weights/);
      for (const f of ['swarm', 'weights']) {
        assert.equal(await page.$eval(`[data-figure="${f}"]`, (e) => e.dataset.nothing), 'true');
        assert.match(await page.textContent(`[data-figure="${f}"] [data-nothing-why]`), /MPC with its default weights/);
      }
      // A time pinned on an MPC run: the At panel names it.
      const q = await pointAt(page, '6a', t);
      await page.mouse.click(q.x, q.y);
      await page.waitForFunction(() => document.querySelector('[data-inspect-at]').textContent.startsWith('t = '));
      assert.match(await page.textContent('[data-inspect-swarm]'), /plan objective J/);
      if (size === 'phone') {
        // The strip is compact and the tapped figure stays above it.
        const strip = await page.$eval('[data-inspect]', (e) => e.getBoundingClientRect().toJSON());
        const fig = await page.$eval('[data-figure="6a"]', (e) => e.getBoundingClientRect().toJSON());
        assert.ok(strip.height <= 140, `the pinned strip is compact (${strip.height} px)`);
        const bar = await page.$eval('[data-timeline]', (e) => e.getBoundingClientRect().toJSON());
        const covered = bar.top <= 1 ? bar.bottom : 0;    // the timeline stuck at the top
        assert.ok(fig.bottom <= strip.top + 1 && fig.top >= covered - 1,
          `the tapped figure (${fig.top}–${fig.bottom}) is between the timeline (${covered}) and the strip (${strip.top})`);
        await harness.shot(page, 'truth-strip-phone');
        await page.click('[data-inspect] [data-action="close-inspect"]');
        assert.equal(await page.evaluate(() => document.querySelector('[data-figure="4a"]').dataset.predictionAt ?? null), null,
          'close takes the plan away too');
      }

      // Back returns to the comparison, Forward to the run; an edited address is followed.
      await page.goBack();
      await page.waitForFunction((n) => window.cdnc.shown.length === n, ids.length);
      await page.goForward();
      await page.waitForFunction((id) => window.cdnc.current?.id === id && window.cdnc.shown.length === 1, mpcId);
      await page.evaluate((id) => { location.hash = `#run=${id}`; }, ids[1]);
      await page.waitForFunction((id) => window.cdnc.current?.id === id, ids[1]);
      assert.equal(await value(page, 'controller.kind'), 'kanayama', 'a reopened run refills the form');
      await page.evaluate((id) => { location.hash = `#run=${id}`; }, mpcId);
      await page.waitForFunction((id) => window.cdnc.current?.id === id, mpcId);

      // The study is of the run on screen, by its id.
      await page.click('[data-action="open-study"]');
      await page.waitForFunction(() => !document.querySelector('[data-study]').hidden && document.querySelector('[data-study-doc]').value);
      const doc = JSON.parse(await page.inputValue('[data-study-doc]'));
      assert.equal(doc.run, mpcId);
      assert.equal(doc.base, undefined);
      assert.equal(await page.$eval('[data-study-mode]', (e) => e.dataset.source), mpcId);
      assert.deepEqual(errors, []);
    } finally { await close(); }
  });

  test(`${size}: the form is checked in one round, the study too; the console names the failure`, async () => {
    const { page, close, errors, warnings } = await openAt(viewport);
    try {
      await harness.setFields(page, { 'pso.seed': '1x', 'robot.mass': -1, 'pso.particles': 0 });
      await page.click('[data-action="start"]');
      await page.waitForFunction(() => document.querySelector('[data-error-for="robot.mass"]').textContent);
      assert.match(await page.textContent('[data-error-for="pso.seed"]'), /not a number/);
      assert.match(await page.textContent('[data-error-for="robot.mass"]'), /greater than 0/);
      assert.match(await page.textContent('[data-error-for="pso.particles"]'), /between 1 and 1000/);
      // The study of the form is checked as Start is: it does not open on a refused form.
      await page.fill('[data-field="pso.seed"]', '1');
      await page.fill('[data-field="robot.mass"]', '10');
      await page.click('[data-action="open-study"]');
      await page.waitForFunction(() => document.querySelector('[data-error-for="pso.particles"]').textContent);
      assert.ok(await page.isHidden('[data-study]'), 'no study of a form that Start would refuse');
      // A refusal is logged as one, not as "could not reach the server".
      await page.fill('[data-field="pso.particles"]', '0');
      await page.evaluate(() => document.querySelector('[data-form]').requestSubmit());
      await page.waitForTimeout(500);
      // The browser reports each refused request (400) itself; nothing else may be an error.
      const others = errors.filter((e) => !/status of 400/.test(e));
      errors.length = 0;
      errors.push(...others);
      assert.ok(!warnings.some((w) => /could not reach/.test(w)), warnings.join('\n'));
      assert.ok(warnings.some((w) => /start the run: refused as invalid by the server \(HTTP 400\): pso\.particles/.test(w)), warnings.join('\n'));
      assert.deepEqual(errors, []);
    } finally { await close(); }
  });

  test(`${size}: the timeline of a finished run moves everything together, and the address keeps its time`, async () => {
    const { page, close, errors } = await openAt(viewport);
    try {
      await harness.setFields(page, { 'controller.kind': 'cdnc' });
      await harness.setFields(page, { 'trajectory.duration': 8, 'tuning.mode': 'online', 'tuning.horizon': 5, 'pso.particles': 5,
        'pso.iterations': 3, realtime_factor: 0 });
      const id = await start(page);
      await waitDone(page, id);
      await page.waitForSelector('[data-timeline][data-active="true"]');
      // The legend's swatches show the dashes: ω_rr dashed beside ω_R solid, in the same green.
      const swatches = await page.$$eval('[data-figure="7"] .u-legend .u-series', (rows) => rows.slice(1).map((r) => {
        const m = getComputedStyle(r.querySelector('.u-marker'));
        return { label: r.querySelector('.u-label').textContent, style: m.borderTopStyle, color: m.borderTopColor };
      }));
      const styles = swatches.map((w) => w.style);
      assert.ok(styles.includes('solid') && styles.includes('dashed'), JSON.stringify(swatches));
      assert.ok(swatches.some((a) => swatches.some((b) => a.color === b.color && a.style !== b.style)),
        `a wheel and its reference, in one colour, have different swatches: ${JSON.stringify(swatches)}`);

      // Sample 5's time, moved to by the slider: every view shows sample 5.
      const { t5, ts } = await page.evaluate(() => ({ t5: window.cdnc.current.cols.t[5], ts: window.cdnc.current.config.sample_time }));
      await page.locator('[data-timeline]').scrollIntoViewIfNeeded();
      await page.$eval('[data-timeline-slider]', (s, t) => { s.value = String(t + 0.3 * Number(s.step)); s.dispatchEvent(new Event('input')); s.dispatchEvent(new Event('change')); }, t5);
      await frames(page);
      const t = await page.evaluate(() => window.cdnc.time);
      assert.ok(Math.abs(t - t5) < 1e-9, `the timeline snaps to sample 5 (${t} vs ${t5})`);
      for (const f of ['4b', '5', '6a', '6b', '7', '8']) assert.equal(await page.$eval(`[data-figure="${f}"]`, (e) => e.dataset.marker), String(t), `fig ${f}'s line`);
      assert.match(await page.textContent('[data-inspect-at]'), / · sample 5$/);
      assert.ok(Math.abs(Number(await page.$eval('[data-figure="4a"]', (e) => e.dataset.predictionAt)) - t5) < ts / 2, 'the plan of sample 5 on 4a');
      assert.equal(await page.$eval('[data-scorecard] tfoot', (e) => e.dataset.at), String(t));
      const e5 = await page.evaluate(() => { const c = window.cdnc.current.cols; return Math.hypot(c.e_x[5], c.e_y[5]); });
      assert.ok(Math.abs(Number(await page.$eval('[data-scorecard] tfoot tr[data-at="position_error"] td', (e) => e.dataset.value)) - e5) < 1e-12,
        'the scorecard\'s "at t" row is sample 5\'s error');
      assert.equal(await page.evaluate(() => location.hash), `#run=${id}&t=${Number(t.toFixed(3))}`);
      // The pinned line stays when the pointer leaves: a solid dark line over the whole plot height.
      await page.mouse.move(1, 1);
      await frames(page);
      assert.equal(await page.$eval('[data-figure="6a"]', (e) => e.dataset.marker), String(t));
      const line = await page.evaluate((at) => {
        const u = window.cdnc.figures.items['6a'].u;
        const x = Math.round(u.valToPos(at, 'x', true));
        const img = u.ctx.getImageData(x - 1, u.bbox.top, 3, u.bbox.height).data;
        let rows = 0;
        for (let y = 0; y < u.bbox.height; y++) {
          for (let c = 0; c < 3; c++) {
            const p = (y * 3 + c) * 4;
            if (img[p + 3] > 200 && img[p] < 70 && img[p + 1] < 70 && img[p + 2] < 90) { rows++; break; }
          }
        }
        return rows / u.bbox.height;
      }, t);
      assert.ok(line > 0.9, `the time's line is drawn solid (${(line * 100).toFixed(0)} % of the plot height)`);
      await harness.shot(page, `truth-timeline-${size}`);

      // Play at 10×: time moves, and pause stops it.
      await page.selectOption('[data-timeline-speed]', '10');
      await page.click('[data-action="timeline-play"]');
      await page.waitForTimeout(300);
      await page.click('[data-action="timeline-play"]');
      const played = await page.evaluate(() => window.cdnc.time);
      assert.ok(played > t + ts && played <= 8, `played from ${t} to ${played}`);
      await page.waitForTimeout(200);
      assert.equal(await page.evaluate(() => window.cdnc.time), played, 'pause holds the time');

      // The address's time is restored on a reload.
      const t10 = await page.evaluate(() => window.cdnc.current.cols.t[10]);
      await page.goto(`${base}/#run=${id}&t=${t10}`);
      await page.reload();
      await page.waitForSelector('body[data-ready="true"]');
      await page.waitForFunction((want) => Math.abs(window.cdnc.time - want) < 1e-9, t10, { timeout: 20000 });
      assert.match(await page.textContent('[data-inspect-at]'), / · sample 10$/);
      assert.deepEqual(errors, []);
    } finally { await close(); }
  });
}
