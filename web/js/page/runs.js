// The runs the page shows: a Run for an id (with the config the server uses), its event stream
// followed to the end, what is shown and in which colours, and opening a run or a compare group.
//
// Up to MAX_RUNS runs are shown at once (`state.shown`): the first is the current run (the run
// panel, Stop, the downloads), the others are overlays. "Compare controllers" shows the runs of
// one compare group; "overlay" in the past-runs list adds any run.

import * as api from '../api.js';
import { MAX_RUNS } from '../figures/colors.js';
import { Run } from '../run.js';
import { RunStream } from '../stream.js';
import { reportError } from './errors.js';
import { refreshRuns } from './past-runs.js';
import { writeHash } from './routing.js';
import { requestDraw } from './scheduler.js';
import { setShown, state } from './state.js';

//! Follows `run`'s event stream (once per run) until its `done`.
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
  } catch { /* The run may have been dropped from the server's history: its stream said all there is. */ }
  // A stream without plan or prediction events (a run stored before they were recorded as
  // events): the result document holds them.
  if (!run.plans.t.length && run.status === 'done' && (run.kind === 'mpc' || run.mode === 'online')) {
    try { run.absorbResult(await api.getResult(run.id)); } catch { /* A run without a result document has no plans to draw. */ }
  }
  requestDraw();
  refreshRuns();
}

//! A Run for an id, with the config the server actually uses (defaults merged in).
export async function loadRun(id) {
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
  } catch { /* The path is still drawn, sample by sample, from the x_ref, y_ref that come with the run. */ }
}

// What opening a run alone does besides showing it: main.js refills the form with its configuration.
let hooks = { opened: () => {}, shownChanged: () => {} };
//! Sets `opened(run)` (a run opened alone, from the list or the address) and `shownChanged()`.
export function setRunHooks(next) { hooks = { ...hooks, ...next }; }

//! Shows `run` as the current run, with `overlays` after it (at most MAX_RUNS in all), and puts
//! them in the address (a new history entry unless `push` is false: the address already says it).
export function show(run, overlays = [], { push = true } = {}) {
  setShown(run, overlays);
  hooks.shownChanged();
  writeHash(state.shown, { push, t: state.time ?? null });
  requestDraw();
}

//! Shows no run (the form's preview), as an address without a run asks.
export function showNone({ push = true } = {}) {
  for (const r of state.shown) delete r.colorSlot;
  state.shown = [];
  hooks.shownChanged();
  writeHash([], { push });
  requestDraw();
}

//! Stops showing `run` (the key's "remove"); the next one becomes current.
export function removeShown(run) {
  const rest = state.shown.filter((r) => r !== run);
  delete run.colorSlot;
  if (rest.length) show(rest[0], rest.slice(1));
  else showNone();
}

//! Shows run `id` alone (and refills the form with its configuration), or as an overlay on the
//! shown runs.
export async function open(id, asOverlay, { push = true } = {}) {
  try {
    const run = await loadRun(id);
    if (asOverlay) {
      if (!state.shown.length) show(run, [], { push });
      else if (!state.shown.includes(run) && state.shown.length < MAX_RUNS) show(state.shown[0], [...state.shown.slice(1), run], { push });
    } else {
      show(run, [], { push });    // "overlay" beside it adds a run; "overlay the previous run" is for Start
      hooks.opened(run);
    }
  } catch (err) {
    reportError(`run ${id}`, err);
  }
}

//! Shows every run of a compare group together.
export async function openGroup(group) {
  try {
    const list = (await api.listRuns(group)).runs ?? [];
    const ids = list.map((r) => String(r.id)).sort((a, b) => Number(a) - Number(b));
    const runs = await Promise.all(ids.slice(0, MAX_RUNS).map(loadRun));
    if (runs.length) show(runs[0], runs.slice(1));
  } catch (err) {
    reportError(`group ${group}`, err);
  }
}

//! Shows the runs `ids` together, in colour slots `slots` when given (the address's view).
export async function openMany(ids, slots, { push = true } = {}) {
  try {
    const runs = await Promise.all(ids.map(loadRun));
    if (slots) {
      for (const r of state.shown) if (!runs.includes(r)) delete r.colorSlot;
      runs.forEach((r, i) => { r.colorSlot = slots[i]; });
    }
    show(runs[0], runs.slice(1), { push });
  } catch (err) {
    reportError(`runs ${ids.join(', ')}`, err);
  }
}

//! After a load or a reload: the shown runs (from the address) that the server lists as running
//! or queued are this page's again, so that Start, Stop and Compare are set from the server, not
//! from clicks.
export async function adoptRunning() {
  if (!state.shown.length) return;
  let running = [];
  try {
    // The newest page holds every run still running or queued (runs are listed newest first).
    running = ((await api.listRuns()).runs ?? [])
      .filter((r) => r.status === 'running' || r.status === 'queued').map((r) => String(r.id));
  } catch { /* Then no run is adopted: an unreachable server is shown by the health line and the streams. */ }
  for (const run of state.shown) {
    if (running.includes(run.id)) state.started.add(run);
  }
  requestDraw();
}
