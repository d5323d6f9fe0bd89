// The dashboard: wires the form, the run streams, the figures and the list of past runs.
// Events only update Run arrays; drawing happens on the next animation frame (at most once a frame).

import * as api from './api.js';
import { Figures } from './figures.js';
import { SettingsForm } from './form.js';
import { Run } from './run.js';
import { RunStream } from './stream.js';

const $ = (sel) => document.querySelector(sel);
const el = {
  form: $('[data-form]'),
  start: $('[data-action="start"]'),
  stop: $('[data-action="stop"]'),
  reset: $('[data-action="reset"]'),
  overlayPrevious: $('[data-overlay-previous]'),
  status: $('[data-status]'),
  progress: $('[data-progress]'),
  runId: $('[data-run-id]'),
  detail: $('[data-run-detail]'),
  mse: $('[data-mse]'),
  compareLine: $('[data-compare-line]'),
  compareId: $('[data-compare-id]'),
  csv: $('[data-download="csv"]'),
  json: $('[data-download="json"]'),
  runs: $('[data-runs]'),
  health: $('[data-health]'),
};

const settings = new SettingsForm(el.form);
const figures = new Figures(document);
// `preview` is an empty run of the form's settings, shown before any run so that 4a draws the path.
const state = { defaults: null, preview: null, current: null, compare: null, streams: new Map(), runs: new Map() };

// ---- drawing, once per animation frame ----------------------------------------------------------

let framePending = false;
function requestDraw() {
  if (framePending) return;
  framePending = true;
  requestAnimationFrame(() => {
    framePending = false;
    figures.update(state.current ?? state.preview, state.compare);
    renderRunPanel();
  });
}

function renderRunPanel() {
  const run = state.current;
  const status = run ? run.status : 'idle';
  el.status.textContent = status;
  el.status.dataset.state = status;
  el.runId.textContent = run ? run.id : '–';
  el.progress.value = run ? run.displayProgress() : 0;
  el.mse.textContent = run && Number.isFinite(run.mse) ? run.mse.toPrecision(4) : '–';
  if (run) {
    const parts = [`${run.mode}`, `${run.length}/${run.expected} samples`];
    if (run.mode === 'offline') parts.push(`${run.iter.iteration.length}/${run.config.pso.iterations} iterations`);
    if (run.error) parts.push(`error: ${run.error}`);
    el.detail.textContent = parts.join(' · ');
  }
  const active = run && !run.finished;
  el.stop.disabled = !active;
  el.start.disabled = !!active;
  const ready = run && run.status === 'done';
  for (const [a, url, ext] of [[el.csv, api.csvUrl, 'csv'], [el.json, api.jsonUrl, 'json']]) {
    if (ready) {
      a.href = url(run.id);
      a.download = `cdnc-${run.id}.${ext}`;
      a.removeAttribute('aria-disabled');
    } else {
      a.removeAttribute('href');
      a.setAttribute('aria-disabled', 'true');
    }
  }
  el.compareLine.hidden = !state.compare;
  el.compareId.textContent = state.compare ? state.compare.id : '';
  for (const li of el.runs.children) {
    const shown = state.runs.get(li.dataset.runId);
    li.classList.toggle('current', !!run && shown === run);
    li.classList.toggle('compared', !!state.compare && shown === state.compare);
    if (shown && shown.version) li.querySelector('.st').textContent = shown.status;   // live, between refreshes
  }
}

// ---- runs and their streams ---------------------------------------------------------------------

function follow(run) {
  if (state.streams.has(run.id)) return;
  const stream = new RunStream(run, (r, type) => {
    requestDraw();
    if (type === 'done') finished(r);
  });
  state.streams.set(run.id, stream);
  stream.open();
}

async function finished(run) {
  state.streams.delete(run.id);
  try {
    const info = await api.getRun(run.id);
    if (Number.isFinite(info.mse)) run.mse = info.mse;
    if (info.error) run.error = info.error;
    run.version++;
  } catch { /* the run may have been dropped from the server's history */ }
  requestDraw();
  refreshRuns();
}

//! A Run for an id, with the config the server actually uses (defaults merged in).
async function loadRun(id) {
  if (state.runs.has(id)) return state.runs.get(id);
  const info = await api.getRun(id);
  const run = new Run(id, info.config ?? state.defaults);
  if (info.status) run.status = info.status;
  state.runs.set(id, run);
  follow(run);
  return run;
}

function show(run) {
  state.current = run;
  if (state.compare === run) state.compare = null;
  history.replaceState(null, '', `#run=${encodeURIComponent(run.id)}`);
  requestDraw();
}

