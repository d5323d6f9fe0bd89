// The scorecard table: one column per shown run, one row per metric of the scorecard, the best
// value of each row marked, and the same table as CSV. It only displays the `metrics` the server
// computed (a run's scorecard is null until it is done); nothing is recomputed here.

import { runColor, runName } from './figures/colors.js';
import { failureNote, sampleAt } from './run.js';

//! The metrics, in the server's order (spec: BASELINES.md); lower is better for every one of them.
export const METRICS = [
  { key: 'mse', label: 'MSE of the cost c(k)', unit: '', title: 'mean over the run of the per-sample cost c(k): squared pose errors and wheel-speed errors (the paper\'s performance index)' },
  { key: 'rms_position', label: 'RMS position error', unit: 'm', settled: true, title: 'sqrt(mean of e_p²) over the settled samples' },
  { key: 'max_position', label: 'max position error', unit: 'm', settled: true, title: 'max of e_p over the settled samples' },
  { key: 'rms_heading', label: 'RMS heading error', unit: 'rad', settled: true, title: 'sqrt(mean of e_θ²) over the settled samples' },
  { key: 'iae_position', label: 'IAE position', unit: 'm·s', title: 'Σ e_p · Ts over all samples' },
  { key: 'effort', label: 'effort', unit: 'N²·m²', title: 'mean of τ_r² + τ_l² (applied torques)' },
  { key: 'saturated', label: 'torque saturated', unit: 'fraction', title: 'fraction of samples at which the controller asked for more than the torque limit' },
  { key: 'wheel_limited', label: 'wheel speed at limit', unit: 'fraction', title: 'fraction of samples with a wheel speed at the clamp' },
];

const fmt = (v) => (v === 0 ? '0' : Math.abs(v) >= 1e5 || Math.abs(v) < 1e-3 ? v.toExponential(3) : v.toPrecision(4));

//! Which columns hold the row's lowest value (all of them on a tie); none with fewer than two values.
export function bestOf(values) {
  const nums = values.filter((v) => typeof v === 'number' && Number.isFinite(v));
  if (nums.length < 2) return values.map(() => false);
  const min = Math.min(...nums);
  return values.map((v) => v === min);
}

