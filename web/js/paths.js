// The path editor of `trajectory.kind: "waypoints"` (issue 19, item 5): the points of the route,
// edited on figure 4a (a click appends a point, a point drags, a double-click removes it), from a
// CSV upload or an example route (examples/paths/, served at /examples/paths/), downloadable as
// CSV. The reference the server derives (POST /api/paths/preview) is fetched as the user edits,
// debounced, and drawn on 4a with its feasibility warnings shown beside the editor.
//
// CSV: `x,y` or `t,x,y` rows (a header row and `#` comment lines are skipped), as `cdnc path` reads.
// Rows with times set `trajectory.times`; editing a point drops them (the speed then sets the
// knots), since a moved point's time is no longer the one written.

import * as api from './api.js';
import { downloadBlob } from './page/downloads.js';

//! How near (CSS px) a press must be to a point to pick it rather than append a new one.
const PICK_PX = 9;
//! Two taps on one point within this remove it [ms].
const DOUBLE_TAP_MS = 450;
//! The pause after the last edit before the reference is asked for [ms].
export const PREVIEW_DEBOUNCE_MS = 250;
//! The points listed with a remove button each (a longer route lists its first ones).
const LISTED = 60;

//! {points, times} from CSV text, or {error}.
export function parseCsv(text) {
  const rows = [];
  let columns = null;
  const lines = String(text).split(/\r?\n/);
  for (let i = 0; i < lines.length; i++) {
    const line = lines[i].trim();
    if (!line || line.startsWith('#')) continue;
    const cells = line.split(/\s*[,;\t ]\s*/).filter((c) => c !== '');
    const numbers = cells.map(Number);
    if (numbers.some((n) => !Number.isFinite(n))) {
      if (!rows.length && !columns) { columns = cells.map((c) => c.toLowerCase()); continue; }   // the header
      return { error: `line ${i + 1}: "${line}" is not ${columns?.length === 3 ? 't,x,y' : 'x,y'} numbers` };
    }
    rows.push(numbers);
  }
  if (!rows.length) return { error: 'no rows of numbers' };
  const width = columns?.length ?? rows[0].length;
  if (width !== 2 && width !== 3) return { error: `expected 2 columns (x,y) or 3 (t,x,y), got ${width}` };
  const bad = rows.findIndex((r) => r.length !== width);
  if (bad >= 0) return { error: `row ${bad + 1} has ${rows[bad].length} values, not ${width}` };
  const at = (name, fallback) => (columns ? Math.max(columns.indexOf(name), -1) : -1) >= 0 ? columns.indexOf(name) : fallback;
  const ix = at('x', width - 2), iy = at('y', width - 1), it = width === 3 ? at('t', 0) : -1;
  return { points: rows.map((r) => [r[ix], r[iy]]), times: it >= 0 ? rows.map((r) => r[it]) : null };
}

//! What a CSV's comments say about how to drive it, as `cdnc path` is told on their command line
//! (`# cdnc path --closed --speed 0.2 file.csv`): {closed?, speed?, interpolation?}.
export function csvOptions(text) {
  const comments = String(text).split(/\r?\n/).filter((l) => l.trim().startsWith('#')).join(' ');
  const options = {};
  if (/--closed\b/.test(comments)) options.closed = true;
  const speed = comments.match(/--speed[\s=]+([0-9.eE+-]+)/);
  if (speed && Number.isFinite(Number(speed[1]))) options.speed = Number(speed[1]);
  const interpolation = comments.match(/--interpolation[\s=]+(cubic|linear)\b/);
  if (interpolation) options.interpolation = interpolation[1];
  return options;
}

