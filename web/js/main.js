// The dashboard: wires the form, the run streams, the figures, the scorecard and the list of past
// runs. Events only update Run arrays; drawing happens on the next animation frame (at most once a
// frame).
//
// Up to MAX_RUNS runs are shown at once (`state.shown`): the first is the current run (the run
// panel, Stop, the downloads), the others are overlays. "Compare controllers" shows the three runs
// of one compare group; "overlay" in the past-runs list adds any run.

import * as api from './api.js';
import { Figures, MAX_RUNS, RUN_COLORS } from './figures.js';
import { SettingsForm } from './form.js';
import { Run } from './run.js';
import { Inspector } from './inspect.js';
import { Scorecard } from './scorecard.js';
import { RunStream } from './stream.js';
import { StudyView } from './study.js';

const $ = (sel) => document.querySelector(sel);
const el = {
  form: $('[data-form]'),
  start: $('[data-action="start"]'),
  compare: $('[data-action="compare"]'),
  stop: $('[data-action="stop"]'),
  reset: $('[data-action="reset"]'),
  overlayPrevious: $('[data-overlay-previous]'),
  status: $('[data-status]'),
  progress: $('[data-progress]'),
  runId: $('[data-run-id]'),
  detail: $('[data-run-detail]'),
  mse: $('[data-mse]'),
  shown: $('[data-shown]'),
  compareLine: $('[data-compare-line]'),
  csv: $('[data-download="csv"]'),
  json: $('[data-download="json"]'),
  runs: $('[data-runs]'),
  health: $('[data-health]'),
};

const settings = new SettingsForm(el.form);
const figures = new Figures(document.querySelector('main.figures'));   // the study view has its own
const scorecard = new Scorecard($('[data-scorecard]'));
const inspector = new Inspector($('[data-inspect]'), figures.names);
figures.onInspect = (x, axis, pinned) => inspector.pick(current(), x, axis, pinned);
// `preview` is an empty run of the form's settings, shown before any run so that 4a draws the path.
// `started` holds the runs this page started: Stop cancels those, and Start waits for them.
const state = { defaults: null, preview: null, shown: [], streams: new Map(), runs: new Map(), started: new Set() };
const current = () => state.shown[0] ?? null;

// ---- drawing, once per animation frame ----------------------------------------------------------

let framePending = false;
function requestDraw() {
  if (framePending) return;
  framePending = true;
  requestAnimationFrame(() => {
    framePending = false;
    figures.update(state.shown.length ? state.shown : [state.preview]);
    scorecard.update(state.shown);
    inspector.render(current());
    renderRunPanel();
  });
}

const busy = () => state.shown.some((r) => state.started.has(r) && !r.finished);

function renderRunPanel() {
  const run = current();
  const status = run ? run.status : 'idle';
  el.status.textContent = status;
  el.status.dataset.state = status;
  el.runId.textContent = run ? `${run.id} · ${run.kind}` : '–';
  el.progress.value = run ? run.displayProgress() : 0;
  el.mse.textContent = run && Number.isFinite(run.mse) ? run.mse.toPrecision(4) : '–';
  if (run) {
    const parts = [`${run.mode}`, `${run.length}/${run.expected} samples`];
    if (run.mode === 'offline') parts.push(`${run.iter.iteration.length}/${run.config.pso.iterations} iterations`);
    if (run.error) parts.push(`error: ${run.error}`);
    el.detail.textContent = parts.join(' · ');
  }
  const active = busy() || (run && !run.finished);
  el.stop.disabled = !active;
  el.start.disabled = busy();
  el.compare.disabled = busy();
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
  $('[data-download-run]').textContent = state.shown.length > 1 && run ? `run ${run.id}:` : '';
  renderShown();
  for (const li of el.runs.children) {
    const shown = state.runs.get(li.dataset.runId);
    const at = shown ? state.shown.indexOf(shown) : -1;
    li.classList.toggle('current', at === 0);
    li.classList.toggle('compared', at > 0);
    const overlay = li.querySelector('[data-action="overlay"]');
    if (overlay) overlay.disabled = at >= 0 || state.shown.length >= MAX_RUNS;
    if (shown && shown.version) li.querySelector('.st').textContent = shown.status;   // live, between refreshes
  }
}

