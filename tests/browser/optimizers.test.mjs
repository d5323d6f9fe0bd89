// Browser test of the optimiser comparison page (issue 33): the header's "Optimisers" link opens
// it; a small comparison (Kanayama off line, seeds 1-2, pso and cmaes) is posted, polled to done,
// and the page shows its table (one row per optimiser, the server's medians) and draws both
// figures (convergence curves and the ECDF) in each optimiser's colour.
//
//   node tests/browser/optimizers.test.mjs --server build/server/cdnc-server --web-root web

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import * as harness from './harness.mjs';

const chromium = await harness.prerequisites();
let server, browser, page, base;

before(async () => {
  server = await harness.startServer('server-optimizers.log');
  base = server.base;
  browser = await harness.launchBrowser(chromium);
  ({ page } = browser);
});

after(async () => {
  await browser?.close();
  await server?.stop();
});

//! Pixels of the canvas in `selector` whose colour is near `hex`.
const pixelsNear = (selector, hex, tol = 90) => page.evaluate(({ selector, hex, tol }) => {
  const canvas = document.querySelector(`${selector} canvas`);
  const { data } = canvas.getContext('2d').getImageData(0, 0, canvas.width, canvas.height);
  const want = [1, 3, 5].map((i) => parseInt(hex.slice(i, i + 2), 16));
  let n = 0;
  for (let i = 0; i < data.length; i += 4) {
    if (data[i + 3] > 0 && Math.abs(data[i] - want[0]) + Math.abs(data[i + 1] - want[1]) + Math.abs(data[i + 2] - want[2]) < tol) n++;
  }
  return n;
}, { selector, hex, tol });

test('the optimiser page: a comparison posted, polled to done, its table and figures drawn', async () => {
  await page.goto(`${base}/`);
  await page.click('a[href="optimizers.html"]');
  await page.waitForSelector('body[data-ready="true"]', { timeout: 20000 });  // the module has taken the form
  await page.selectOption('#opt-mode', 'offline');
  await page.selectOption('#opt-kind', 'kanayama');
  await page.fill('#opt-seeds', '1-2');
  await page.fill('#opt-names', 'pso,cmaes');
  await page.click('[data-optimizer-form] button[type="submit"]');
  await page.waitForFunction(() => /: done, 4\/4 runs/.test(document.querySelector('[data-optimizer-status]').textContent),
    null, { timeout: 60000 });
  const id = new URL(page.url()).searchParams.get('id');
  assert.ok(id, 'the address names the comparison');
  const doc = await (await fetch(`${base}/api/optimizers/${id}`)).json();
  const rows = await page.$$eval('[data-optimizer-table] tbody tr', (trs) => trs.map((tr) => [...tr.cells].map((c) => c.textContent)));
  assert.deepEqual(rows.map((r) => r[0]), ['pso', 'cmaes']);
  doc.summary.optimizers.forEach((o, i) => assert.equal(rows[i][2], o.mse.median.toFixed(3)));
  assert.equal(await page.getAttribute('[data-figure="convergence"]', 'data-optimizers'), '2');
  // RUN_COLORS' first two: blue for pso, vermilion for cmaes, in both figures.
  for (const figure of ['[data-figure="convergence"]', '[data-figure="ecdf"]']) {
    assert.ok(await pixelsNear(figure, '#1f6fb4') > 20, `${figure}: pso's curve is drawn`);
    assert.ok(await pixelsNear(figure, '#d55e00') > 20, `${figure}: cmaes's curve is drawn`);
  }
  // Reloading the address shows the same comparison again.
  await page.reload();
  await page.waitForSelector('body[data-ready="true"]', { timeout: 20000 });
  await page.waitForFunction(() => /: done/.test(document.querySelector('[data-optimizer-status]').textContent));
  assert.equal(await page.$$eval('[data-optimizer-table] tbody tr', (trs) => trs.length), 2);
  await harness.shot(page, 'optimizers', true);
  assert.deepEqual(browser.errors, []);
});