//! The knots of a route, as PATHS.md sets them: {times, lengths} (one more knot, the way back to
//! P_0, when closed), lengths the chord length from P_0 [m]; null without two points or a speed.
export function routeKnots(trajectory) {
  const pts = trajectory?.points ?? [];
  if (pts.length < 2) return null;
  const closed = trajectory.closed === true;
  const route = closed ? [...pts, pts[0]] : pts;
  const lengths = [0];
  for (let i = 1; i < route.length; i++) lengths.push(lengths[i - 1] + Math.hypot(route[i][0] - route[i - 1][0], route[i][1] - route[i - 1][1]));
  let times;
  if (Array.isArray(trajectory.times) && trajectory.times.length >= route.length) times = trajectory.times.slice(0, route.length);
  else if (trajectory.speed > 0) times = lengths.map((l) => l / trajectory.speed);
  else return null;
  return { times, lengths };
}

//! The route's last knot t_end [s] (the duration that drives all of it), or null.
export function lastKnot(trajectory) {
  const k = routeKnots(trajectory);
  return k ? k.times[k.times.length - 1] : null;
}

//! How much of the route a run of `duration` s drives: {driven, total} in metres of chord length.
export function routeCoverage(trajectory, duration) {
  const k = routeKnots(trajectory);
  if (!k) return null;
  const total = k.lengths[k.lengths.length - 1];
  let driven = total;
  for (let i = 1; i < k.times.length; i++) {
    if (duration < k.times[i]) {
      const f = (duration - k.times[i - 1]) / Math.max(1e-12, k.times[i] - k.times[i - 1]);
      driven = k.lengths[i - 1] + Math.max(0, f) * (k.lengths[i] - k.lengths[i - 1]);
      break;
    }
  }
  return { driven, total };
}

//! CSV text of a route: `x,y` rows, or `t,x,y` with times.
export function toCsv(points, times) {
  const head = times ? 't,x,y' : 'x,y';
  return [head, ...points.map(([x, y], i) => (times ? `${times[i]},${x},${y}` : `${x},${y}`))].join('\n') + '\n';
}

export class PathEditor {
  //! `root` is the [data-path-editor] element; `onChange()` is told of every edit (the page
  //! redraws), `onReference(ref)` of each preview ({x, y} of the reference, or null).
  constructor(root, { onChange, onReference }) {
    this.root = root;
    this.onChange = onChange;
    this.onReference = onReference;
    this.points = [];
    this.times = null;
    this.reference = null;          // {x: [], y: []} from the last preview
    this.warnings = [];
    this.timer = null;
    this.requestSeq = 0;
    this.shape = () => ({});        // the rest of the configuration a preview needs (robot, sample_time, trajectory fields)
    root.innerHTML = `
      <div class="path-head"><b data-waypoint-count>0 points</b>
        <span class="dim" data-path-hint>click figure 4a to add a point · drag one to move it · double-click to remove it</span></div>
      <div class="path-tools">
        <label class="path-upload">CSV file <input type="file" accept=".csv,text/csv,text/plain" data-path-upload></label>
        <label>example <select data-path-example><option value="">choose…</option></select></label>
        <button type="button" data-action="download-path">download CSV</button>
        <button type="button" data-action="clear-path">clear</button>
      </div>
      <p class="path-duration" data-duration-warning role="status" hidden><span data-duration-text></span>
        <button type="button" class="link" data-action="whole-route">drive the whole route</button></p>
      <div class="field-error" data-error-for="trajectory.points" role="alert"></div>
      <ul class="path-warnings" data-path-warnings aria-live="polite"></ul>
      <details class="path-list"><summary>points</summary><ol data-waypoint-list></ol></details>`;
    this.count = root.querySelector('[data-waypoint-count]');
    this.list = root.querySelector('[data-waypoint-list]');
    this.warningList = root.querySelector('[data-path-warnings]');
    this.error = root.querySelector('[data-error-for="trajectory.points"]');
    this.examples = root.querySelector('[data-path-example]');
    root.querySelector('[data-path-upload]').addEventListener('change', (e) => this.upload(e.target));
    root.querySelector('[data-action="clear-path"]').addEventListener('click', () => this.setPoints([], null));
    root.querySelector('[data-action="download-path"]').addEventListener('click', () => this.download());
    this.examples.addEventListener('change', () => this.loadExample(this.examples.value));
    this.durationWarning = root.querySelector('[data-duration-warning]');
    this.onOptions = null;          // (options, {example}) from a CSV's comments: the form sets Closed, speed, interpolation
    this.onWholeRoute = null;       // "drive the whole route": the form's duration follows the route again
    this.viewEpoch = 0;             // bumped when the route is replaced: 4a fits the new one
    root.querySelector('[data-action="whole-route"]').addEventListener('click', () => this.onWholeRoute?.());
  }