//! The key of the shown runs: colour, id, controller, status and MSE; a way to remove overlays.
function renderShown() {
  const multi = state.shown.length > 1;
  el.compareLine.hidden = !multi;
  const signature = state.shown.map((r) => `${r.id}|${r.kind}|${r.status}|${r.mse}|${Math.round(r.displayProgress() * 100)}`).join(';');
  if (el.shown.dataset.signature === signature) return;
  el.shown.dataset.signature = signature;
  el.shown.hidden = !multi;
  el.shown.replaceChildren(...(multi ? state.shown.map((run, i) => {
    const li = document.createElement('li');
    li.dataset.runId = run.id;
    li.dataset.kind = run.kind;
    li.innerHTML = `<span class="swatch" aria-hidden="true"></span><span class="who">run <code></code> · <span class="kind"></span></span>
      <span class="st"></span><span class="val"></span>
      <button type="button" class="link" data-action="remove-shown" title="stop showing this run">remove</button>`;
    li.querySelector('.swatch').style.background = RUN_COLORS[i];
    li.querySelector('code').textContent = run.id;
    li.querySelector('.kind').textContent = run.kind;
    li.querySelector('.st').textContent = run.finished ? run.status : `${run.status} ${Math.round(run.displayProgress() * 100)} %`;
    li.querySelector('.st').dataset.state = run.status;
    li.querySelector('.val').textContent = Number.isFinite(run.mse) ? `MSE ${run.mse.toPrecision(4)}` : '';
    li.querySelector('[data-action="remove-shown"]').onclick = () => removeShown(run);
    return li;
  }) : []));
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
    run.absorb(await api.getRun(run.id));
  } catch { /* the run may have been dropped from the server's history */ }
  requestDraw();
  refreshRuns();
}

//! A Run for an id, with the config the server actually uses (defaults merged in).
async function loadRun(id) {
  if (state.runs.has(id)) return state.runs.get(id);
  const info = await api.getRun(id);
  const run = new Run(id, info.config ?? state.defaults);
  run.absorb(info, { finalStatus: false });  // follow() streams it to its end
  state.runs.set(id, run);
  follow(run);
  return run;
}

//! Shows `run` as the current run, with `overlays` after it (at most MAX_RUNS in all).
function show(run, overlays = []) {
  state.shown = [run, ...overlays.filter((r) => r && r !== run)].slice(0, MAX_RUNS);
  const ids = state.shown.map((r) => r.id).join(',');
  history.replaceState(null, '', state.shown.length > 1 ? `#runs=${encodeURIComponent(ids)}` : `#run=${encodeURIComponent(run.id)}`);
  requestDraw();
}

function removeShown(run) {
  const rest = state.shown.filter((r) => r !== run);
  if (rest.length) show(rest[0], rest.slice(1));
  else { state.shown = []; requestDraw(); }
}

function reportError(err, what) {
  if (err instanceof api.ApiError) settings.showError(err.field, err.message);
  else settings.showError('', `${what}: ${err.message}`);
  requestDraw();
}

async function start(e) {
  e.preventDefault();
  const body = settings.body();
  if (!body) return;
  el.start.disabled = true;
  try {
    const created = await api.startRun(body);
    const previous = current();
    const run = await loadRun(created.id);
    state.started.add(run);
    show(run, previous && previous.length && el.overlayPrevious.checked ? [previous] : []);
    refreshRuns();
  } catch (err) {
    reportError(err, 'could not reach the server');
  } finally {
    renderRunPanel();
  }
}

//! POST /api/compare with the form's settings but no kind or box: one run per controller kind.
async function compare() {
  const body = settings.compareBody();
  if (!body) return;
  el.compare.disabled = true;
  el.start.disabled = true;
  try {
    const created = await api.startCompare(body);
    const runs = await Promise.all(created.runs.map((id) => loadRun(String(id))));
    for (const run of runs) state.started.add(run);
    show(runs[0], runs.slice(1));
    refreshRuns();
  } catch (err) {
    reportError(err, 'could not start the comparison');
  } finally {
    renderRunPanel();
  }
}

async function stop() {
  const mine = state.shown.filter((r) => state.started.has(r) && !r.finished);
  const targets = mine.length ? mine : [current()].filter((r) => r && !r.finished);
  if (!targets.length) return;
  el.stop.disabled = true;
  await Promise.all(targets.map(async (run) => {
    try {
      const res = await api.cancelRun(run.id);
      if (res?.status && !run.finished) run.status = res.status;
    } catch (err) {
      settings.showError('', `stop of run ${run.id} failed: ${err.message}`);
    }
  }));
  requestDraw();
}

async function open(id, asOverlay) {
  try {
    const run = await loadRun(id);
    if (asOverlay) {
      if (!state.shown.length) show(run);
      else if (!state.shown.includes(run) && state.shown.length < MAX_RUNS) show(state.shown[0], [...state.shown.slice(1), run]);
    } else {
      const previous = current();
      show(run, previous && previous !== run && el.overlayPrevious.checked && previous.length ? [previous] : []);
    }
  } catch (err) {
    settings.showError('', `run ${id}: ${err.message}`);
  }
}

