// The study view: a robustness study (Monte Carlo over the robot, the start and the disturbance)
// of the form's configuration and the last finished run of its kind, drawn live as the trials
// arrive over /api/studies/{id}/events: a histogram of a metric with its failure limit, the
// metric against a varied field, and the x–y paths of the first 100 trials over the reference.
// Events only fill arrays; drawing happens on the next animation frame.
//
// What a trial runs follows the run it is prefilled from. An online-tuned run's weights change at
// every sample (the swarm re-tunes as the robot moves): no one sample's weights are its
// controller, so every trial tunes afresh online (`tune: true`).
// An offline-tuned run (or none: a baseline's textbook gains) has one set of weights: every trial
// simulates those.

import uPlot from '../vendor/uPlot.esm.js';
import * as api from './api.js';
import { desiredPath } from './reference.js';

export const STUDY_METRICS = ['rms_position', 'max_position', 'mse', 'rms_heading', 'iae_position', 'effort',
  'saturated', 'wheel_limited'];
const MAX_PATHS = 100;
const BINS = 24;
const PASS = '#1f6fb4';
const FAIL = '#c0392b';
const REF = '#e8710a';

const round = (v, digits = 4) => Number(v.toPrecision(digits));

//! Trials of a study that re-tunes online in every trial: about 30 s on this 2-core machine
//! (measured on the merged build through the API: 200 trials in 23 s with other builds running,
//! load 3.7; 100 in 5–11 s, or 33 s under a heavier load). A default online tuning is about
//! 0.1 s of CPU per 120 s of robot time, and the trials run side by side.
export const TUNED_TRIALS = 200;
//! Trials of a study of fixed weights (one simulation each: milliseconds).
export const FIXED_TRIALS = 200;

//! Units of the metrics and of the fields a default study varies, for the axes.
const UNITS = { rms_position: 'm', max_position: 'm', mse: '1', rms_heading: 'rad', iae_position: 'm·s',
  effort: 'N²·m²', saturated: 'fraction', wheel_limited: 'fraction', 'robot.mass': 'kg', 'robot.inertia': 'kg·m²',
  'initial_pose.x': 'm', 'initial_pose.y': 'm', 'initial_pose.theta': 'rad', 'disturbance.amplitude': 'm/s, rad/s',
  'disturbance.frequency': 'rad/s', 'robot.wheel_radius': 'm', 'robot.track_width': 'm' };
const withUnit = (name) => (UNITS[name] ? `${name} [${UNITS[name]}]` : name);

//! The default study of a configuration: mass and inertia ±30 %, start ±0.3 m and ±0.5 rad,
//! disturbance amplitude 0–0.05. With `tune`, every trial tunes afresh (TUNED_TRIALS, no weights);
//! else FIXED_TRIALS simulate `weights` if known (a baseline without them takes its textbook
//! gains on the server).
export function defaultStudy(config, weights, { tune = false } = {}) {
  const base = structuredClone(config);
  delete base.realtime_factor;
  // The PSO box is per kind and the draft may hold another kind's: the server fills in the
  // study kind's own (it matters only with "tune": true).
  if (base.pso) { delete base.pso.lower; delete base.pso.upper; }
  if (weights && !tune) base.weights = weights;
  const { mass, inertia } = config.robot;
  const { x, y, theta } = config.initial_pose;
  return {
    base,
    trials: tune ? TUNED_TRIALS : FIXED_TRIALS,
    seed: 1,
    ...(tune ? { tune: true } : {}),
    variations: [
      { field: 'robot.mass', uniform: [round(mass * 0.7), round(mass * 1.3)] },
      { field: 'robot.inertia', uniform: [round(inertia * 0.7), round(inertia * 1.3)] },
      { field: 'initial_pose.x', uniform: [round(x - 0.3), round(x + 0.3)] },
      { field: 'initial_pose.y', uniform: [round(y - 0.3), round(y + 0.3)] },
      { field: 'initial_pose.theta', uniform: [round(theta - 0.5), round(theta + 0.5)] },
      { field: 'disturbance.amplitude', uniform: [0, 0.05] },
    ],
    failure: { rms_position: 0.1 },
  };
}