  //! Shows (text) or hides (null) the warning that the duration ends before the route does.
  setDurationWarning(text) {
    this.durationWarning.hidden = !text;
    this.durationWarning.querySelector('[data-duration-text]').textContent = text ?? '';
    this.root.dataset.durationShort = text ? 'true' : 'false';
    this.renderStatus();
  }

  //! A copy of the count and the warnings next to figure 4a (`el`), where a phone taps.
  setStatusElement(el) { this.statusEl = el; this.renderStatus(); }

  renderStatus() {
    const el = this.statusEl;
    if (!el) return;
    el.hidden = !this.active;
    if (!this.active) return;
    const lines = [this.count.textContent, ...(this.warnings ?? []).map((w) => w.message), this.durationWarning.hidden ? '' : this.durationWarning.querySelector('[data-duration-text]').textContent,
      this.error.textContent].filter(Boolean);
    el.replaceChildren(...lines.map((text, i) => {
      const line = document.createElement('div');
      line.textContent = text;
      if (i > 0) line.className = 'warn';
      return line;
    }));
  }

  get active() { return !this.root.hidden; }

  //! The list of example routes (GET /examples/paths/index.json; none from a server without them).
  async loadExamples() {
    let list = [];
    try { list = (await (await fetch('/examples/paths/index.json')).json()).paths ?? []; } catch { /* A server without examples/ offers none: the list stays empty. */ }
    this.examples.replaceChildren(new Option('choose…', ''), ...list.map((p) => {
      const o = new Option(p.name.replace(/\.csv$/, ''), p.url);
      o.title = p.title ?? '';
      return o;
    }));
  }

  async loadExample(url) {
    if (!url) return;
    try {
      const res = await fetch(url);
      if (!res.ok) throw new Error(`HTTP ${res.status}`);
      this.fromCsv(await res.text(), url.split('/').pop(), { example: true });
    } catch (err) {
      this.showError(`example ${url}: ${err.message}`);
    }
  }

  async upload(input) {
    const file = input.files?.[0];
    if (!file) return;
    this.fromCsv(await file.text(), file.name);
    input.value = '';            // the same file again is a change too
  }

  //! Replaces the route with a CSV's; an example (`example`) also sets how it is driven, from its
  //! comments (what is not said there takes the form's defaults: open, cubic).
  fromCsv(text, name, { example = false } = {}) {
    const parsed = parseCsv(text);
    if (parsed.error) { this.showError(`${name}: ${parsed.error}`); return false; }
    this.onOptions?.(csvOptions(text), { example });
    this.setPoints(parsed.points, parsed.times);
    return true;
  }

  download() {
    downloadBlob(new Blob([toCsv(this.points, this.times)], { type: 'text/csv' }), 'cdnc-path.csv');
  }

  showError(message) { this.error.textContent = message; }

  //! Replaces the route (from a CSV, an example, a run's configuration, or clear).
  setPoints(points, times = null) {
    this.points = points.map(([x, y]) => [x, y]);
    this.times = times && times.length >= points.length ? [...times] : null;
    this.reference = null;        // another route: the old reference must not show meanwhile
    this.requestSeq++;            // nor an answer still on its way for it
    this.viewEpoch++;
    this.changed();
  }

