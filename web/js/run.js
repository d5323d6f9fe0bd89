// One run as the page sees it: its config, the streamed samples in columnar arrays (one array per
// column, as uPlot wants them), the derived reference columns, the offline iterations, and the
// event cursor that makes a resumed stream neither duplicate nor lose events.

import { desiredPath, plannedSampleCount, referenceAt } from './reference.js';

export const COLUMNS = ['t', 'x', 'y', 'theta', 'v', 'omega', 'wheel_right', 'wheel_left', 'tau_right',
  'tau_left', 'x_ref', 'y_ref', 'theta_ref', 'e_x', 'e_y', 'e_theta', 'cost'];
export const DERIVED = ['v_r', 'omega_r', 'wheel_right_ref', 'wheel_left_ref'];
//! What the controller saw and what the motors applied (docs/plant.md): in a run's samples only
//! when its plant makes them differ; null where a sample has none.
export const PLANT_COLUMNS = ['x_meas', 'y_meas', 'theta_meas', 'v_meas', 'omega_meas', 'tau_right_applied', 'tau_left_applied'];
export const TERMINAL = new Set(['done', 'failed', 'cancelled', 'interrupted']);
//! A finished run whose settled RMS position error passes this has not tracked the path [m].
export const TRACKING_FAILED_RMS = 1.0;

//! Why a finished run failed to track, in one line with a docs link, or null when it tracked:
//! {reason: 'diverged' | 'off-path', text, href, linkText}.
export function failureNote(run) {
  if (!run || run.status !== 'done') return null;
  const rms = run.metrics?.rms_position;
  const diverged = run.outcome === 'diverged';
  if (!diverged && !(Number.isFinite(rms) && rms > TRACKING_FAILED_RMS)) return null;
  const what = diverged ? 'The robot\'s state stopped being finite (the run diverged)'
    : `The robot left the path (settled RMS position error ${(rms * 100).toPrecision(3)} cm, over ${TRACKING_FAILED_RMS} m)`;
  if (run.kind === 'cdnc' && run.mode === 'offline') {
    return { reason: diverged ? 'diverged' : 'off-path', href: '/docs/tuning.md', linkText: 'tuning guide',
      text: `${what}: the paper tunes the CDNC online, as the robot moves; one set of weights tuned offline on the nominal robot often does not hold. Try mode "online".` };
  }
  return { reason: diverged ? 'diverged' : 'off-path', href: '/docs/controllers.md', linkText: 'controllers guide',
    text: `${what}: the controller's weights or gains do not stabilise this configuration.` };
}

//! How a run's weights came about, in words: MPC is "default weights" or "weights tuned offline"
//! (it is never tuned online: a comparison online runs it with its default weights); the other
//! kinds are "tuned online" (the swarm re-tunes as the robot moves) or "tuned offline".
export function tuningLabel(kind, mode) {
  if (kind === 'mpc') return mode === 'offline' ? 'weights tuned offline' : 'default weights';
  return mode === 'offline' ? 'tuned offline' : 'tuned online';
}

//! pagmo's optimisers by their usual names (tuning.optimizer, docs/tuning.md).
export const OPTIMIZER_LABEL = { pso: 'PSO', cmaes: 'CMA-ES', xnes: 'xNES', sade: 'SaDE' };

//! What searched `run`'s weights, in the words of the swarm views (figure, caption, side panel):
//! the paper's swarm (tuning.optimizer pso, the default: the words as they always were), or a
//! pagmo optimiser's population, whose best is the incumbent and whose steps are generations.
export function searchWords(run) {
  const optimizer = run?.config?.tuning?.optimizer ?? 'pso';
  const name = OPTIMIZER_LABEL[optimizer];
  if (optimizer === 'pso' || !name) {
    return { optimizer: 'pso', title: 'Swarm · fitness of the personal bests and diversity', members: 'personal bests',
      best: 'global best', step: 'PSO iteration', state: 'swarm' };
  }
  return { optimizer, title: `Population (${name}) · fitness of the incumbent and the population, and diversity`,
    members: 'population', best: 'incumbent', step: `${name} generation`, state: `${name} population` };
}

//! Why the swarm and weights figures have nothing to draw for `run`, or null when they do (or may yet).
export function noSwarmReason(run) {
  if (!run?.id || run.swarm.x.length) return null;
  if (run.kind === 'mpc' && run.mode !== 'offline') {
    return `Run ${run.id} is MPC with its default weights: nothing was tuned, so there is no swarm and no changing weights to draw. `
      + 'Its solver\'s plan at each sample is drawn on figure 4a when you pick a time.';
  }
  if (run.finished) return `Run ${run.id} recorded no swarm (${run.status === 'done' ? 'a run stored before swarms were recorded' : `it is ${run.status}`}).`;
  return null;
}