//! Shows every run of a compare group together.
async function openGroup(group) {
  try {
    const list = (await api.listRuns(group)).runs ?? [];
    const ids = list.map((r) => String(r.id)).sort((a, b) => Number(a) - Number(b));
    const runs = await Promise.all(ids.slice(0, MAX_RUNS).map(loadRun));
    if (runs.length) show(runs[0], runs.slice(1));
  } catch (err) {
    settings.showError('', `group ${group}: ${err.message}`);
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
  const rms = Number.isFinite(r.metrics?.rms_position) ? `RMS ${(r.metrics.rms_position * 100).toPrecision(3)} cm` : '';
  li.innerHTML = `<span><code></code> <span class="kind"></span> <b class="st"></b></span><span class="btns">
    <button type="button" data-action="open">open</button>
    <button type="button" data-action="overlay" title="overlay on the shown runs (at most ${MAX_RUNS} in all)">overlay</button></span>
    <span class="meta"></span>`;
  li.querySelector('code').textContent = r.id;
  li.querySelector('.kind').textContent = r.kind ?? '';
  li.querySelector('.st').textContent = r.status;
  li.querySelector('.meta').textContent = [when, mse, rms].filter(Boolean).join(' · ');
  li.querySelector('[data-action="open"]').onclick = () => open(String(r.id), false);
  li.querySelector('[data-action="overlay"]').onclick = () => open(String(r.id), true);
  if (r.group != null) {
    li.dataset.group = r.group;
    const b = document.createElement('button');
    b.type = 'button';
    b.dataset.action = 'open-group';
    b.title = `show the runs of compare group ${r.group} together`;
    b.textContent = `group ${r.group}`;
    b.onclick = () => openGroup(r.group);
    li.querySelector('.btns').append(b);
  }
  return li;
}

// ---- downloads ------------------------------------------------------------------------------------

function download(href, name) {
  const a = document.createElement('a');
  a.href = href;
  a.download = name;
  document.body.append(a);
  a.click();
  a.remove();
}

for (const button of document.querySelectorAll('[data-figure] [data-action="png"]')) {
  button.addEventListener('click', () => {
    const id = button.closest('[data-figure]').dataset.figure;
    const runs = state.shown;
    const title = runs.length > 1 ? `runs ${runs.map((r) => `${r.id} (${r.kind})`).join(', ')}`
      : runs.length ? `run ${runs[0].id} (${runs[0].kind})` : '';
    download(figures.png(id, title), `cdnc-fig${id}${runs.map((r) => `-${r.id}`).join('')}.png`);
  });
}

$('[data-action="scorecard-csv"]').addEventListener('click', () => {
  const url = URL.createObjectURL(new Blob([scorecard.csv()], { type: 'text/csv' }));
  download(url, scorecard.fileName());
  setTimeout(() => URL.revokeObjectURL(url), 10000);
});

function updatePreview() {
  if (!state.defaults) return;
  try {
    state.preview = new Run('', settings.draft(state.defaults));
  } catch {
    state.preview = null;
  }
  if (!state.shown.length) requestDraw();
}

// ---- start-up ---------------------------------------------------------------------------------

el.form.addEventListener('submit', start);
el.form.addEventListener('change', updatePreview);
el.form.addEventListener('input', updatePreview);
el.compare.addEventListener('click', compare);
el.stop.addEventListener('click', stop);
el.reset.addEventListener('click', async () => {
  if (!state.defaults) return;
  settings.clearErrors();
  let config = state.defaults;
  try { config = await api.defaultConfig(settings.kind); } catch { /* older server: cdnc defaults */ }
  settings.fill(config);
  updatePreview();
});
$('[data-action="refresh-runs"]').addEventListener('click', refreshRuns);
const study = new StudyView($('[data-study]'), { settings, defaults: () => state.defaults });
$('[data-action="open-study"]').addEventListener('click', () => study.open());
$('[data-action="clear-compare"]').addEventListener('click', () => { if (current()) show(current()); });

// Read-only handle for the browser test and for poking around in the console.
window.cdnc = {
  get current() { return current(); },
  get compare() { return state.shown[1] ?? null; },
  get shown() { return [...state.shown]; },
  figures,
  scorecard,
  study,
  streams: state.streams,
  redraw: () => requestDraw(),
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
    const [config, catalogue] = await Promise.all([api.defaultConfig(), api.controllers().catch(() => null)]);
    state.defaults = config;
    if (catalogue?.controllers?.length) {
      settings.setCatalogue(catalogue.controllers);
      figures.setCatalogue(catalogue.controllers);
    }
    settings.fill(state.defaults);
    updatePreview();
  } catch (err) {
    settings.showError('', `could not load the default configuration: ${err.message}`);
  }
  requestDraw();
  await refreshRuns();
  const many = location.hash.match(/runs=([^&]+)/);
  const one = location.hash.match(/run=([^&]+)/);
  if (many) {
    const ids = decodeURIComponent(many[1]).split(',').filter(Boolean).slice(0, MAX_RUNS);
    try {
      const runs = await Promise.all(ids.map(loadRun));
      show(runs[0], runs.slice(1));
    } catch (err) {
      settings.showError('', `runs ${ids.join(', ')}: ${err.message}`);
    }
  } else if (one) await open(decodeURIComponent(one[1]), false);
  document.body.dataset.ready = 'true';
})();
