// The dashboard: wires the form, the run streams, the figures, the scorecard and the list of past
// runs. Events only update Run arrays; drawing happens on the next animation frame (at most once a
// frame).
//
// Up to MAX_RUNS runs are shown at once (`state.shown`): the first is the current run (the run
// panel, Stop, the downloads), the others are overlays. "Compare controllers" shows the four runs
// of one compare group; "overlay" in the past-runs list adds any run.

import * as api from './api.js';
import { Figures } from './figures/figures.js';
import { MAX_RUNS, runColor } from './figures/colors.js';
import { SettingsForm } from './form.js';
import { Run, failureNote } from './run.js';
import { Inspector } from './inspect.js';
import { PathEditor } from './paths.js';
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
  progressLabel: $('[data-progress-label]'),
  playback: $('[data-playback]'),
  playbackLabel: $('[data-playback-label]'),
  failure: $('[data-run-failure]'),
  runsFilter: $('[data-runs-filter]'),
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
figures.onInspect = (x, axis, pinned) => {
  inspector.pick(current(), x, axis, pinned);
  figures.showPrediction(current(), inspector.at);   // the pinned time while pinned
};
// `preview` is an empty run of the form's settings, shown before any run so that 4a draws the path.
// `started` holds the runs this page owns: those it started, and after a load or a reload those of
// the URL that the server says are still running. Stop cancels those, and Start waits for them.
const pathEditor = new PathEditor(settings.pathRoot, {
  onChange: () => { updatePreview(); figures.items['4a'].u?.redraw(false, false); },
  onReference: () => updatePreview(),
});
settings.pathEditor = pathEditor;
// A preview is of the form's route, robot and sample time (they shape the warnings).
pathEditor.shape = () => {
  if (!state.defaults) return {};
  const config = settings.draft(state.defaults);
  return { trajectory: config.trajectory, sample_time: config.sample_time, robot: config.robot };
};
pathEditor.attach(document.querySelector('[data-figure="4a"] .plot'), () => figures.items['4a'].u);
figures.setPathEditor(pathEditor);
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
    figures.showPrediction(current(), inspector.at);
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
  // Online the swarm tunes as the robot moves: one bar. Offline the search comes first and the
  // playback of the tuned run after it: two bars, each in its own words.
  const offline = run?.mode === 'offline';
  const iterations = run?.config?.pso?.iterations ?? 0;
  const tuned = offline ? Math.min(1, run.status === 'done' ? 1 : run.iter.iteration.length / Math.max(1, iterations)) : 0;
  const played = run ? (run.status === 'done' ? 1 : Math.min(1, run.sampleCount / Math.max(1, run.expected))) : 0;
  el.progress.value = !run ? 0 : offline ? tuned : run.displayProgress();
  el.progressLabel.textContent = !run ? 'progress' : offline
    ? `tuning ${Math.round(tuned * 100)} % · ${run.iter.iteration.length}/${iterations} PSO iterations`
    : `tuning and playback ${Math.round(run.displayProgress() * 100)} % · ${run.sampleCount}/${run.expected} samples`;
  el.playback.hidden = !offline;
  el.playbackLabel.hidden = !offline;
  el.playback.value = played;
  el.playbackLabel.textContent = offline ? `playback ${Math.round(played * 100)} % · ${run.sampleCount}/${run.expected} samples` : '';
  el.mse.textContent = run && Number.isFinite(run.mse) ? run.mse.toPrecision(4) : '–';
  if (run) {
    const parts = [run.mode === 'offline' ? 'tuned offline' : 'tuned online'];
    if (run.error) parts.push(`error: ${run.error}`);
    el.detail.textContent = parts.join(' · ');
  }
  renderFailure(el.failure, run);
  const active = shownActive().length > 0;
  el.stop.disabled = !active;
  el.start.disabled = busy();
  el.compare.disabled = busy();
  // Focus that sat on a button now disabled would fall to the page: move it to the other one.
  if (document.activeElement === el.start && el.start.disabled && !el.stop.disabled) el.stop.focus();
  else if (document.activeElement === el.stop && el.stop.disabled && !el.start.disabled) el.start.focus();
  const ready = run && run.status === 'done';
  for (const [a, url, ext] of [[el.csv, api.csvUrl, 'csv'], [el.json, api.jsonUrl, 'json']]) {
    if (ready) {
      a.href = url(run.id);
      a.download = `cdnc-run-${run.id}.${ext}`;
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

//! The one-line explanation of a run that failed to track (or none), with its docs link.
function renderFailure(slot, run) {
  const note = failureNote(run);
  slot.hidden = !note;
  slot.dataset.reason = note?.reason ?? '';
  if (!note) { slot.replaceChildren(); return; }
  const link = document.createElement('a');
  link.href = note.href;
  link.textContent = note.linkText;
  link.target = '_blank';
  slot.replaceChildren(document.createTextNode(`${note.text} `), link);
}

//! The shown runs that Stop acts on: those this page owns and, with the current run, the rest of
//! its compare group (a group stops as a group); else the current run alone.
function shownActive() {
  const run = current();
  const live = state.shown.filter((r) => !r.finished);
  const mine = live.filter((r) => state.started.has(r) || (run?.group != null && r.group === run.group));
  return mine.length ? mine : live.filter((r) => r === run);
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
    li.querySelector('.swatch').style.background = runColor(run, i);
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
  // A stream without plan or prediction events (a run stored before they were recorded as
  // events): the result document holds them.
  if (!run.plans.t.length && run.status === 'done' && (run.kind === 'mpc' || run.mode === 'online')) {
    try { run.absorbResult(await api.getResult(run.id)); } catch { /* none */ }
  }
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
  drawRoute(run);
  follow(run);
  return run;
}

//! A waypoint run's desired path has no formula in the browser: the server's reference of the
//! run's own route (its config keeps the points) fills it, the whole of it before the robot goes.
async function drawRoute(run) {
  const c = run.config;
  if (c?.trajectory?.kind !== 'waypoints') return;
  try {
    const answer = await api.previewPath({ trajectory: c.trajectory, sample_time: c.sample_time, robot: c.robot });
    run.desired = { x: answer.samples.x_ref, y: answer.samples.y_ref };
    run.version++;
    requestDraw();
  } catch { /* the samples' x_ref, y_ref still come with the run */ }
}

//! Shows `run` as the current run, with `overlays` after it (at most MAX_RUNS in all).
function show(run, overlays = []) {
  const next = [run, ...overlays.filter((r) => r && r !== run)].slice(0, MAX_RUNS);
  // A run keeps its colour slot while it stays shown; a newly shown one takes the first free slot.
  for (const r of state.shown) if (!next.includes(r)) delete r.colorSlot;
  const taken = new Set(next.map((r) => r.colorSlot).filter((c) => c != null));
  for (const r of next) {
    if (r.colorSlot != null) continue;
    let slot = 0;
    while (taken.has(slot)) slot++;
    r.colorSlot = slot;
    taken.add(slot);
  }
  state.shown = next;
  const ids = state.shown.map((r) => r.id).join(',');
  // The colour slots go into the address too, so that a reload keeps every run's colour.
  const slots = state.shown.map((r) => r.colorSlot).join(',');
  history.replaceState(null, '', state.shown.length > 1 ? `#runs=${encodeURIComponent(ids)}&colours=${slots}` : `#run=${encodeURIComponent(run.id)}`);
  requestDraw();
}

function removeShown(run) {
  const rest = state.shown.filter((r) => r !== run);
  delete run.colorSlot;
  if (rest.length) show(rest[0], rest.slice(1));
  else { state.shown = []; requestDraw(); }
}

//! Every error of a refused request next to its field (the server names them all at once).
function reportError(err, what) {
  if (err instanceof api.ApiError) settings.showErrors(err.errors);
  else settings.showError('', `${what}: ${err.message}`);
  requestDraw();
}

//! A button about to be disabled loses the focus to the page: hand it to Stop once that is enabled.
function keepFocusOnStop(button) {
  if (document.activeElement !== button) return () => {};
  return () => { if (!el.stop.disabled && (document.activeElement === document.body || document.activeElement === button)) el.stop.focus(); };
}

async function start(e) {
  e.preventDefault();
  const body = settings.body();
  if (!body) return;
  const refocus = keepFocusOnStop(el.start);
  el.start.disabled = true;
  try {
    const created = await api.startRun(body);
    const previous = current();
    const run = await loadRun(created.id);
    state.started.add(run);
    show(run, previous && el.overlayPrevious.checked ? [previous] : []);
    refreshRuns();
  } catch (err) {
    reportError(err, 'could not reach the server');
  } finally {
    renderRunPanel();
    refocus();
  }
}

//! POST /api/compare with the form's settings but no kind or box: one run per controller kind.
async function compare() {
  const body = settings.compareBody();
  if (!body) return;
  const refocus = keepFocusOnStop(el.compare);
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
    refocus();
  }
}

async function stop() {
  const targets = shownActive();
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
      show(run);    // "overlay" beside it adds a run; "overlay the previous run" is for Start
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

//! After a load or a reload: the shown runs (from the URL) that the server lists as running or
//! queued are this page's again, so that Start, Stop and Compare are set from the server, not from clicks.
async function adoptRunning() {
  if (!state.shown.length) return;
  let running = [];
  try {
    // The newest page holds every run still running or queued (runs are listed newest first).
    running = ((await api.listRuns()).runs ?? [])
      .filter((r) => r.status === 'running' || r.status === 'queued').map((r) => String(r.id));
  } catch { /* unreachable: the streams will say so */ }
  for (const run of state.shown) {
    if (running.includes(run.id)) state.started.add(run);
  }
  requestDraw();
}

// ---- past runs ------------------------------------------------------------------------------------

// A run's tuning mode never changes: read once from its detail when the summary lacks it.
const modes = new Map();
async function modeOf(r) {
  if (r.mode) return r.mode;
  const id = String(r.id);
  if (!modes.has(id)) {
    const known = state.runs.get(id);
    modes.set(id, known ? Promise.resolve(known.mode) : api.getRun(id).then((d) => d.config?.tuning?.mode ?? null, () => null));
  }
  return modes.get(id);
}

async function refreshRuns() {
  let list;
  const label = el.runsFilter.value.trim();
  try { list = (await api.listRuns(null, label ? { label } : {})).runs ?? []; } catch { return; }
  // A server without label filtering answers every run: the filter also holds here.
  if (label) list = list.filter((r) => r.label == null || String(r.label).includes(label));
  el.runs.replaceChildren(...(list.length ? list.map(runItem) : [emptyItem(label)]));
  renderRunPanel();
}

function emptyItem(label) {
  const li = document.createElement('li');
  li.className = 'empty';
  li.textContent = label ? `no run labelled "${label}"` : 'none yet';
  return li;
}

function runItem(r) {
  const li = document.createElement('li');
  li.dataset.runId = r.id;
  const created = r.created ? new Date(typeof r.created === 'number' && r.created < 1e12 ? r.created * 1000 : r.created) : null;
  const when = created && !Number.isNaN(created.getTime()) ? created.toLocaleTimeString() : '';
  const mse = Number.isFinite(r.mse) ? `MSE ${r.mse.toPrecision(4)}` : '';
  const rms = Number.isFinite(r.metrics?.rms_position) ? `RMS ${(r.metrics.rms_position * 100).toPrecision(3)} cm` : '';
  li.innerHTML = `<span><code></code> <span class="kind"></span> <span class="mode"></span> <b class="st"></b></span><span class="btns">
    <button type="button" data-action="open">open</button>
    <button type="button" data-action="overlay" title="overlay on the shown runs (at most ${MAX_RUNS} in all)">overlay</button></span>
    <span class="meta"></span>`;
  li.querySelector('code').textContent = r.id;
  li.querySelector('.kind').textContent = r.kind ?? '';
  li.querySelector('.st').textContent = r.status;
  li.querySelector('.meta').textContent = [r.label ? `“${r.label}”` : '', when, mse, rms].filter(Boolean).join(' · ');
  if (r.label) li.dataset.label = r.label;
  const mode = li.querySelector('.mode');
  modeOf(r).then((m) => { mode.textContent = m ?? ''; li.dataset.mode = m ?? ''; });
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
    // Named after the runs the figure draws (figure 8, swarm and weights may draw fewer).
    const ids = figures.drawnIds(id);
    download(figures.png(id), `cdnc-run-${ids.join('-') || 'preview'}-fig${id}.png`);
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
    // A route: the server's reference once it has answered, the points themselves until then.
    if (state.preview.config.trajectory.kind === 'waypoints') {
      const ref = pathEditor.reference;
      state.preview.desired = ref ?? { x: pathEditor.points.map((p) => p[0]), y: pathEditor.points.map((p) => p[1]) };
    }
  } catch {
    state.preview = null;
  }
  if (!state.shown.length) requestDraw();
}

// ---- start-up ---------------------------------------------------------------------------------

//! Choosing "waypoints" with no route yet starts from the server's example route and fields.
settings.inputs['trajectory.kind'].addEventListener('change', async () => {
  if (settings.values()['trajectory.kind'] !== 'waypoints') return;
  if (!pathEditor.points.length) {
    try {
      const config = await api.defaultConfig(null, { trajectory: 'waypoints' });
      settings.fillTrajectory(config.trajectory);
      pathEditor.setPoints(config.trajectory.points ?? [], config.trajectory.times ?? null);
    } catch { pathEditor.changed(); }
  } else pathEditor.schedulePreview();
});
// Speed, interpolation, closed, duration, robot or sample time change the route's reference too.
el.form.addEventListener('change', (e) => {
  if (pathEditor.active && e.target?.dataset?.field) pathEditor.schedulePreview();
});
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
el.runsFilter.addEventListener('change', refreshRuns);
const study = new StudyView($('[data-study]'), { settings, defaults: () => state.defaults });
$('[data-action="open-study"]').addEventListener('click', () => study.open());
$('[data-action="clear-compare"]').addEventListener('click', () => { if (current()) show(current()); });

// Read-only handle for the browser test and for poking around in the console.
window.cdnc = {
  get current() { return current(); },
  get compare() { return state.shown[1] ?? null; },
  get shown() { return [...state.shown]; },
  figures,
  pathEditor,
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
    pathEditor.loadExamples();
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
      const slots = (location.hash.match(/colours=([\d,]+)/)?.[1] ?? '').split(',').map(Number);
      // Slots from the address when they are a set of distinct valid slots, one a run.
      if (slots.length === runs.length && new Set(slots).size === slots.length && slots.every((c) => c >= 0 && c < MAX_RUNS)) {
        runs.forEach((r, i) => { r.colorSlot = slots[i]; });
      }
      show(runs[0], runs.slice(1));
    } catch (err) {
      settings.showError('', `runs ${ids.join(', ')}: ${err.message}`);
    }
  } else if (one) await open(decodeURIComponent(one[1]), false);
  await adoptRunning();
  document.body.dataset.ready = 'true';
})();
