// The run panel's buttons: Start (POST /api/runs with the form's settings), Compare controllers
// (POST /api/compare: one run per controller kind) and Stop (DELETE the shown runs this page owns).

import * as api from '../api.js';
import { el } from './dom.js';
import { reportError } from './errors.js';
import { refreshRuns } from './past-runs.js';
import { loadRun, show } from './runs.js';
import { requestDraw } from './scheduler.js';
import { current, shownActive, state } from './state.js';

//! A button about to be disabled loses the focus to the page: hand it to Stop once that is enabled.
function keepFocusOnStop(button) {
  if (document.activeElement !== button) return () => {};
  return () => { if (!el.stop.disabled && (document.activeElement === document.body || document.activeElement === button)) el.stop.focus({ preventScroll: true }); };
}

//! The body of Start (or, `perKind: false`, of Compare) once the form passes every check, else
//! null with every error beside its field in one round: the form's own (not a number) and the
//! server's ranges for the rest (a dry run, POST /api/paths/preview, validates the configuration
//! without running anything), so a negative mass is named together with a mistyped seed.
//! `dryRun`: the ranges are checked even when the form parses (the study, which does not send the
//! form to POST /api/runs, whose answer would name them).
export async function checkedBody(settings, { perKind = true, dryRun = false } = {}) {
  const { body, errors } = settings.collect({ perKind });
  if (!errors.length && !dryRun) return body;
  const rest = structuredClone(body);
  delete rest.realtime_factor;
  if (errors.some((e) => e.field.startsWith('pso.'))) { delete rest.pso?.lower; delete rest.pso?.upper; }
  try {
    await api.previewPath(rest);
  } catch (err) {
    if (err instanceof api.ApiError && err.status === 400) {
      for (const e of err.errors) if (!errors.some((x) => x.field === e.field)) errors.push(e);
    }
  }
  if (!errors.length) return body;
  settings.showErrors(errors);
  return null;
}

//! On a phone (one column) the figures are far below the form: after Start the view goes to the
//! run panel, the live figures right under it.
function toLiveFigures() {
  if (!window.matchMedia('(max-width: 900px)').matches) return;
  document.querySelector('section.run')?.scrollIntoView({ block: 'start', behavior: 'instant' });
}

//! Wires the buttons to the settings form `settings`; `render` redraws the run panel at once.
export function mountControls(settings, render) {
  async function start(e) {
    e.preventDefault();
    const body = await checkedBody(settings);
    if (!body) return;
    const refocus = keepFocusOnStop(el.start);
    el.start.disabled = true;
    try {
      const created = await api.startRun(body);
      const previous = current();
      const run = await loadRun(created.id);
      state.started.add(run);
      show(run, previous && el.overlayPrevious.checked ? [previous] : []);
      toLiveFigures();
      refreshRuns();
    } catch (err) {
      reportError('start the run', err);
    } finally {
      render();
      refocus();
    }
  }

  // The form's settings but no kind or box: each kind tunes in its own default box.
  async function compare() {
    const body = await checkedBody(settings, { perKind: false });
    if (!body) return;
    const refocus = keepFocusOnStop(el.compare);
    el.compare.disabled = true;
    el.start.disabled = true;
    try {
      const created = await api.startCompare(body);
      const runs = await Promise.all(created.runs.map((id) => loadRun(String(id))));
      for (const run of runs) state.started.add(run);
      show(runs[0], runs.slice(1));
      toLiveFigures();
      refreshRuns();
    } catch (err) {
      reportError('start the comparison', err);
    } finally {
      render();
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
        reportError(`stop run ${run.id}`, err);
      }
    }));
    requestDraw();
  }

  el.form.addEventListener('submit', start);
  el.compare.addEventListener('click', compare);
  el.stop.addEventListener('click', stop);
}