//! The index of `run`'s sample at time t [s] (its last one past its end), or -1 without samples.
export function sampleAt(run, t) {
  const n = run?.sampleCount ?? 0;
  if (!n) return -1;
  const ts = run.config?.sample_time ?? (n > 1 ? run.cols.t[1] - run.cols.t[0] : 0.01);
  return Math.max(0, Math.min(n - 1, Math.round((t - (run.cols.t[0] ?? 0)) / ts)));
}

//! Index of the value of the ascending `xs` within `tol` of x, or -1.
function nearestIndex(xs, x, tol) {
  let lo = 0, hi = xs.length - 1;
  while (lo < hi) {
    const mid = (lo + hi) >> 1;
    if (xs[mid] < x - tol) lo = mid + 1; else hi = mid;
  }
  return xs.length && Math.abs(xs[lo] - x) <= tol ? lo : -1;
}

//! Whether the run's sensor was noisy (a sensing σ above 0): fig. 4a then draws what it measured.
export function noisySensing(run) {
  const s = run?.config?.plant?.sensing ?? {};
  return ['position_noise', 'heading_noise', 'velocity_noise'].some((k) => s[k] > 0);
}

export class Run {
  constructor(id, config) {
    this.id = id;
    this.config = config;
    this.cols = Object.fromEntries([...COLUMNS, ...DERIVED, ...PLANT_COLUMNS].map((c) => [c, []]));
    this.iter = { iteration: [], best_mse: [] };
    // The swarm series (SSE `swarm`): x is t [s] online, the PSO iteration offline.
    this.swarm = { x: [], best: [], mean: [], worst: [], diversity: [], weights: [] };
    // Each sample's predicted path (issue 20): kind mpc's plan, or an online run's prediction —
    // t [s] ascending, path [[x, y] [m] × horizon].
    this.plans = { t: [], path: [], objective: [] };
    this.desired = desiredPath(config);
    this.expected = plannedSampleCount(config);   // samples the run will have: N = round(duration / Ts)
    this.lastEventId = 0;      // highest event id applied; events at or below it are replays
    this.gaps = 0;             // ids skipped by the server (should stay 0)
    this.duplicates = 0;       // events dropped because already applied
    this.connects = 0;         // event streams opened (EventSource's own reconnects not counted)
    this.status = 'queued';
    this.progress = 0;
    this.mse = null;
    this.metrics = null;       // the scorecard, from `done` or GET /api/runs/{id}
    this.kind = config?.controller?.kind ?? 'cdnc';
    this.group = null;         // compare group id, or null
    this.error = null;
    this.outcome = null;       // 'completed' | 'cancelled' | 'diverged', from GET /api/runs/{id}
    this.version = 0;          // bumped on every change; figures redraw when it moves
  }

  get mode() { return this.config?.tuning?.mode ?? 'online'; }
  //! Samples received so far.
  get sampleCount() { return this.cols.t.length; }
  //! The same number under its old name: the browser tests and the console read
  //! `window.cdnc.current.length`; the page's own code says `sampleCount`.
  get length() { return this.sampleCount; }
  get finished() { return TERMINAL.has(this.status); }

  //! Takes what GET /api/runs/{id} (or a runs-list entry) says about the run. With
  //! `finalStatus` false a final status is left to the run's event stream, whose `done` comes
  //! after every sample: a short run is often over before its first event arrives, and showing
  //! "done" then would show a finished run with empty figures.
  absorb(info, { finalStatus = true } = {}) {
    if (!info) return;
    if (info.status && !this.finished && (finalStatus || !TERMINAL.has(info.status))) this.status = info.status;
    if (Number.isFinite(info.mse)) this.mse = info.mse;
    if (info.metrics) this.metrics = info.metrics;
    if (info.kind) this.kind = info.kind;
    if (info.group !== undefined) this.group = info.group;
    if (info.error) this.error = info.error;
    if (info.outcome) this.outcome = info.outcome;
    this.version++;
  }