const csvField = (s) => (/[",\n]/.test(s) ? `"${s.replace(/"/g, '""')}"` : s);

export class Scorecard {
  constructor(root) {
    this.root = root;                         // the [data-scorecard] section
    this.table = root.querySelector('table');
    this.note = root.querySelector('[data-scorecard-note]');
    this.failures = root.querySelector('[data-scorecard-failures]');
    this.signature = null;
    this.runs = [];
  }

  //! Rebuilds the table when the shown runs, their status or their metrics changed.
  update(runs) {
    const signature = runs.map((r) => `${r.id}:${r.kind}:${r.status}:${r.metrics ? 'm' : '-'}:${r.outcome}:${r.colorSlot}`).join('|');
    if (signature === this.signature) return;
    this.signature = signature;
    this.runs = runs;
    // Always laid out, empty before the first run, so that nothing below it moves when one starts.
    this.root.dataset.empty = String(runs.length === 0);
    this.root.dataset.runs = String(runs.length);
    this.root.querySelector('[data-action="scorecard-csv"]').disabled = !runs.some((r) => r.metrics);
    const multi = runs.length > 1;

    const head = document.createElement('thead');
    const hr = head.insertRow();
    const corner = document.createElement('th');
    corner.scope = 'col';
    corner.textContent = 'metric [unit]';
    hr.append(corner);
    // Before the first run, a placeholder column of the same shape keeps the table's height.
    const columns = runs.length ? runs : [null];
    columns.forEach((run, i) => {
      const th = document.createElement('th');
      if (!run) {
        th.scope = 'col';
        th.className = 'placeholder';
        th.innerHTML = '<span class="run-id">no run yet</span><span class="kind">&nbsp;</span><span class="state"></span>';
        hr.append(th);
        return;
      }
      th.scope = 'col';
      th.dataset.runId = run.id;
      th.dataset.kind = run.kind;
      th.innerHTML = '<span class="swatch" aria-hidden="true"></span><span class="run-id"></span><span class="kind"></span><span class="state"></span>';
      th.querySelector('.swatch').style.background = multi ? runColor(run, i) : 'transparent';
      th.querySelector('.run-id').textContent = `run ${run.id}`;
      th.querySelector('.kind').textContent = run.kind;
      th.querySelector('.state').textContent = run.status === 'done' ? '' : run.status;
      hr.append(th);
    });

    const body = document.createElement('tbody');
    for (const m of METRICS) {
      const tr = body.insertRow();
      tr.dataset.metric = m.key;
      const th = document.createElement('th');
      th.scope = 'row';
      th.title = m.title;
      th.innerHTML = m.unit ? `${m.label} <span class="unit">[${m.unit}]</span>` : m.label;
      tr.append(th);
      const values = runs.map((r) => (r.metrics ? r.metrics[m.key] : undefined));
      const best = bestOf(values);
      if (!runs.length) tr.insertCell().className = 'pending';
      values.forEach((v, i) => {
        const td = tr.insertCell();
        if (typeof v === 'number' && Number.isFinite(v)) {
          td.textContent = fmt(v);
          td.dataset.value = String(v);
        } else if (v === null) {
          td.textContent = 'n/a';
          td.title = m.settled ? 'no sample after the settle time' : 'not reported';
          td.className = 'na';
        } else {
          td.textContent = runs[i].finished ? '–' : '…';
          td.title = runs[i].finished ? `run ${runs[i].status}: no scorecard` : 'the scorecard comes when the run is done';
          td.className = 'pending';
        }
        if (best[i]) {
          td.classList.add('best');
          td.dataset.best = 'true';
          const mark = document.createElement('span');
          mark.className = 'mark';
          mark.textContent = '★';
          mark.setAttribute('role', 'img');          // so that screen readers say its label
          mark.setAttribute('aria-label', 'best');
          mark.title = 'best (lowest) in this row';
          td.prepend(mark);
        }
      });
    }
    this.table.replaceChildren(head, body);
    this.renderAt();
    const settle = runs.find((r) => r.config?.scorecard?.settle_time != null)?.config.scorecard.settle_time ?? 10;
    this.note.textContent = !runs.length ? 'The scorecard of a run appears here when it is done; lower is better in every row.'
      : `${multi ? '★ best in the row; ' : ''}lower is better in every row. `
        + `RMS and max errors count the samples from t = ${settle} s on (the settle time, under More).`;
    this.failures.replaceChildren(...runs.map((run) => [run, failureNote(run)]).filter(([, n]) => n).map(([run, n]) => {
      const li = document.createElement('li');
      li.dataset.runId = run.id;
      li.dataset.reason = n.reason;
      const link = document.createElement('a');
      link.href = n.href;
      link.target = '_blank';
      link.textContent = n.linkText;
      li.append(document.createTextNode(`${runName(run)}: ${n.text} `), link);
      return li;
    }));
    this.failures.hidden = !this.failures.children.length;
  }

  //! The timeline's time t [s] (null: none): two rows say each run's tracking error at that time.
  setTime(t) {
    this.time = t;
    this.renderAt();
  }

  renderAt() {
    this.table.querySelector('tfoot')?.remove();
    const t = this.time;
    if (t == null || !this.runs.length) return;
    const foot = this.table.createTFoot();
    foot.dataset.at = String(t);
    const rows = [['position_error', `position error at t = ${t.toFixed(2)} s`, 'm', (r, k) => Math.hypot(r.cols.e_x[k], r.cols.e_y[k])],
      ['heading_error', `heading error at t = ${t.toFixed(2)} s`, 'rad', (r, k) => Math.abs(r.cols.e_theta[k])]];
    for (const [key, label, unit, value] of rows) {
      const tr = foot.insertRow();
      tr.dataset.at = key;
      const th = document.createElement('th');
      th.scope = 'row';
      th.innerHTML = `${label} <span class="unit">[${unit}]</span>`;
      tr.append(th);
      for (const run of this.runs) {
        const td = tr.insertCell();
        const k = sampleAt(run, t);
        const v = k >= 0 ? value(run, k) : NaN;
        td.textContent = Number.isFinite(v) ? fmt(v) : '–';
        if (Number.isFinite(v)) td.dataset.value = String(v);
      }
    }
  }

  //! The table as CSV: the raw numbers the server sent (full precision), a `best` column.
  csv() {
    const header = ['metric', 'unit', ...this.runs.map((r) => runName(r)), 'best'];
    const lines = [header.map(csvField).join(',')];
    for (const m of METRICS) {
      const values = this.runs.map((r) => (r.metrics ? r.metrics[m.key] : undefined));
      const best = bestOf(values);
      const bestIds = this.runs.filter((r, i) => best[i]).map((r) => r.id).join(' ');
      lines.push([m.key, m.unit, ...values.map((v) => (typeof v === 'number' ? String(v) : '')), bestIds].map(csvField).join(','));
    }
    return `${lines.join('\n')}\n`;
  }

  fileName() {
    return `cdnc-run-${this.runs.map((r) => r.id).join('-') || 'none'}-scorecard.csv`;
  }
}