//! Counts of `values` in BINS equal bins over [lo, hi] (widened to hold `limit`), and of those
//! whose `failed[i]` is true: the failed part of each bar.
export function histogram(values, limit, failed = []) {
  if (!values.length) return { centers: [], counts: [], failedCounts: [], width: 1 };
  let lo = Math.min(...values), hi = Math.max(...values);
  if (Number.isFinite(limit)) { lo = Math.min(lo, limit); hi = Math.max(hi, limit); }
  if (hi === lo) { lo -= 0.5; hi += 0.5; }
  const width = (hi - lo) / BINS;
  const counts = new Array(BINS).fill(0);
  const failedCounts = new Array(BINS).fill(0);
  values.forEach((v, i) => {
    const bin = Math.min(BINS - 1, Math.floor((v - lo) / width));
    counts[bin]++;
    if (failed[i]) failedCounts[bin]++;
  });
  return { centers: counts.map((_, i) => lo + (i + 0.5) * width), counts, failedCounts, width, lo, hi };
}

function limitHook(view) {
  return (u) => {
    const limit = view.limit();
    if (!Number.isFinite(limit)) return;
    const x = u.valToPos(limit, 'x', true);
    const { ctx } = u;
    ctx.save();
    ctx.strokeStyle = FAIL;
    ctx.lineWidth = 2 * uPlot.pxRatio;
    ctx.setLineDash([6 * uPlot.pxRatio, 4 * uPlot.pxRatio]);
    ctx.beginPath();
    ctx.moveTo(x, u.bbox.top);
    ctx.lineTo(x, u.bbox.top + u.bbox.height);
    ctx.stroke();
    // The label stays inside the plot, on the side of the line with room for it (never over an axis).
    const dpr = uPlot.pxRatio;
    ctx.font = `${11 * dpr}px sans-serif`;
    // uPlot leaves its axis labels' alignment set (often 'right' or 'center'): the label and its
    // white box must start at tx, or the text slides over its own line.
    ctx.textAlign = 'left';
    ctx.textBaseline = 'alphabetic';
    const text = 'failure limit';
    const w = ctx.measureText(text).width;
    const right = u.bbox.left + u.bbox.width;
    const tx = x + 4 * dpr + w <= right ? x + 4 * dpr : Math.max(u.bbox.left + 2 * dpr, x - 4 * dpr - w);
    ctx.setLineDash([]);
    ctx.fillStyle = 'rgba(255,255,255,0.85)';
    ctx.fillRect(tx - 2 * dpr, u.bbox.top + 2 * dpr, w + 4 * dpr, 14 * dpr);
    ctx.fillStyle = FAIL;
    ctx.fillText(text, tx, u.bbox.top + 13 * dpr);
    ctx.restore();
    // Where the line and the label are (canvas px), for the tests.
    const panel = u.root.closest('[data-figure]');
    if (panel) { panel.dataset.limitX = String(x); panel.dataset.limitLabel = `${tx},${tx + w},${u.bbox.top}`; }
  };
}

export class StudyView {
  constructor(root, { settings, defaults, current, check }) {
    this.root = root;
    this.settings = settings;
    this.defaults = defaults;     // () => the server's default configuration
    this.current = current;       // () => the run on screen (the current run), or null
    this.check = check;           // async () => the form's body once it passes Start's checks, else null
    this.el = {
      doc: root.querySelector('[data-study-doc]'),
      start: root.querySelector('[data-action="start-study"]'),
      stop: root.querySelector('[data-action="stop-study"]'),
      status: root.querySelector('[data-study-status]'),
      error: root.querySelector('[data-study-error]'),
      metric: root.querySelector('[data-study-metric]'),
      field: root.querySelector('[data-study-field]'),
      summary: root.querySelector('[data-study-summary]'),
      mode: root.querySelector('[data-study-mode]'),
    };
    this.ready = false;           // the document is prefilled: Start may be pressed
    for (const m of STUDY_METRICS) this.el.metric.add(new Option(m, m));
    this.trials = [];
    this.paths = [];
    this.study = null;
    this.id = null;
    this.source = null;
    this.framePending = false;
    this.charts = {};
    this.el.start.addEventListener('click', () => this.start());
    this.el.stop.addEventListener('click', () => this.stop());
    this.el.metric.addEventListener('change', () => this.requestDraw());
    this.el.field.addEventListener('change', () => this.requestDraw());
  }