async function start(e) {
  e.preventDefault();
  const body = settings.body();
  if (!body) return;
  el.start.disabled = true;
  try {
    const created = await api.startRun(body);
    const previous = state.current;
    const run = await loadRun(created.id);
    if (previous && previous.length && el.overlayPrevious.checked) state.compare = previous;
    show(run);
    refreshRuns();
  } catch (err) {
    if (err instanceof api.ApiError) settings.showError(err.field, err.message);
    else settings.showError('', `could not reach the server: ${err.message}`);
    requestDraw();
  } finally {
    el.start.disabled = !!(state.current && !state.current.finished);
  }
}

async function stop() {
  const run = state.current;
  if (!run || run.finished) return;
  el.stop.disabled = true;
  try {
    const res = await api.cancelRun(run.id);
    if (res?.status && !run.finished) run.status = res.status;
  } catch (err) {
    settings.showError('', `stop failed: ${err.message}`);
  }
  requestDraw();
}

async function open(id, asCompare) {
  try {
    const run = await loadRun(id);
    if (asCompare) {
      if (run !== state.current) state.compare = run;
      requestDraw();
    } else {
      if (state.current && state.current !== run && el.overlayPrevious.checked && state.current.length) state.compare = state.current;
      show(run);
    }
  } catch (err) {
    settings.showError('', `run ${id}: ${err.message}`);
  }
}

// ---- past runs ------------------------------------------------------------------------------------

async function refreshRuns() {
  let list;
  try { list = (await api.listRuns()).runs ?? []; } catch { return; }
  el.runs.replaceChildren(...(list.length ? list.map(runItem) : [emptyItem()]));
  renderRunPanel();
}

function emptyItem() {
  const li = document.createElement('li');
  li.className = 'empty';
  li.textContent = 'none yet';
  return li;
}

function runItem(r) {
  const li = document.createElement('li');
  li.dataset.runId = r.id;
  const created = r.created ? new Date(typeof r.created === 'number' && r.created < 1e12 ? r.created * 1000 : r.created) : null;
  const when = created && !Number.isNaN(created.getTime()) ? created.toLocaleTimeString() : '';
  const mse = Number.isFinite(r.mse) ? `MSE ${r.mse.toPrecision(4)}` : '';
  li.innerHTML = `<span><code></code> <b class="st"></b></span><span class="btns">
    <button type="button" data-action="open">open</button>
    <button type="button" data-action="compare" title="overlay on the shown run">overlay</button></span>
    <span class="meta"></span>`;
  li.querySelector('code').textContent = r.id;
  li.querySelector('.st').textContent = r.status;
  li.querySelector('.meta').textContent = [when, mse].filter(Boolean).join(' · ');
  li.querySelector('[data-action="open"]').onclick = () => open(r.id, false);
  li.querySelector('[data-action="compare"]').onclick = () => open(r.id, true);
  return li;
}

// ---- downloads of figures -------------------------------------------------------------------------

for (const button of document.querySelectorAll('[data-figure] [data-action="png"]')) {
  button.addEventListener('click', () => {
    const id = button.closest('[data-figure]').dataset.figure;
    const a = document.createElement('a');
    a.href = figures.png(id, state.current?.id);
    a.download = `cdnc-fig${id}${state.current ? `-${state.current.id}` : ''}.png`;
    document.body.append(a);
    a.click();
    a.remove();
  });
}

function updatePreview() {
  if (!state.defaults) return;
  try {
    state.preview = new Run('', settings.draft(state.defaults));
  } catch {
    state.preview = null;
  }
  if (!state.current) requestDraw();
}

// ---- start-up ---------------------------------------------------------------------------------

el.form.addEventListener('submit', start);
el.form.addEventListener('change', updatePreview);
el.stop.addEventListener('click', stop);
el.reset.addEventListener('click', () => {
  if (!state.defaults) return;
  settings.fill(state.defaults);
  updatePreview();
});
$('[data-action="refresh-runs"]').addEventListener('click', refreshRuns);
$('[data-action="clear-compare"]').addEventListener('click', () => { state.compare = null; requestDraw(); });

// Read-only handle for the browser test and for poking around in the console.
window.cdnc = {
  get current() { return state.current; },
  get compare() { return state.compare; },
  figures,
  streams: state.streams,
  ready: null,
};

window.cdnc.ready = (async () => {
  api.health().then((h) => {
    el.health.textContent = `server ${h.version ?? ''} · ${h.status}`;
    el.health.className = 'health ok';
  }, () => {
    el.health.textContent = 'server unreachable';
    el.health.className = 'health bad';
  });
  try {
    state.defaults = await api.defaultConfig();
    settings.fill(state.defaults);
    updatePreview();
  } catch (err) {
    settings.showError('', `could not load the default configuration: ${err.message}`);
  }
  requestDraw();
  await refreshRuns();
  const m = location.hash.match(/run=([^&]+)/);
  if (m) await open(decodeURIComponent(m[1]), false);
  document.body.dataset.ready = 'true';
})();
