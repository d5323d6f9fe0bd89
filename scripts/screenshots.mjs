#!/usr/bin/env node
// Makes the documentation's pictures with the product itself: starts cdnc-server on a free
// loopback port, drives the dashboard in headless Chromium and writes docs/img/*.png:
//   dashboard-run.png      a default online run, mid-run
//   dashboard-compare.png  the controllers compared on the default settings, done
//   dashboard-study.png    a robustness study of a finished run, done
//   dashboard-timeline.png the comparison on its timeline at t = 40 s: every run's pose and plan on
//                          4a, the cursor line in each figure, the scorecard's "at t" rows
//   dashboard-phone.png    a 390×844 phone on a finished run's timeline, the pinned time's strip
//   path-editor.png        the waypoint editor with the example route, beside figure 4a
//
//   node scripts/screenshots.mjs [--server build/server/cdnc-server] [--web-root web]
//
// Needs what the browser tests need (npm ci && npm run vendor, chromium). Each picture is a PNG of one
// part of the page, kept under 300 KB (tests/docs checks it).

import fs from 'node:fs';
import path from 'node:path';
import * as harness from '../tests/browser/harness.mjs';

const out = path.join(harness.repo, 'docs', 'img');
fs.mkdirSync(out, { recursive: true });
const chromium = await harness.prerequisites();
const server = await harness.startServer('server-screenshots.log');
const browser = await harness.launchBrowser(chromium, { width: 1280, height: 900 });
const { page } = browser;

//! A PNG of the page's top `height` pixels (the run panel and the first figures).
async function picture(name, height = 900) {
  await page.evaluate(() => window.scrollTo(0, 0));
  await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
  const file = path.join(out, `${name}.png`);
  await page.screenshot({ path: file, clip: { x: 0, y: 0, width: 1280, height } });
  console.log(`${path.relative(harness.repo, file)}: ${fs.statSync(file).size} bytes`);
}

try {
  await page.goto(`${server.base}/`);
  await page.waitForSelector('body[data-ready="true"]', { timeout: 10000 });

  // A run at ten times real time, caught at about a third of the path.
  await harness.setField(page, 'realtime_factor', 10);
  await page.click('[data-action="start"]');
  await page.waitForFunction(() => Number(document.querySelector('[data-progress]').value) > 0.35,
    null, { timeout: 60000 });
  await picture('dashboard-run');
  await page.waitForFunction(() => /done/.test(document.querySelector('[data-status]').textContent),
    null, { timeout: 120000 });

  // The study of that run, from the prefilled document.
  await page.click('[data-action="open-study"]');
  await page.waitForSelector('[data-study]:not([hidden])');
  await page.waitForSelector('[data-action="start-study"]:not([disabled])');
  await page.click('[data-action="start-study"]');
  // "study 1: done · 200/200 trials …" (a count of failed trials is no end).
  await page.waitForFunction(() => /^study \d+: (done|failed|cancelled)/.test(document.querySelector('[data-study-status]').textContent.trim()),
    null, { timeout: 300000 });
  await page.locator('[data-study]').screenshot({ path: path.join(out, 'dashboard-study.png') });
  console.log(`docs/img/dashboard-study.png: ${fs.statSync(path.join(out, 'dashboard-study.png')).size} bytes`);

  // The controllers side by side, as fast as possible.
  await page.reload();
  await page.waitForSelector('body[data-ready="true"]', { timeout: 10000 });
  await harness.setField(page, 'realtime_factor', 0);
  await page.click('[data-action="compare"]');
  // Done when every run of the key (colour, id, kind, status) says so.
  await page.waitForFunction(() => {
    const key = document.querySelector('[data-shown]').textContent;
    return /done/.test(key) && !/running|queued/.test(key);
  }, null, { timeout: 180000 });
  await page.waitForSelector('[data-scorecard]:not([hidden])');
  await picture('dashboard-compare', 1100);

  // The same comparison on its timeline, at t = 40 s: everything moves together.
  await page.waitForSelector('[data-timeline][data-active="true"]');
  await page.$eval('[data-timeline-slider]', (s) => {
    s.value = '40';
    s.dispatchEvent(new Event('input'));
    s.dispatchEvent(new Event('change'));
  });
  await picture('dashboard-timeline', 1100);
  const firstRun = await page.evaluate(() => window.cdnc.current.id);

  // A phone on that run's timeline (t= in the address), 4a and the compact strip of the time.
  await page.setViewportSize({ width: 390, height: 844 });
  await page.goto('about:blank');
  await page.goto(`${server.base}/#run=${firstRun}&t=40`);
  await page.waitForSelector('body[data-ready="true"]', { timeout: 10000 });
  await page.waitForFunction(() => window.cdnc.time === 40, null, { timeout: 30000 });
  await page.evaluate(() => window.scrollTo(0, document.querySelector('[data-figure="4a"]').getBoundingClientRect().top + window.scrollY - 90));
  await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
  await page.screenshot({ path: path.join(out, 'dashboard-phone.png') });
  console.log(`docs/img/dashboard-phone.png: ${fs.statSync(path.join(out, 'dashboard-phone.png')).size} bytes`);

  // The path editor on the example route, once the server's preview of it is drawn (in the browser
  // tests' window size, where the form and figure 4a sit side by side).
  await page.setViewportSize({ width: 1400, height: 1000 });
  await page.goto('about:blank');   // a fresh page: no runs of the address shown
  await page.goto(`${server.base}/`);
  await page.waitForSelector('body[data-ready="true"]', { timeout: 10000 });
  const preview = page.waitForResponse((r) => r.url().endsWith('/api/paths/preview'), { timeout: 10000 });
  await page.selectOption('[data-field="trajectory.kind"]', 'waypoints');
  await preview;
  await page.evaluate(() => { document.querySelector('[data-path-editor] details').open = true; });
  await harness.pathPreviewDrawn(page);
  const editorFile = path.join(out, 'path-editor.png');
  console.log(`docs/img/path-editor.png: ${await harness.pathEditorPicture(page, editorFile)} bytes`);
} finally {
  await browser.close();
  await server.stop();
}