  //! The trajectory fields of the route, for a run's body.
  fields() {
    return { points: this.points.map((p) => [...p]), ...(this.times ? { times: [...this.times] } : {}) };
  }

  // ---- edits on figure 4a ----

  append(x, y) { this.times = null; this.points.push([x, y]); this.changed(); }
  move(i, x, y) { this.times = null; this.points[i] = [x, y]; this.changed({ quiet: true }); }
  remove(i) { this.times = null; this.points.splice(i, 1); this.changed(); }

  //! The index of the point within PICK_PX of (px, py) (CSS px in 4a's plot area), or -1.
  pick(u, px, py) {
    let best = -1, bestD = PICK_PX;
    this.points.forEach(([x, y], i) => {
      const d = Math.hypot(u.valToPos(x, 'x') - px, u.valToPos(y, 'y') - py);
      if (d <= bestD) { best = i; bestD = d; }
    });
    return best;
  }

  //! Makes 4a's plot element (`plotEl`, which holds uPlot's `.u-over`) the editing surface;
  //! `chart()` returns the uPlot now drawn there (it is rebuilt when the series change).
  attach(plotEl, chart) {
    let drag = null;            // {index, moved, x, y}
    let lastTap = null;         // {index, at}: the last tap on a point, for a double tap
    const local = (e) => {
      const r = chart().over.getBoundingClientRect();
      return [e.clientX - r.left, e.clientY - r.top];
    };
    plotEl.addEventListener('pointerdown', (e) => {
      const u = chart();
      if (!this.active || !u || e.button !== 0 || !e.target.closest('.u-over')) return;
      const [px, py] = local(e);
      const index = this.pick(u, px, py);
      drag = { index, moved: false, x: px, y: py };
      if (index >= 0) { e.target.setPointerCapture?.(e.pointerId); e.preventDefault(); }
    });
    plotEl.addEventListener('pointermove', (e) => {
      const u = chart();
      if (!drag || drag.index < 0 || !u) return;
      const [px, py] = local(e);
      if (!drag.moved && Math.hypot(px - drag.x, py - drag.y) < 3) return;
      drag.moved = true;
      this.move(drag.index, u.posToVal(px, 'x'), u.posToVal(py, 'y'));
    });
    plotEl.addEventListener('pointerup', (e) => {
      const u = chart();
      const d = drag;
      drag = null;
      if (!d || !u || !this.active) return;
      if (d.index >= 0) {
        if (d.moved) { this.changed(); lastTap = null; return; }    // the end of a drag: preview now
        // A second tap on the same point soon after the first removes it (a double-click).
        const now = performance.now();
        if (lastTap && lastTap.index === d.index && now - lastTap.at < DOUBLE_TAP_MS) { lastTap = null; this.remove(d.index); }
        else lastTap = { index: d.index, at: now };
        return;
      }
      const [px, py] = local(e);
      if (Math.hypot(px - d.x, py - d.y) > 4) return;                // a swipe, not a click
      this.append(+u.posToVal(px, 'x').toFixed(3), +u.posToVal(py, 'y').toFixed(3));
    });
  }

