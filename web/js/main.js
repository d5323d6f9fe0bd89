// The dashboard: creates the form, the figures, the scorecard, the side panel, the path editor and
// the study view, and wires them to the page's modules in page/ (state, drawing, run panel,
// buttons, downloads, past runs, address, errors). Events only update Run arrays; drawing happens
// on the next animation frame (at most once a frame).

import * as api from './api.js';
import { Figures } from './figures/figures.js';
import { SettingsForm } from './form.js';
import { Inspector } from './inspect.js';
import { PathEditor } from './paths.js';
import { Run } from './run.js';
import { showSession } from './signin.js';
import { Scorecard } from './scorecard.js';
import { StudyView } from './study.js';
import { checkedBody, mountControls } from './page/controls.js';
import { exposeDebugHandle } from './page/debug.js';
import { $, el } from './page/dom.js';
import { markShown, refreshRuns, setPastRunActions } from './page/past-runs.js';
import { mountDownloads, renderDownloads } from './page/downloads.js';
import { reportError, setErrorForm } from './page/errors.js';
import { renderRunPanel, renderShown } from './page/panel.js';
import { idsOf, readHash, writeHash } from './page/routing.js';
import { Timeline } from './timeline.js';
import { adoptRunning, open, openGroup, openMany, setRunHooks, show, showNone } from './page/runs.js';
import { requestDraw, setDraw } from './page/scheduler.js';
import { current, state } from './page/state.js';

const settings = new SettingsForm(el.form);
const figures = new Figures(document.querySelector('main.figures'));   // the study view has its own
const scorecard = new Scorecard($('[data-scorecard]'));
const inspector = new Inspector($('[data-inspect]'), figures.names);
//! On a phone, the strip of a pinned time covers the bottom of the screen: the tapped figure is
//! brought above it.
const phone = () => window.matchMedia('(max-width: 900px)').matches;
function keepAboveStrip(panel) {
  if (!panel || !phone()) return;
  requestAnimationFrame(() => {
    const strip = document.querySelector('[data-inspect]').getBoundingClientRect();
    const bar = document.querySelector('[data-timeline]').getBoundingClientRect();
    const top = bar.top <= 1 ? bar.bottom + 4 : 0;         // the timeline, stuck at the top
    const r = panel.getBoundingClientRect();
    const room = Math.min(window.innerHeight, strip.top) - 4;
    if (r.bottom > room) window.scrollBy({ top: Math.min(r.bottom - room, r.top - top), behavior: 'instant' });
    else if (r.top < top) window.scrollBy({ top: r.top - top, behavior: 'instant' });
  });
}
figures.onInspect = (x, axis, pinned, panel) => {
  if (pinned) keepAboveStrip(panel);
  // With the timeline shown, a click on a time moves the timeline there (everything follows).
  if (pinned && axis === 'time' && timeline.active) { timeline.pause(false); timeline.set(x, true); return; }
  inspector.pick(current(), x, axis, pinned);
  if (pinned) figures.setTime(axis === 'time' ? x : null);   // the pinned time stays drawn
  figures.showPrediction(state.shown, inspector.at);   // the pinned time while pinned
};
//! The time every view shows: the timeline's, else the pinned one, else none.
function markedTime() {
  if (state.time != null) return state.time;
  return inspector.pinned && inspector.at?.axis === 'time' ? inspector.at.x : null;
}
const timeline = new Timeline($('[data-timeline]'), {
  onTime: (t, { final }) => {
    state.time = t;
    if (t != null) inspector.pick(current(), t, 'time', true);
    else inspector.release();
    figures.setTime(markedTime());
    scorecard.setTime(t);
    figures.showPrediction(state.shown, inspector.at);
    if (final) writeHash(state.shown, { t, push: false });
  },
});
inspector.onRelease = () => {
  if (state.time != null) { state.time = null; timeline.time = null; timeline.render(); scorecard.setTime(null); writeHash(state.shown, { push: false }); }
  figures.setTime(null);
  figures.showPrediction(state.shown, null);
};
const pathEditor = new PathEditor(settings.pathRoot, {
  onChange: () => { updatePreview(); figures.items['4a'].u?.redraw(false, false); },
  onReference: () => updatePreview(),
});
settings.pathEditor = pathEditor;
// An example says how it is driven (Closed, speed, interpolation); a new route is driven whole.
pathEditor.onOptions = (options, how) => settings.setRouteOptions(options, how);
pathEditor.onWholeRoute = () => { settings.followRoute(); updatePreview(); pathEditor.schedulePreview(); };
$('[data-figure="4a"] [data-action="fit"]').addEventListener('click', () => {
  figures.items['4a'].describe.fit();
  requestDraw();
});
// A preview is of the form's route, robot and sample time (they shape the warnings).
pathEditor.shape = () => {
  if (!state.defaults) return {};
  const config = settings.draft(state.defaults);
  return { trajectory: config.trajectory, sample_time: config.sample_time, robot: config.robot };
};
pathEditor.setStatusElement($('[data-figure="4a"] [data-route-status]'));
pathEditor.attach(document.querySelector('[data-figure="4a"] .plot'), () => figures.items['4a'].u);
figures.setPathEditor(pathEditor);
const study = new StudyView($('[data-study]'), { settings, defaults: () => state.defaults, current,
  check: () => checkedBody(settings, { dryRun: true }) });
setErrorForm(settings);
settings.inputs['trajectory.kind'].addEventListener('change', () => pathEditor.renderStatus());