  //! Applies one SSE event; returns false if it was a duplicate (id already seen).
  apply(id, type, data) {
    if (Number.isFinite(id) && id > 0) {
      if (id <= this.lastEventId) { this.duplicates++; return false; }
      if (id > this.lastEventId + 1) this.gaps += id - this.lastEventId - 1;
      this.lastEventId = id;
    }
    if (type === 'sample') this.addSample(data);
    else if (type === 'iteration') {
      this.iter.iteration.push(data.iteration);
      this.iter.best_mse.push(data.best_mse);
    } else if (type === 'swarm') {
      const w = this.swarm;
      w.x.push(this.mode === 'offline' ? data.iteration : data.t);
      w.best.push(data.best_fitness);
      w.mean.push(data.mean_fitness);
      w.worst.push(data.worst_fitness);
      w.diversity.push(data.diversity);
      w.weights.push(Array.isArray(data.best_weights) ? data.best_weights : []);
    } else if (type === 'plan' || type === 'prediction') {
      this.addPlan(data.t, data.path, data.objective);
    } else if (type === 'status') {
      if (data.status) this.status = data.status;
      if (Number.isFinite(data.progress)) this.progress = data.progress;
      if (data.error) this.error = data.error;
    } else if (type === 'done') {
      if (data.status) this.status = data.status;
      if (data.mse !== undefined) this.mse = data.mse;
      if (data.metrics) this.metrics = data.metrics;
      if (data.error) this.error = data.error;
      if (this.status === 'done') this.progress = 1;
    }
    this.version++;
    return true;
  }

  addSample(row) {
    const c = this.cols;
    for (const name of COLUMNS) c[name].push(Number.isFinite(row[name]) ? row[name] : null);
    for (const name of PLANT_COLUMNS) c[name].push(Number.isFinite(row[name]) ? row[name] : null);
    const k = c.t.length - 1;
    const ref = referenceAt(this.config, row, null);
    for (const name of DERIVED) c[name].push(ref ? ref[name] : null);
    // A path without a formula here gets sample k−1's reference once sample k is known.
    if (!ref && k > 0 && c.v_r[k - 1] === null) {
      const prev = Object.fromEntries(COLUMNS.map((n) => [n, c[n][k - 1]]));
      const late = referenceAt(this.config, prev, row);
      if (late) for (const name of DERIVED) c[name][k - 1] = late[name];
    }
  }

  addPlan(t, path, objective = null) {
    if (!Number.isFinite(t) || !Array.isArray(path)) return;
    const p = this.plans;
    if (p.t.length && t <= p.t[p.t.length - 1]) return;   // out of order or repeated: keep the first
    p.t.push(t);
    p.path.push(path);
    p.objective.push(Number.isFinite(objective) ? objective : null);
  }

  //! Fills the plans from a result document (GET /api/runs/{id}/result) when the event stream
  //! had none: `plans` (kind mpc) carry their t, `predictions` are one a sample, in order.
  absorbResult(doc) {
    if (!doc || this.plans.t.length) return;
    if (Array.isArray(doc.plans)) for (const p of doc.plans) this.addPlan(p.t, p.path, p.objective);
    else if (Array.isArray(doc.predictions)) {
      const t = doc.samples?.t ?? this.cols.t;
      doc.predictions.forEach((path, k) => this.addPlan(t[k], path));
    }
    this.version++;
  }

  //! The predicted path of the sample at time t: {t, path, index} (the sample's index in cols),
  //! or null when the run has none within half a sample of t.
  planAt(t) {
    const p = this.plans;
    if (!p.t.length || !Number.isFinite(t)) return null;
    const half = 0.5 * (this.config?.sample_time ?? 0.01);
    let lo = 0, hi = p.t.length - 1;
    while (lo < hi) {
      const mid = (lo + hi) >> 1;
      if (p.t[mid] < t - half) lo = mid + 1; else hi = mid;
    }
    if (Math.abs(p.t[lo] - t) > half) return null;
    const index = nearestIndex(this.cols.t, p.t[lo], half);
    return { t: p.t[lo], path: p.path[lo], index };
  }

  //! Index of the swarm record for time t (online) or iteration t (offline): the last at or
  //! before it; -1 if none.
  swarmIndexAt(t) {
    const x = this.swarm.x;
    let lo = 0, hi = x.length - 1, found = -1;
    while (lo <= hi) {
      const mid = (lo + hi) >> 1;
      if (x[mid] <= t + 1e-9) { found = mid; lo = mid + 1; } else hi = mid - 1;
    }
    return found;
  }

  //! Fraction done for the progress bar: the server's figure, or samples received when larger.
  displayProgress() {
    if (this.status === 'done') return 1;
    const bySamples = this.mode === 'online' && this.expected > 0 ? this.sampleCount / this.expected : 0;
    return Math.max(this.progress || 0, Math.min(1, bySamples));
  }
}
