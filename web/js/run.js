// One run as the page sees it: its config, the streamed samples in columnar arrays (one array per
// column, as uPlot wants them), the derived reference columns, the offline iterations, and the
// event cursor that makes a resumed stream neither duplicate nor lose events.

import { desiredPath, referenceAt, sampleCount } from './reference.js';

export const COLUMNS = ['t', 'x', 'y', 'theta', 'v', 'omega', 'wheel_right', 'wheel_left', 'tau_right',
  'tau_left', 'x_ref', 'y_ref', 'theta_ref', 'e_x', 'e_y', 'e_theta', 'cost'];
export const DERIVED = ['v_r', 'omega_r', 'wheel_right_ref', 'wheel_left_ref'];
export const TERMINAL = new Set(['done', 'failed', 'cancelled', 'interrupted']);

export class Run {
  constructor(id, config) {
    this.id = id;
    this.config = config;
    this.cols = Object.fromEntries([...COLUMNS, ...DERIVED].map((c) => [c, []]));
    this.iter = { iteration: [], best_mse: [] };
    this.desired = desiredPath(config);
    this.expected = sampleCount(config);
    this.lastEventId = 0;      // highest event id applied; events at or below it are replays
    this.gaps = 0;             // ids skipped by the server (should stay 0)
    this.duplicates = 0;       // events dropped because already applied
    this.connects = 0;         // event streams opened (EventSource's own reconnects not counted)
    this.status = 'queued';
    this.progress = 0;
    this.mse = null;
    this.metrics = null;       // the scorecard (BASELINES.md), from `done` or GET /api/runs/{id}
    this.kind = config?.controller?.kind ?? 'cdnc';
    this.group = null;         // compare group id, or null
    this.error = null;
    this.version = 0;          // bumped on every change; figures redraw when it moves
  }

  get mode() { return this.config?.tuning?.mode ?? 'online'; }
  get length() { return this.cols.t.length; }
  get finished() { return TERMINAL.has(this.status); }

  //! Takes what GET /api/runs/{id} (or a runs-list entry) says about the run.
  absorb(info) {
    if (!info) return;
    if (info.status && !this.finished) this.status = info.status;
    if (Number.isFinite(info.mse)) this.mse = info.mse;
    if (info.metrics) this.metrics = info.metrics;
    if (info.kind) this.kind = info.kind;
    if (info.group !== undefined) this.group = info.group;
    if (info.error) this.error = info.error;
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

  //! Fraction done for the progress bar: the server's figure, or samples received when larger.
  displayProgress() {
    if (this.status === 'done') return 1;
    const bySamples = this.mode === 'online' && this.expected > 0 ? this.length / this.expected : 0;
    return Math.max(this.progress || 0, Math.min(1, bySamples));
  }
}
