// Browser test of access control (issue 21): a server with a token shows the sign-in form, a
// sign-in through /?token= sets the session cookie, the dashboard then runs on the cookie alone
// (fetch and EventSource), /api/docs renders, and no Content-Security-Policy violation (nor any
// other console error beyond the expected 401s before signing in) appears. Then (issue 29) the
// read token: the role is shown, the writing controls are disabled, a refused write leaves the
// connection clean (Compare is refused for its own reason, refresh works), sign-out ends the
// session, and signing in again returns to the #runs= link it interrupted.
//
//   node tests/browser/auth.test.mjs --server build/server/cdnc-server --web-root web

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import * as harness from './harness.mjs';

const TOKEN = 'browser-test-token-0123456789abcdef';
const READ_TOKEN = 'browser-test-read-token-0123456789';
const chromium = await harness.prerequisites();
let server, browser, page;

before(async () => {
  server = await harness.startServer('server-auth.log', ['--token', TOKEN, '--read-token', READ_TOKEN]);
  browser = await harness.launchBrowser(chromium);
  ({ page } = browser);
});

after(async () => {
  await browser?.close();
  await server?.stop();
});

const violations = () => browser.errors.filter((e) => /Content Security Policy|Refused to/i.test(e));

test('without a session the page asks for the token', async () => {
  await page.goto(`${server.base}/`);
  await page.waitForSelector('dialog[data-signin][open]', { timeout: 10000 });
  assert.match(await page.textContent('dialog[data-signin]'), /token/);
  await harness.shot(page, 'auth-signin');
});

test('a wrong token is refused, the right one signs in and the dashboard becomes ready', async () => {
  await page.fill('dialog[data-signin] input[name="token"]', 'not-the-token');
  await page.click('dialog[data-signin] button[type="submit"]');
  // The dialog says why and stays open for another try.
  await page.waitForFunction(() => /not accepted/.test(document.querySelector('dialog[data-signin]')?.textContent ?? ''),
    null, { timeout: 10000 });
  await page.fill('dialog[data-signin] input[name="token"]', TOKEN);
  await page.click('dialog[data-signin] button[type="submit"]');
  await page.waitForSelector('body[data-ready="true"]', { timeout: 10000 });
  assert.equal(new URL(page.url()).search, '', 'the token stays in the URL');
  const cookies = await browser.context.cookies(server.base);
  const session = cookies.find((c) => c.name === 'cdnc_session');
  assert.ok(session && session.httpOnly && session.sameSite === 'Strict', JSON.stringify(cookies));
  assert.notEqual(session.value, TOKEN);
  assert.equal(await page.locator('dialog[data-signin]').count(), 0);
});

test('a run streams and finishes on the session cookie alone', async () => {
  await harness.setFields(page, { 'trajectory.duration': 8, realtime_factor: 0 });
  await page.click('[data-action="start"]');
  await page.waitForFunction(() => /done/.test(document.querySelector('[data-status]').textContent),
    null, { timeout: 60000 });
  // The sample count is in the progress line (issue 24: progress in its own words).
  const samples = await page.evaluate(() => document.querySelector('[data-progress-label]').textContent);
  assert.match(samples, /20\/20|20 samples/, samples);
  await harness.shot(page, 'auth-run');
});

test('/api/docs renders under the policy', async () => {
  await page.goto(`${server.base}/api/docs`);
  await page.waitForSelector('.swagger-ui .opblock', { timeout: 20000 });
});

test('no Content-Security-Policy violation, no unexpected console error', async () => {
  console.log(`# console errors: ${JSON.stringify(browser.errors)}`);
  assert.deepEqual(violations(), []);
  // The page before signing in asked for its defaults and got 401s; the wrong token a 401 page;
  // (the favicon is served now, so no 404 is expected; one is still tolerated).
  const unexpected = browser.errors.filter((e) => !/status of (401|404)/.test(e));
  assert.deepEqual(unexpected, []);
});

//! Signs in through the form the page shows (the session is gone or was never there).
async function signInWith(token) {
  await page.waitForSelector('dialog[data-signin][open]', { timeout: 10000 });
  await page.fill('dialog[data-signin] input[name="token"]', token);
  await page.click('dialog[data-signin] button[type="submit"]');
  await page.waitForSelector('body[data-ready="true"]', { timeout: 10000 });
}

test('read-only sign-in: the role is shown, writes are disabled, a refused write leaves Compare and refresh working', async () => {
  await browser.context.clearCookies();
  await page.goto(`${server.base}/`);
  await signInWith(READ_TOKEN);
  await page.waitForSelector('[data-session] [data-role]', { timeout: 10000 });
  assert.equal(await page.textContent('[data-session] [data-role]'), 'read-only');
  assert.equal(await page.isDisabled('[data-action="start"]'), true, 'Start is enabled for the read role');
  assert.equal(await page.isDisabled('[data-action="compare"]'), true, 'Compare is enabled for the read role');
  // What Start would send: refused with 403 on the page's own keep-alive connections …
  const answers = await page.evaluate(async () => {
    const post = async (path) => {
      const res = await fetch(path, { method: 'POST', headers: { 'Content-Type': 'application/json' },
        body: JSON.stringify({ trajectory: { duration: 4 } }) });
      return { status: res.status, error: (await res.json()).error };
    };
    const start = await post('/api/runs');
    const compare = await post('/api/compare');
    const list = await fetch('/api/runs');
    return { start, compare, list: list.status };
  });
  assert.equal(answers.start.status, 403, JSON.stringify(answers));
  // … and the next requests are answered for themselves, not as "bad request".
  assert.equal(answers.compare.status, 403, JSON.stringify(answers));
  assert.match(answers.compare.error, /read token/);
  assert.equal(answers.list, 200);
  await page.click('[data-action="refresh-runs"]');
  await page.waitForTimeout(300);
  assert.doesNotMatch(await page.textContent('body'), /bad request/i);
  await harness.shot(page, 'auth-read-only');
});

test('sign-out ends the session and shows the sign-in form', async () => {
  await page.click('[data-action="sign-out"]');
  await page.waitForSelector('dialog[data-signin][open]', { timeout: 10000 });
  const status = await page.evaluate(async () => (await fetch('/api/runs')).status);
  assert.equal(status, 401);
});

test('signing in returns to the #runs= link it interrupted, and the token never shows in a URL', async () => {
  await page.goto(`${server.base}/#runs=1`);
  await signInWith(TOKEN);
  const url = new URL(page.url());
  assert.equal(url.hash, '#runs=1');
  assert.equal(url.search, '');
  assert.equal(await page.textContent('[data-session] [data-role]'), 'full access');
  assert.equal(await page.isDisabled('[data-action="start"]'), false);
});
