// The optimiser comparison page (optimizers.html): POST /api/optimizers with the form's mode,
// kind, seeds and optimisers, its progress polled, then the summary table and the two figures of
// figures/optimizers.js. `?id=N` shows comparison N.

import { ApiError } from './api.js';
import { drawOptimizerFigures } from './figures/optimizers.js';

const $ = (selector) => document.querySelector(selector);

async function call(method, path, body) {
  const init = { method, headers: { Accept: 'application/json' } };
  if (body !== undefined) {
    init.headers['Content-Type'] = 'application/json';
    init.body = JSON.stringify(body);
  }
  const res = await fetch(path, init);
  const json = await res.json().catch(() => null);
  if (!res.ok) throw new ApiError(res.status, json);
  return json;
}

const fmt = (v, digits = 3) => (v == null ? '–' : Math.abs(v) >= 100 ? v.toFixed(0) : v.toFixed(digits));

function table(summary) {
  const rows = summary.optimizers.map((o) => `<tr><td>${o.optimizer}</td><td>${fmt(o.mse.q1)}</td>` +
    `<td><b>${fmt(o.mse.median)}</b></td><td>${fmt(o.mse.q3)}</td>` +
    `<td>${o.rms_position.median == null ? '–' : (100 * o.rms_position.median).toFixed(1)}</td>` +
    `<td>${Math.round(o.evaluations.median)}</td><td>${Math.round(o.evaluations_per_second.median ?? 0)}</td></tr>`);
  $('[data-optimizer-table] tbody').innerHTML = rows.join('');
}

async function follow(id) {
  history.replaceState(null, '', `?id=${id}`);
  for (;;) {
    const doc = await call('GET', `/api/optimizers/${id}`);
    $('[data-optimizer-status]').textContent = `comparison ${id}: ${doc.status}, ${doc.runs_done}/${doc.runs_total} runs`;
    if (doc.status === 'done') {
      table(doc.summary);
      drawOptimizerFigures(doc.summary, $('[data-figure="convergence"]'), $('[data-figure="ecdf"]'));
      return;
    }
    if (doc.status !== 'queued' && doc.status !== 'running') return;
    await new Promise((resolve) => setTimeout(resolve, 500));
  }
}

async function start(event) {
  event.preventDefault();
  const config = { tuning: { mode: $('#opt-mode').value }, controller: { kind: $('#opt-kind').value } };
  try {
    const created = await call('POST', '/api/optimizers', {
      config, seeds: $('#opt-seeds').value, optimizers: $('#opt-names').value });
    await follow(created.id);
  } catch (e) {
    $('[data-optimizer-status]').textContent = e.field ? `${e.field}: ${e.message}` : e.message;
  }
}

$('[data-optimizer-form]').addEventListener('submit', start);
const id = new URLSearchParams(location.search).get('id');
if (id) follow(id).catch((e) => { $('[data-optimizer-status]').textContent = e.message; });
// The form works from here on (a submit before would reload the page): tests wait for it.
document.body.dataset.ready = 'true';