  //! Draws the points on 4a (called from its draw hook): dots, the first one ringed; with
  //! `reference`, the route's reference too, thin and grey (when 4a shows a run, not the preview).
  draw(u, { reference = false } = {}) {
    if (!this.active || !this.points.length) return;
    const dpr = devicePixelRatio || 1;
    const ctx = u.ctx;
    ctx.save();
    ctx.beginPath();
    ctx.rect(u.bbox.left, u.bbox.top, u.bbox.width, u.bbox.height);
    ctx.clip();
    const ref = reference ? this.reference : null;
    if (ref?.x.length > 1) {
      ctx.beginPath();
      ref.x.forEach((x, i) => {
        const px = u.valToPos(x, 'x', true), py = u.valToPos(ref.y[i], 'y', true);
        if (i === 0) ctx.moveTo(px, py); else ctx.lineTo(px, py);
      });
      ctx.setLineDash([3 * dpr, 3 * dpr]);
      ctx.strokeStyle = '#6b7280';
      ctx.lineWidth = 1.5 * dpr;
      ctx.stroke();
      ctx.setLineDash([]);
    }
    this.points.forEach(([x, y], i) => {
      const px = u.valToPos(x, 'x', true), py = u.valToPos(y, 'y', true);
      ctx.beginPath();
      ctx.arc(px, py, (i === 0 ? 6 : 4.5) * dpr, 0, 2 * Math.PI);
      ctx.fillStyle = i === 0 ? '#fff' : '#374151';
      ctx.strokeStyle = '#374151';
      ctx.lineWidth = 2 * dpr;
      ctx.fill();
      ctx.stroke();
    });
    ctx.restore();
  }

  // ---- state and preview ----

  changed({ quiet = false } = {}) {
    this.error.textContent = '';
    const n = this.points.length;
    if (n < 2) this.reference = null;
    this.count.textContent = `${n} point${n === 1 ? '' : 's'}${this.times ? ' · with times' : ''}`;
    this.root.dataset.points = String(n);
    this.renderList();
    this.renderStatus();
    this.onChange?.();
    if (!quiet) this.schedulePreview();
    else { clearTimeout(this.timer); this.timer = setTimeout(() => this.preview(), PREVIEW_DEBOUNCE_MS); }
  }

  renderList() {
    this.list.replaceChildren(...this.points.slice(0, LISTED).map(([x, y], i) => {
      const li = document.createElement('li');
      li.dataset.index = String(i);
      li.append(`${x.toFixed(3)}, ${y.toFixed(3)} `);
      const b = document.createElement('button');
      b.type = 'button';
      b.className = 'link';
      b.dataset.action = 'remove-point';
      b.textContent = 'remove';
      b.setAttribute('aria-label', `remove point ${i + 1}`);
      b.onclick = () => this.remove(i);
      li.append(b);
      return li;
    }));
    if (this.points.length > LISTED) {
      const li = document.createElement('li');
      li.className = 'dim';
      li.textContent = `… ${this.points.length - LISTED} more`;
      this.list.append(li);
    }
  }

  //! Asks for the reference after a pause (edits in between restart the pause).
  schedulePreview() {
    clearTimeout(this.timer);
    this.timer = setTimeout(() => this.preview(), PREVIEW_DEBOUNCE_MS);
  }

  async preview() {
    const seq = ++this.requestSeq;
    this.root.dataset.preview = 'pending';
    const body = this.shape();
    body.trajectory = { ...(body.trajectory ?? {}), kind: 'waypoints', ...this.fields() };
    if (!this.times) delete body.trajectory.times;
    let reference = null, warnings = [], error = '';
    if (this.points.length >= 2) {
      try {
        const answer = await api.previewPath(body);
        reference = { x: answer.samples.x_ref, y: answer.samples.y_ref };
        warnings = answer.warnings ?? [];
      } catch (err) {
        error = err instanceof api.ApiError ? err.errors.map((e) => (e.field ? `${e.field}: ${e.message}` : e.message)).join('; ') : err.message;
      }
    }
    if (seq !== this.requestSeq) return;       // a later edit's answer wins
    this.reference = reference;
    this.warnings = warnings;
    this.error.textContent = error;
    this.warningList.replaceChildren(...warnings.map((w) => {
      const li = document.createElement('li');
      li.textContent = w.field ? `${w.field}: ${w.message}` : w.message;
      return li;
    }));
    this.root.dataset.preview = error ? 'error' : reference ? 'ok' : 'none';
    this.renderStatus();
    this.root.dataset.warnings = String(warnings.length);
    this.onReference?.(reference);
  }
}