//! The run panel, the downloads, the key of the shown runs and the marks in the past-runs list.
function renderPage() {
  renderRunPanel();
  renderDownloads(current(), state.shown.length > 1);
  renderShown();
  markShown();
}

setDraw(() => {
  figures.update(state.shown.length ? state.shown : [state.preview]);
  scorecard.update(state.shown);
  timeline.update(state.shown);
  inspector.render(current());
  figures.showPrediction(state.shown, inspector.at);
  renderPage();
});
setPastRunActions({ open, openGroup, render: renderPage });
mountControls(settings, renderPage);
mountDownloads(figures, scorecard);

//! The empty run of the form's settings that the figures draw before any run.
function updatePreview() {
  if (!state.defaults) return;
  settings.syncDuration();
  try {
    state.preview = new Run('', settings.draft(state.defaults));
    // A route: the server's reference once it has answered, the points themselves until then.
    if (state.preview.config.trajectory.kind === 'waypoints') {
      const ref = pathEditor.reference;
      state.preview.desired = ref ?? { x: pathEditor.points.map((p) => p[0]), y: pathEditor.points.map((p) => p[1]) };
    }
  } catch {
    state.preview = null;   // A form that does not make a configuration yet has no path to preview; Start says why.
  }
  if (!state.shown.length) requestDraw();
}

// ---- the form -----------------------------------------------------------------------------------

//! Choosing "waypoints" with no route yet starts from the server's example route and fields.
settings.inputs['trajectory.kind'].addEventListener('change', async () => {
  if (settings.values()['trajectory.kind'] !== 'waypoints') return;
  if (!pathEditor.points.length) {
    try {
      const config = await api.defaultConfig(null, { trajectory: 'waypoints' });
      settings.fillTrajectory(config.trajectory);
      pathEditor.setPoints(config.trajectory.points ?? [], config.trajectory.times ?? null);
    } catch {
      pathEditor.changed();   // A server without an example route: the editor starts empty, for clicks or a CSV.
    }
  } else pathEditor.schedulePreview();
});
//! Picking a kind loads its mode and PSO defaults, so no valid pick leads to a refusal.
settings.inputs['controller.kind'].addEventListener('change', async () => {
  const kind = settings.kind;
  if (!settings.kindChanged) return;    // the same kind picked again: nothing to load
  try {
    const config = await api.defaultConfig(kind);
    if (settings.kind === kind) settings.applyKind(config);
  } catch { /* An older server has no per-kind defaults: the form keeps its values (MPC's mode is set offline). */ }
  updatePreview();
});
// Speed, interpolation, closed, duration, robot or sample time change the route's reference too.
el.form.addEventListener('change', (e) => {
  if (pathEditor.active && e.target?.dataset?.field) pathEditor.schedulePreview();
});
el.form.addEventListener('change', updatePreview);
el.form.addEventListener('input', updatePreview);
el.reset.addEventListener('click', async () => {
  if (!state.defaults) return;
  settings.clearErrors();
  let config = state.defaults;
  try {
    config = await api.defaultConfig(settings.kind);
  } catch { /* An older server has no per-kind defaults: the form takes the cdnc ones. */ }
  settings.fill(config);
  updatePreview();
});
el.refreshRuns.addEventListener('click', refreshRuns);

// ---- the address is the page ----------------------------------------------------------------------

//! A run opened alone (from the list or the address) puts its configuration in the form, its
//! route included, so that Start runs what is shown (the playback speed stays the user's).
function refill(run) {
  const c = run.config;
  if (!c?.trajectory) return;
  settings.fill(c, settings.inputs.realtime_factor.value);
  if (c.trajectory.kind === 'waypoints') pathEditor.setPoints(c.trajectory.points ?? [], c.trajectory.times ?? null);
  updatePreview();
}
setRunHooks({
  opened: refill,
  // Other runs shown: the timeline's time starts afresh unless the address brings one.
  shownChanged: () => { if (state.time != null) { state.time = null; timeline.time = null; scorecard.setTime(null); figures.setTime(null); } },
});

//! Shows what the address names: Back and Forward (history entries), a link, an edited address.
async function followAddress() {
  const view = readHash();
  const want = idsOf();
  if (want !== state.shown.map((r) => r.id).join(',')) {
    if (!want) showNone({ push: false });
    else if (view.ids) await openMany(view.ids, view.slots, { push: false });
    else await open(view.id, false, { push: false });
  }
  timeline.follow(view?.t ?? null);
}
window.addEventListener('hashchange', followAddress);
window.addEventListener('popstate', followAddress);
el.runsFilter.addEventListener('change', refreshRuns);
el.openStudy.addEventListener('click', () => study.open());
el.clearCompare.addEventListener('click', () => { if (current()) show(current()); });

// ---- start-up -----------------------------------------------------------------------------------

const handle = exposeDebugHandle({ figures, pathEditor, scorecard, study, timeline });

handle.ready = (async () => {
  showSession();   // the role and sign-out (a server with a token); read role: writes disabled
  api.health().then((h) => {
    el.health.textContent = `server ${h.version ?? ''} · ${h.status}`;
    el.health.className = 'health ok';
  }, () => {
    el.health.textContent = 'server unreachable';
    el.health.className = 'health bad';
  });
  try {
    // An older server without the catalogue offers the cdnc kind alone.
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
    reportError('load the default configuration', err);
  }
  requestDraw();
  await refreshRuns();
  await followAddress();
  await adoptRunning();
  document.body.dataset.ready = 'true';
})();