  //! Reveals the view, prefilled from the run on screen (by its id) or, with no done run on
  //! screen, from the form, checked as Start checks it. Returns false when the form is refused
  //! (its errors are then beside its fields, and the view stays closed).
  async open() {
    if (!this.id) {
      const plan = await this.plan();
      if (!plan) return false;
      this.root.hidden = false;
      this.root.scrollIntoView({ block: 'start' });
      this.ready = false;
      this.requestDraw();
      this.el.status.textContent = 'preparing the study document…';
      await this.prefill(plan);
      this.ready = true;
    } else {
      this.root.hidden = false;
      this.root.scrollIntoView({ block: 'start' });
    }
    this.requestDraw();
    return true;
  }

  //! What the study is of: {run} (the done run on screen, its detail) or {config} (the form's,
  //! once it passes Start's checks), or null when the form is refused.
  async plan() {
    const shown = this.current?.();
    if (shown?.id && shown.status === 'done') {
      try { return { run: await api.getRun(shown.id) }; } catch { /* Gone from the server: the form stands in. */ }
    }
    const body = await this.check();
    if (!body) return null;
    const config = this.settings.draft(this.defaults());
    return { config, unfinished: shown?.id && !shown.finished ? shown : null };
  }

  //! Fills the document, and says in one line what every trial will run. A run on screen is
  //! studied by its id (`"run": ID`: the server takes its configuration and weights); a run
  //! tuned online is re-tuned in every trial (`tune: true`).
  async prefill({ run, config, unfinished }) {
    let study;
    if (run) {
      const kind = run.kind ?? run.config?.controller?.kind ?? 'cdnc';
      const tune = kind !== 'mpc' && run.config?.tuning?.mode === 'online';
      study = defaultStudy(run.config, null, { tune });
      delete study.base;
      study = { run: String(run.id), ...study };
    } else {
      const kind = config.controller?.kind ?? 'cdnc';
      const tune = kind !== 'mpc' && (config.tuning?.mode === 'online' || kind === 'cdnc');
      study = defaultStudy(config, null, { tune });
    }
    this.el.doc.value = JSON.stringify(study, null, 1);
    this.setFields(study);
    this.describe(study, run ?? null, unfinished);
    this.el.error.textContent = '';
  }

  //! The one line that says what every trial runs.
  describe(study, source, unfinished = null) {
    const kind = source?.kind ?? study.base?.controller?.kind ?? 'cdnc';
    const mode = (source?.config ?? study.base)?.tuning?.mode;
    const of = source ? `Run ${source.id} on screen (${kind}), by its id: its configuration and weights.`
      : `The form's settings (${kind}, no done run on screen${unfinished ? `: run ${unfinished.id} is still ${unfinished.status}` : ''}).`;
    const what = study.tune
      ? `Every trial re-tunes the ${kind} ${mode === 'offline' ? 'offline' : 'online'}, as ${source ? 'the run was tuned' : 'the form says'} ("tune": true)`
      : source ? `Every trial runs its fixed weights${kind === 'mpc' && mode !== 'offline' ? ' (MPC\'s default weights)' : mode === 'offline' ? ' (tuned offline)' : ''}`
        : kind === 'mpc' ? 'Every trial runs MPC with its default weights' : 'Every trial runs the controller\'s textbook gains';
    this.el.mode.textContent = `${of} ${what}: ${study.trials} trials.`;
    this.el.mode.dataset.mode = study.tune ? 'tune' : 'fixed';
    this.el.mode.dataset.source = source ? String(source.id) : 'form';
  }

  setFields(study) {
    const fields = (study.variations ?? []).map((v) => v.field);
    const keep = this.el.field.value;
    this.el.field.replaceChildren(...fields.map((f) => new Option(f, f)));
    if (fields.includes(keep)) this.el.field.value = keep;
  }

