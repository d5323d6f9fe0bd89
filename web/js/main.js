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
import { mountControls } from './page/controls.js';
import { exposeDebugHandle } from './page/debug.js';
import { $, el } from './page/dom.js';
import { markShown, refreshRuns, setPastRunActions } from './page/past-runs.js';
import { mountDownloads, renderDownloads } from './page/downloads.js';
import { reportError, setErrorForm } from './page/errors.js';
import { renderRunPanel, renderShown } from './page/panel.js';
import { readHash } from './page/routing.js';
import { adoptRunning, open, openGroup, openMany, show } from './page/runs.js';
import { requestDraw, setDraw } from './page/scheduler.js';
import { current, state } from './page/state.js';

const settings = new SettingsForm(el.form);
const figures = new Figures(document.querySelector('main.figures'));   // the study view has its own
const scorecard = new Scorecard($('[data-scorecard]'));
const inspector = new Inspector($('[data-inspect]'), figures.names);
figures.onInspect = (x, axis, pinned) => {
  inspector.pick(current(), x, axis, pinned);
  figures.showPrediction(current(), inspector.at);   // the pinned time while pinned
};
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
const study = new StudyView($('[data-study]'), { settings, defaults: () => state.defaults });
setErrorForm(settings);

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
  inspector.render(current());
  figures.showPrediction(current(), inspector.at);
  renderPage();
});
setPastRunActions({ open, openGroup, render: renderPage });
mountControls(settings, renderPage);
mountDownloads(figures, scorecard);

//! The empty run of the form's settings that the figures draw before any run.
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
el.runsFilter.addEventListener('change', refreshRuns);
el.openStudy.addEventListener('click', () => study.open());
el.clearCompare.addEventListener('click', () => { if (current()) show(current()); });

// ---- start-up -----------------------------------------------------------------------------------

const handle = exposeDebugHandle({ figures, pathEditor, scorecard, study });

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
    reportError('could not load the default configuration', err);
  }
  requestDraw();
  await refreshRuns();
  const view = readHash();
  if (view?.ids) await openMany(view.ids, view.slots);
  else if (view?.id) await open(view.id, false);
  await adoptRunning();
  document.body.dataset.ready = 'true';
})();