  limit() {
    const value = this.study?.failure?.[this.el.metric.value];
    return typeof value === 'number' ? value : NaN;
  }

  async start() {
    // The button is disabled while preparing; a click that gets here anyway is answered.
    if (!this.ready) { this.el.error.textContent = 'the study document is still being prepared: a moment'; return; }
    if (this.starting) { this.el.error.textContent = 'the study is being started'; return; }
    let study;
    try {
      study = JSON.parse(this.el.doc.value);
    } catch (err) {
      this.el.error.textContent = `not JSON: ${err.message}`;
      return;
    }
    this.el.error.textContent = '';
    this.el.start.disabled = true;
    this.starting = true;
    this.el.status.textContent = 'starting the study…';
    try {
      const created = await api.startStudy(study);
      this.source?.close();
      this.source = null;
      this.finished = false;
      this.lastId = 0;
      this.study = study;
      this.id = created.id;
      this.trials = [];
      this.paths = [];
      this.total = study.trials ?? 100;
      this.status = created.status;
      this.failed = 0;
      this.summary = null;
      this.setFields(study);
      this.reference = study.base ? desiredPath(this.settings.draft(this.defaults())) : this.current?.()?.desired ?? null;
      try {
        // The configuration the server uses (a partial base merged over the defaults).
        const detail = await api.getStudy(this.id);
        this.reference = desiredPath(detail.base);
      } catch { /* Without the server's merged configuration the form's path stands in as the reference. */ }
      this.follow();
    } catch (err) {
      // Every invalid field, one a line.
      const errors = err.errors ?? [{ field: err.field, message: err.message }];
      this.el.error.replaceChildren(...errors.map((e) => {
        const line = document.createElement('div');
        line.textContent = e.field && !e.message.includes(e.field) ? `${e.field}: ${e.message}` : e.message;
        return line;
      }));
      this.el.start.disabled = false;
    } finally {
      this.starting = false;
    }
    this.requestDraw();
  }

  //! Follows the study's events. EventSource reconnects by itself with Last-Event-ID; if the
  //! browser gives up (CLOSED), a fresh stream asks for the events after our cursor. Ids already
  //! seen are skipped, so nothing is counted twice.
  follow() {
    const url = api.studyEventsUrl(this.id);
    const es = new EventSource(this.lastId > 0 ? `${url}?last_event_id=${this.lastId}` : url);
    this.source = es;
    const id = this.id;
    es.onerror = () => {
      if (es !== this.source || es.readyState !== EventSource.CLOSED || this.id !== id) return;
      setTimeout(() => { if (es === this.source && !this.finished) this.follow(); }, 1500);
    };
    const handle = (type) => (e) => {
      const id = Number.parseInt(e.lastEventId, 10);
      if (id <= this.lastId) return;
      this.lastId = id;
      const data = JSON.parse(e.data);
      if (type === 'trial') {
        this.trials.push(data);
        if (data.path && this.paths.length < MAX_PATHS) this.paths.push({ failed: data.failed, path: data.path });
        if (data.failed) this.failed++;
      } else {
        this.status = data.status;
        if (type === 'done') {
          es.close();
          this.finished = true;
          this.finish();
        }
      }
      this.requestDraw();
    };
    for (const type of ['trial', 'status', 'done']) es.addEventListener(type, handle(type));
  }

  async finish() {
    try { this.summary = (await api.getStudy(this.id)).summary; } catch { /* A study dropped from the server's history has no summary to show. */ }
    this.requestDraw();
  }

  async stop() {
    if (!this.id) return;
    try { await api.cancelStudy(this.id); } catch (err) { this.el.error.textContent = err.message; }
  }

  requestDraw() {
    if (this.framePending) return;
    this.framePending = true;
    requestAnimationFrame(() => {
      this.framePending = false;
      this.draw();
    });
  }

  draw() {
    const running = this.id && !['done', 'cancelled', 'failed', 'interrupted'].includes(this.status);
    this.el.start.disabled = !!running || !this.ready || !!this.starting;
    this.el.stop.disabled = !running;
    const percent = this.total ? Math.round((100 * this.trials.length) / this.total) : 0;
    if (this.id) {
      this.el.status.textContent = `study ${this.id}: ${this.status} · ${this.trials.length}/${this.total} trials (${percent} %) · ${this.failed} failed`;
    } else if (!this.starting) {
      this.el.status.textContent = this.ready ? 'no study yet' : 'preparing the study document…';
    }
    this.root.dataset.ready = String(this.ready);
    this.el.status.dataset.state = this.status ?? 'idle';
    this.root.dataset.trials = String(this.trials.length);
    this.drawSummary();
    if (this.root.hidden) return;
    this.drawHistogram();
    this.drawScatter();
    this.drawPaths();
  }

  drawSummary() {
    const s = this.summary;
    const metric = this.el.metric.value;
    const m = s?.metrics?.[metric];
    const rho = s?.sensitivity?.[this.el.field.value]?.[metric];
    this.el.summary.textContent = m
      ? `${metric}: mean ${m.mean.toPrecision(3)}, p5 ${m.p5.toPrecision(3)}, p50 ${m.p50.toPrecision(3)}, p95 ${m.p95.toPrecision(3)}, max ${m.max.toPrecision(3)}`
        + (rho != null ? ` · Spearman ρ with ${this.el.field.value}: ${rho.toFixed(2)}` : '')
      : '';
  }

  chart(name, make) {
    const panel = this.root.querySelector(`[data-figure="${name}"] .plot`);
    const width = Math.max(240, panel.clientWidth || 400);
    if (!this.charts[name] || this.charts[name].width !== width) {
      this.charts[name]?.u.destroy();
      const { opts, data } = make();
      this.charts[name] = { u: new uPlot({ ...opts, width, height: 260 }, data, panel), width };
    }
    return this.charts[name].u;
  }

  values(metric) {
    return this.trials.map((t) => t.metrics[metric]).filter((v) => typeof v === 'number');
  }

  drawHistogram() {
    const metric = this.el.metric.value;
    const scored = this.trials.filter((t) => typeof t.metrics[metric] === 'number');
    const h = histogram(scored.map((t) => t.metrics[metric]), this.limit(), scored.map((t) => !!t.failed));
    // Each bar in two parts: its failed trials in red at the bottom, the passed ones in blue above.
    // Half a bin of margin on each side keeps a limit at the edge off the y axis.
    const u = this.chart('study-hist', () => ({
      data: [[], [], []],
      opts: {
        series: [{},
          { label: 'passed', stroke: PASS, fill: 'rgba(31,111,180,0.45)', paths: uPlot.paths.bars({ size: [0.95, Infinity] }), points: { show: false } },
          { label: 'failed', stroke: FAIL, fill: 'rgba(192,57,43,0.75)', paths: uPlot.paths.bars({ size: [0.95, Infinity] }), points: { show: false } }],
        scales: { x: { time: false, range: (uu, min, max) => (this.histRange ?? [min, max]) } },
        axes: [{ label: 'metric' }, { label: 'trials', size: 45 }],
        legend: { show: false },
        hooks: { draw: [limitHook(this)] },
      },
    }));
    this.histRange = h.centers.length ? [h.lo - h.width / 2, h.hi + h.width / 2] : null;
    u.axes[0].label = withUnit(metric);
    u.setData([h.centers, h.counts, h.failedCounts]);
    this.root.querySelector('[data-figure="study-hist"]').dataset.points = String(h.counts.reduce((a, b) => a + b, 0));
  }

  drawScatter() {
    const metric = this.el.metric.value;
    const field = this.el.field.value;
    const rows = this.trials
      .filter((t) => typeof t.metrics[metric] === 'number' && typeof t.values?.[field] === 'number')
      .map((t) => [t.values[field], t.metrics[metric], t.failed])
      .sort((a, b) => a[0] - b[0]);
    const u = this.chart('study-scatter', () => ({
      data: [[], [], []],
      opts: {
        series: [{},
          { label: 'passed', stroke: PASS, paths: () => null, points: { show: true, size: 5, fill: PASS } },
          { label: 'failed', stroke: FAIL, paths: () => null, points: { show: true, size: 6, fill: FAIL } }],
        scales: { x: { time: false } },
        axes: [{ label: 'field' }, { label: 'metric', size: 55 }],
        legend: { live: false },
        hooks: { draw: [(uu) => {   // the failure limit, as a horizontal line
          const limit = this.limit();
          if (!Number.isFinite(limit)) return;
          const y = uu.valToPos(limit, 'y', true);
          if (y < uu.bbox.top || y > uu.bbox.top + uu.bbox.height) return;
          uu.ctx.save();
          uu.ctx.strokeStyle = FAIL;
          uu.ctx.setLineDash([6, 4]);
          uu.ctx.beginPath();
          uu.ctx.moveTo(uu.bbox.left, y);
          uu.ctx.lineTo(uu.bbox.left + uu.bbox.width, y);
          uu.ctx.stroke();
          uu.ctx.restore();
        }] },
      },
    }));
    u.axes[0].label = withUnit(field);
    u.axes[1].label = withUnit(metric);
    u.setData([rows.map((r) => r[0]), rows.map((r) => (r[2] ? null : r[1])), rows.map((r) => (r[2] ? r[1] : null))]);
    this.root.querySelector('[data-figure="study-scatter"]').dataset.points = String(rows.length);
  }

  drawPaths() {
    const ref = this.reference ?? { x: [], y: [] };
    const facets = () => [{ scale: 'x', auto: false }, { scale: 'y', auto: false }];
    // Series 1 … MAX_PATHS are the trials' paths; the reference comes last, drawn on top.
    const u = this.chart('study-paths', () => {
      const series = [{}];
      const data = [null];
      for (let i = 0; i < MAX_PATHS; i++) {
        series.push({ label: `trial ${i}`, stroke: 'rgba(31,111,180,0.18)', width: 1, facets: facets(), paths: uPlot.paths.linear() });
        data.push([[], []]);
      }
      series.push({ label: 'reference', stroke: REF, width: 2, dash: [7, 4], facets: facets(), paths: uPlot.paths.linear() });
      data.push([[], []]);
      return {
        data,
        opts: {
          mode: 2,
          series,
          // Fixed scales (set from the reference below); [-3, 3] until there is one.
          scales: { x: { time: false, auto: false, range: (uu, min, max) => (min == null || max == null ? [-3, 3] : [min, max]) },
                    y: { auto: false, range: (uu, min, max) => (min == null || max == null ? [-3, 3] : [min, max]) } },
          axes: [{ label: 'x [m]' }, { label: 'y [m]', size: 45 }],
          legend: { show: false },
          cursor: { drag: { x: false, y: false }, points: { show: false } },
        },
      };
    });
    const data = [null];
    const xs = [...ref.x], ys = [...ref.y];
    for (let i = 0; i < MAX_PATHS; i++) {
      const p = this.paths[i];
      if (p) {
        u.series[i + 1].stroke = () => (p.failed ? 'rgba(192,57,43,0.40)' : 'rgba(31,111,180,0.20)');
        data.push([p.path.map((q) => q[0]), p.path.map((q) => q[1])]);
      } else {
        data.push([[], []]);
      }
    }
    data.push([ref.x, ref.y]);
    u.setData(data, false);
    if (xs.length) {
      // The reference's box with a margin, the same scale on both axes (a path is not distorted).
      const pad = 0.5;
      let [x0, x1] = [Math.min(...xs) - pad, Math.max(...xs) + pad];
      let [y0, y1] = [Math.min(...ys) - pad, Math.max(...ys) + pad];
      const perPx = Math.max((x1 - x0) / u.bbox.width, (y1 - y0) / u.bbox.height);
      const cx = (x0 + x1) / 2, cy = (y0 + y1) / 2;
      [x0, x1] = [cx - perPx * u.bbox.width / 2, cx + perPx * u.bbox.width / 2];
      [y0, y1] = [cy - perPx * u.bbox.height / 2, cy + perPx * u.bbox.height / 2];
      u.batch(() => {
        u.setScale('x', { min: x0, max: x1 });
        u.setScale('y', { min: y0, max: y1 });
      });
    } else {
      u.redraw();
    }
    this.root.querySelector('[data-figure="study-paths"]').dataset.points = String(this.paths.length);
  }
}
