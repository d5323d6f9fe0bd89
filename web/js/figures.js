// The paper's figures 4-8 as uPlot charts, fed from the columns of up to four Runs, and two of the
// swarm (its fitness band and diversity; the driving weights) for the current run.
//
// One run: one colour per quantity in every figure. The robot's own motion (x–y, θ, v, ω) is blue,
// its reference orange dashed; the right wheel (τ_r, ω_R) green, the left wheel (τ_l, ω_L) purple,
// their references the same hue dashed; the performance index red-brown.
// Two to four runs (a comparison): one colour per RUN instead, the same in every figure and in the
// scorecard and the exports (RUN_COLORS, by the run's colour slot: a run keeps its colour for as
// long as it is shown, whatever is removed around it). Within a run the left wheel is
// dashed; the reference, shared by runs that follow the same path, is grey and dotted.

import uPlot from '../vendor/uPlot.esm.js';

export const COLOR = {
  actual: '#1f6fb4',
  reference: '#e8710a',
  right: '#2a9d3a',
  left: '#8e44ad',
  cost: '#b03a2e',
};
//! Colours of the shown runs, by position: blue, vermilion, green, purple (told apart by
//! colour-blind viewers too; Okabe–Ito's vermilion keeps clear of the single-run orange reference).
export const RUN_COLORS = ['#1f6fb4', '#d55e00', '#1b9e57', '#8e44ad'];
export const MAX_RUNS = RUN_COLORS.length;
//! A shown run's colour: its slot (set by the page when the run is first shown), else its position.
export const runColor = (run, index) => RUN_COLORS[run?.colorSlot ?? index] ?? RUN_COLORS[0];
const REF_DASH = [7, 4];
//! The predicted path drawn on 4a for a hovered or pinned time (kind mpc's plan, or an online
//! run's prediction): magenta, dashed, clear of every run and reference colour.
export const PREDICTION_COLOR = '#e0218a';
const PREDICTION_DASH = [6, 4];
const MULTI_REF_DASH = [2, 3];
const MULTI_REF_GREYS = ['#4b5563', '#9ca3af'];    // first / second reference of a figure
const OWN_DASH = [undefined, [9, 4]];               // first / second quantity of a run (right, left wheel)

//! How a run is named in legends and table headers: its id and its controller.
export const runName = (run) => (run?.id ? `run ${run.id} (${run.kind})` : 'preview');

const fmt = (v) => (v == null || !Number.isFinite(v) ? '–' : Math.abs(v) >= 1e4 || (v !== 0 && Math.abs(v) < 1e-3) ? v.toExponential(2) : v.toFixed(3));
const SYNC = uPlot.sync('cdnc-time');

// Time-series figures: each series names a Run column (see run.js for the derived ones).
const TIME_FIGURES = {
  '4b': { y: 'θ [rad]', series: [
    { label: 'θ', col: 'theta', color: COLOR.actual },
    { label: 'θ_r', col: 'theta_ref', color: COLOR.reference, ref: true }] },
  '5': { y: 'torque [N·m]', series: [
    { label: 'τ_r', col: 'tau_right', color: COLOR.right },
    { label: 'τ_l', col: 'tau_left', color: COLOR.left }] },
  '6a': { y: 'v [m/s]', series: [
    { label: 'v', col: 'v', color: COLOR.actual },
    { label: 'v_r', col: 'v_r', color: COLOR.reference, ref: true }] },
  '6b': { y: 'ω [rad/s]', series: [
    { label: 'ω', col: 'omega', color: COLOR.actual },
    { label: 'ω_r', col: 'omega_r', color: COLOR.reference, ref: true }] },
  '7': { y: 'wheel speed [rad/s]', series: [
    { label: 'ω_R', col: 'wheel_right', color: COLOR.right },
    { label: 'ω_rr', col: 'wheel_right_ref', color: COLOR.right, ref: true },
    { label: 'ω_L', col: 'wheel_left', color: COLOR.left },
    { label: 'ω_rl', col: 'wheel_left_ref', color: COLOR.left, ref: true }] },
};

function seriesOpts(label, color, { ref = false, dash, width, points = false } = {}) {
  return {
    label,
    stroke: color,
    width: width ?? (ref ? 1.5 : 2),
    dash: dash ?? (ref ? REF_DASH : undefined),
    spanGaps: true,
    points: { show: points, size: 5, fill: color },
    value: (u, v) => fmt(v),
  };
}

//! Runs grouped by the reference they follow (path, Ts, wheel geometry): a shared reference is
//! drawn once, from the run of the group that has streamed furthest.
function referenceGroups(runs) {
  const groups = new Map();
  runs.forEach((run, index) => {
    const c = run.config ?? {};
    const key = JSON.stringify([c.trajectory, c.sample_time, c.robot?.wheel_radius, c.robot?.track_width, c.initial_pose]);
    const g = groups.get(key);
    if (!g) groups.set(key, { run, index, owner: run });   // owner: whose colour the reference takes
    else if (run.sampleCount > g.run.sampleCount) g.run = run;
  });
  return [...groups.values()];
}

//! [x, ...columns] of one run, or empty columns for no run.
const table = (run, cols, x = 't') => (run ? [run.cols[x], ...cols.map((c) => run.cols[c])] : [[], ...cols.map(() => [])]);

//! Joins tables [x, ...ys] on x (uPlot.join); an empty table becomes null columns.
function joinTables(tables) {
  if (tables.length === 1) return tables[0];
  const filled = tables.filter((t) => t[0].length);
  const joined = filled.length > 1 ? uPlot.join(filled) : filled.length === 1 ? filled[0] : [[]];
  const x = joined[0];
  const out = [x];
  let k = 1;
  for (const t of tables) {
    for (let c = 1; c < t.length; c++) out.push(t[0].length ? joined[k++] : x.map(() => null));
  }
  return out;
}

const sampleCounts = (runs) => runs.map((r) => r.sampleCount).join(',');

function logRange(u, min, max) {
  if (min == null || !Number.isFinite(min) || min <= 0) return [1e-3, 1];
  return uPlot.rangeLog(min, max, 10, true);
}

// One grid line per decade: uPlot's default 1…9 minor lines turn a busy log axis into grey bands.
function decades(u, axisIdx, min, max) {
  const out = [];
  if (!(min > 0 && max > 0)) return out;
  for (let e = Math.ceil(Math.log10(min) - 1e-9); e <= Math.floor(Math.log10(max) + 1e-9); e++) out.push(10 ** e);
  return out;
}
const decadeLabel = (u, splits) => splits.map((v) => (v == null ? null : v >= 1e-2 && v <= 1e3 ? String(+v.toPrecision(3)) : `1e${Math.round(Math.log10(v))}`));

const positive = (arr) => arr.map((v) => (v > 0 && Number.isFinite(v) ? v : null));

//! One chart in one panel; `describe(runs)` returns its series, data and axes.
class Figure {
  constructor(panel, describe) {
    this.panel = panel;
    this.plotEl = panel.querySelector('.plot');
    this.describe = describe;
    this.u = null;
    this.signature = '';
    this.draws = 0;
    new ResizeObserver(() => this.resize()).observe(this.plotEl);
  }

  size() {
    const width = Math.max(200, Math.floor(this.plotEl.clientWidth));
    const square = this.panel.dataset.figure === '4a';
    const phone = window.innerWidth < 900;
    const height = square ? Math.round(Math.min(Math.max(width * (phone ? 0.9 : 1.02), 260), 640)) : phone ? 210 : 230;
    return { width, height };
  }

  resize() {
    if (!this.u) return;
    const s = this.size();
    if (s.width !== this.u.width || s.height !== this.u.height) {
      this.u.setSize(s);
      this.afterData?.(this.u);
    }
  }

  //! Redraws from the shown runs (first = the current run); an empty list draws empty axes.
  update(runs) {
    const d = this.describe(runs);
    this.axis = d.axis ?? null;   // 'time' (x = t [s]), 'iteration' (x = PSO iteration) or null
    if (d.signature !== this.signature || !this.u) {
      this.u?.destroy();
      this.signature = d.signature;
      const opts = { ...this.size(), ...d.opts };
      // Hovering reports the x under the cursor, a click pins it (Figures.onInspect).
      const report = (u, pinned) => {
        const i = u.cursor.idx;
        if (this.axis && i != null && u.data[0][i] != null) this.onInspect?.(u.data[0][i], this.axis, pinned);
      };
      opts.hooks = { ...(opts.hooks ?? {}), draw: [...(opts.hooks?.draw ?? []), () => this.drawn()],
        setCursor: [...(opts.hooks?.setCursor ?? []), (u) => report(u, false)],
        ready: [...(opts.hooks?.ready ?? []), (u) => u.over.addEventListener('click', () => report(u, true))] };
      this.afterData = d.afterData;
      this.u = new uPlot(opts, d.data, this.plotEl);
    } else {
      this.afterData = d.afterData;
      this.u.setData(d.data, d.resetScales ?? true);
    }
    this.afterData?.(this.u);
    this.drawnRuns = (d.drawn ?? runs).filter((r) => r?.id);
    // For tests and the console: samples drawn of the current run, of the first overlay, of each.
    this.panel.dataset.points = String(d.points);
    this.panel.dataset.comparePoints = String(d.comparePoints ?? 0);
    this.panel.dataset.runPoints = d.runPoints ?? '';
    this.panel.dataset.runs = String(d.runs ?? 0);
  }

  drawn() {
    this.draws++;
    this.panel.dataset.draws = String(this.draws);
  }

  //! The runs this figure draws now (the swarm and weights figures: the current run only).
  runsLabel() {
    const runs = this.drawnRuns ?? [];
    return runs.length > 1 ? `runs ${runs.map((r) => `${r.id} (${r.kind})`).join(', ')}`
      : runs.length ? `run ${runs[0].id} (${runs[0].kind})` : '';
  }

  //! The chart as a PNG data URL: white background, the caption as on screen (its note too),
  //! the runs it draws, the canvas, and the legend (wrapped).
  png() {
    const u = this.u;
    const canvas = u.ctx.canvas;
    const dpr = canvas.width / u.width;
    const caption = this.panel.querySelector('figcaption')?.cloneNode(true);
    const note = [...(caption?.querySelectorAll('.dim') ?? [])].map((n) => n.textContent.trim()).filter(Boolean).join(' ');
    caption?.querySelectorAll('.dim').forEach((n) => n.remove());
    const measure = document.createElement('canvas').getContext('2d');
    const titleFont = `600 ${13 * dpr}px system-ui, sans-serif`;
    measure.font = titleFont;
    const runsLabel = this.runsLabel();
    // The title names the runs; when that is wider than the chart, the runs go on a second line.
    const caption1 = caption?.textContent.trim() ?? '';
    const oneLine = `${caption1}${runsLabel ? ` — ${runsLabel}` : ''}`;
    const titleLines = measure.measureText(oneLine).width <= canvas.width - 16 * dpr || !runsLabel ? [oneLine] : [caption1, runsLabel];
    // The caption's note, wrapped to the width, in the legend's font.
    measure.font = `${12 * dpr}px system-ui, sans-serif`;
    const noteLines = [];
    for (const word of note.split(/\s+/).filter(Boolean)) {
      const last = noteLines.length ? noteLines[noteLines.length - 1] : null;
      if (last !== null && measure.measureText(`${last} ${word}`).width <= canvas.width - 16 * dpr) noteLines[noteLines.length - 1] = `${last} ${word}`;
      else noteLines.push(word);
    }
    // Lay the legend entries out in rows that fit the canvas width.
    const entries = [];
    let x = 8 * dpr, row = 0;
    u.series.forEach((s, i) => {
      if (i === 0 || !s.label || !s.show) return;
      const w = 22 * dpr + measure.measureText(s.label).width + 14 * dpr;
      if (x + w > canvas.width && x > 8 * dpr) { row++; x = 8 * dpr; }
      entries.push({ s, i, x, row });
      x += w;
    });
    const rowH = 18 * dpr, titleH = (8 + 18 * titleLines.length + 16 * noteLines.length) * dpr;
    const legendH = (row + 1) * rowH + 6 * dpr;
    const out = document.createElement('canvas');
    out.width = canvas.width;
    out.height = canvas.height + titleH + legendH;
    const g = out.getContext('2d');
    g.fillStyle = '#fff';
    g.fillRect(0, 0, out.width, out.height);
    g.fillStyle = '#1d2330';
    g.font = titleFont;
    titleLines.forEach((line, i) => g.fillText(line, 8 * dpr, (18 + 18 * i) * dpr));
    g.font = `${12 * dpr}px system-ui, sans-serif`;
    g.fillStyle = '#4b5563';
    noteLines.forEach((line, i) => g.fillText(line, 8 * dpr, (18 + 18 * titleLines.length + 16 * i) * dpr));
    g.drawImage(canvas, 0, titleH);
    g.font = `${12 * dpr}px system-ui, sans-serif`;
    for (const { s, i, x: ex, row: r } of entries) {
      const y = titleH + canvas.height + 14 * dpr + r * rowH;
      const stroke = typeof s.stroke === 'function' ? s.stroke(u, i) : s.stroke;
      g.strokeStyle = stroke;
      g.lineWidth = 2 * dpr;
      g.setLineDash((s.dash ?? []).map((v) => v * dpr));
      g.beginPath(); g.moveTo(ex, y - 4 * dpr); g.lineTo(ex + 18 * dpr, y - 4 * dpr); g.stroke();
      g.setLineDash([]);
      g.fillStyle = '#1d2330';
      g.fillText(s.label, ex + 22 * dpr, y);
    }
    return out.toDataURL('image/png');
  }
}

function timeFigure(id) {
  const spec = TIME_FIGURES[id];
  const own = spec.series.filter((s) => !s.ref);
  const refs = spec.series.filter((s) => s.ref);
  // The x range is read when uPlot rescales; a chart outlives one describe(), so it reads this.
  let tEnd = 1;
  return (runs) => {
    const series = [{ label: 't [s]', value: (u, v) => fmt(v) }];
    const tables = [];
    if (runs.length <= 1) {
      series.push(...spec.series.map((s) => seriesOpts(s.label, s.color, { ref: s.ref })));
      tables.push(table(runs[0], spec.series.map((s) => s.col)));
    } else {
      runs.forEach((run, i) => {
        own.forEach((s, j) => series.push(seriesOpts(`${s.label} · ${runName(run)}`, runColor(run, i), { dash: OWN_DASH[j] })));
        tables.push(table(run, own.map((s) => s.col)));
      });
      const groups = referenceGroups(runs);
      for (const g of groups) {
        refs.forEach((s, j) => series.push(groups.length > 1
          ? seriesOpts(`${s.label} · run ${g.run.id}`, runColor(g.owner, g.index), { ref: true, dash: MULTI_REF_DASH })
          : seriesOpts(s.label, MULTI_REF_GREYS[j], { ref: true, dash: MULTI_REF_DASH })));
        tables.push(table(g.run, refs.map((s) => s.col)));
      }
    }
    tEnd = Math.max(0, ...runs.map((r) => r.config?.trajectory?.duration ?? 0)) || 1;
    return {
      axis: 'time',
      signature: `${id}|${series.map((s) => s.label).join('|')}`,
      points: runs[0]?.sampleCount ?? 0,
      comparePoints: runs[1]?.sampleCount ?? 0,
      runPoints: sampleCounts(runs),
      runs: runs.length,
      data: joinTables(tables),
      opts: {
        series,
        scales: { x: { time: false, range: (u, min, max) => [0, Math.max(tEnd, max ?? 0)] } },
        axes: [{ label: 't [s]' }, { label: spec.y, size: 56 }],
        cursor: { sync: { key: SYNC.key } },
        legend: { live: true },
      },
    };
  };
}

function performanceFigure(modeLabel) {
  let xEnd = 1;     // read by the x range function, which outlives one describe()
  return (runs) => {
    const mode = runs[0]?.mode ?? 'online';
    const offline = mode === 'offline';
    // A run tuned the other way has another x axis (iterations vs seconds): it is left out here.
    const drawn = runs.filter((r) => r.mode === mode);
    const xOf = (r) => (offline ? r.iter.iteration : r.cols.t);
    const yOf = (r) => positive(offline ? r.iter.best_mse : r.cols.cost);
    const count = (r) => (offline ? r.iter.iteration.length : r.sampleCount);
    const label = offline ? 'best MSE' : 'cost c(k)';
    const series = [{ label: offline ? 'iteration' : 't [s]', value: (u, v) => fmt(v) }];
    if (runs.length <= 1) series.push(seriesOpts(label, COLOR.cost, { points: offline }));
    else for (const r of drawn) series.push(seriesOpts(`${label} · ${runName(r)}`, runColor(r, runs.indexOf(r)), { points: offline }));
    const tables = runs.length <= 1 ? [runs[0] ? [xOf(runs[0]), yOf(runs[0])] : [[], []]] : drawn.map((r) => [xOf(r), yOf(r)]);
    const left = runs.length - drawn.length;
    modeLabel.textContent = (offline
      ? '(offline: best-so-far MSE of the cost per PSO iteration, log scale'
      : '(online: the cost c(k) of each sample, log scale') + (left ? `; ${left} run${left > 1 ? 's' : ''} tuned the other way not drawn)` : ')');
    xEnd = offline ? Math.max(1, ...drawn.map((r) => r.config?.pso?.iterations ?? 1))
      : Math.max(1, ...drawn.map((r) => r.config?.trajectory?.duration ?? 1));
    return {
      axis: offline ? 'iteration' : 'time',
      drawn: runs.length <= 1 ? runs : drawn,
      signature: `8|${mode}|${series.map((s) => s.label).join('|')}`,
      points: runs[0] ? count(runs[0]) : 0,
      comparePoints: runs[1] && runs[1].mode === mode ? count(runs[1]) : 0,
      runPoints: runs.map((r) => (r.mode === mode ? count(r) : 0)).join(','),
      runs: runs.length <= 1 ? runs.length : drawn.length,
      data: joinTables(tables),
      opts: {
        series,
        scales: {
          x: { time: false, range: (u, min, max) => [offline ? 1 : 0, Math.max(xEnd, max ?? 0, offline ? 2 : 0)] },
          y: { distr: 3, log: 10, range: logRange },
        },
        axes: [{ label: offline ? 'PSO iteration' : 't [s]' }, { label: offline ? 'MSE' : 'c(k)', size: 56, splits: decades, values: decadeLabel }],
        cursor: offline ? {} : { sync: { key: SYNC.key } },
        legend: { live: true },
      },
    };
  };
}

//! Scales x and y so that one metre is as long on screen in both directions (fig. 4a).
function equalAxes(u, bounds) {
  let [x0, x1, y0, y1] = bounds;
  if (!(x1 > x0)) { x0 -= 1; x1 += 1; }
  if (!(y1 > y0)) { y0 -= 1; y1 += 1; }
  const w = u.bbox.width, h = u.bbox.height;
  if (!(w > 0 && h > 0)) return;
  const pad = 0.06 * Math.max(x1 - x0, y1 - y0);
  const perPx = Math.max((x1 - x0 + 2 * pad) / w, (y1 - y0 + 2 * pad) / h);
  const cx = (x0 + x1) / 2, cy = (y0 + y1) / 2;
  u.batch(() => {
    u.setScale('x', { min: cx - perPx * w / 2, max: cx + perPx * w / 2 });
    u.setScale('y', { min: cy - perPx * h / 2, max: cy + perPx * h / 2 });
  });
}

function bboxOf(pairs) {
  let x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
  for (const [xs, ys] of pairs) {
    for (let i = 0; i < xs.length; i++) {
      const x = xs[i], y = ys[i];
      if (x == null || y == null || !Number.isFinite(x) || !Number.isFinite(y)) continue;
      if (x < x0) x0 = x; if (x > x1) x1 = x;
      if (y < y0) y0 = y; if (y > y1) y1 = y;
    }
  }
  return Number.isFinite(x0) ? [x0, x1, y0, y1] : [-1, 1, -1, 1];
}

//! A triangle at (x, y) pointing along θ; the axes have equal scales, so the angle is true.
function drawPose(u, x, y, theta, color, size) {
  if (![x, y, theta].every(Number.isFinite)) return;
  const dpr = uPlot.pxRatio;
  const px = u.valToPos(x, 'x', true), py = u.valToPos(y, 'y', true);
  const s = size * dpr, c = Math.cos(theta), sn = -Math.sin(theta);   // canvas y points down
  const ctx = u.ctx;
  ctx.save();
  ctx.beginPath();
  ctx.moveTo(px + c * s, py + sn * s);
  ctx.lineTo(px - c * s * 0.6 - sn * s * 0.55, py - sn * s * 0.6 + c * s * 0.55);
  ctx.lineTo(px - c * s * 0.6 + sn * s * 0.55, py - sn * s * 0.6 - c * s * 0.55);
  ctx.closePath();
  ctx.fillStyle = color;
  ctx.strokeStyle = '#fff';
  ctx.lineWidth = 1.5 * dpr;
  ctx.fill();
  ctx.stroke();
  ctx.restore();
}

//! The predicted path `p` ({path, index}) of `run`, dashed from the robot's pose at that sample.
function drawPrediction(u, run, p) {
  const k = p.index;
  const start = k >= 0 ? [run.cols.x[k], run.cols.y[k]] : null;
  const points = [...(start && start.every(Number.isFinite) ? [start] : []), ...p.path]
    .filter((q) => Array.isArray(q) && Number.isFinite(q[0]) && Number.isFinite(q[1]));
  if (points.length < 2) return;
  const dpr = uPlot.pxRatio;
  const ctx = u.ctx;
  ctx.save();
  ctx.beginPath();
  ctx.rect(u.bbox.left, u.bbox.top, u.bbox.width, u.bbox.height);
  ctx.clip();
  ctx.beginPath();
  points.forEach(([x, y], i) => {
    const px = u.valToPos(x, 'x', true), py = u.valToPos(y, 'y', true);
    if (i === 0) ctx.moveTo(px, py); else ctx.lineTo(px, py);
  });
  ctx.setLineDash(PREDICTION_DASH.map((d) => d * dpr));
  ctx.strokeStyle = PREDICTION_COLOR;
  ctx.lineWidth = 2.5 * dpr;
  ctx.stroke();
  ctx.restore();
  if (k >= 0) drawPose(u, run.cols.x[k], run.cols.y[k], run.cols.theta[k], PREDICTION_COLOR, 9);
}

function pathFigure() {
  let shown = [];
  let predicted = null;     // {run, p} to draw, or null
  let editor = null;        // the path editor, whose points are drawn while it is open
  let editBounds = null;    // the view while a route is edited: [x0, x1, y0, y1]
  const poseHook = (u) => {
    // Over a shown run the route being edited brings its own reference (the preview draws it as the desired path).
    editor?.draw(u, { reference: Boolean(shown[0]?.id) });
    if (predicted) drawPrediction(u, predicted.run, predicted.p);
    // The current run's triangle last, on top.
    for (let i = shown.length - 1; i >= 0; i--) {
      const run = shown[i];
      if (!run.sampleCount) continue;
      const k = run.sampleCount - 1;
      drawPose(u, run.cols.x[k], run.cols.y[k], run.cols.theta[k], shown.length > 1 ? runColor(run, i) : COLOR.actual, i === 0 ? 11 : 9);
    }
  };
  const describe = (runs) => {
    shown = runs;
    // x–y pairs per series; the desired path is drawn last, dashed on top of the actual ones.
    const facets = () => [{ scale: 'x', auto: false }, { scale: 'y', auto: false }];
    const series = [{}];
    const data = [null];
    if (runs.length <= 1) {
      const run = runs[0];
      series.push({ ...seriesOpts('actual x, y', COLOR.actual), facets: facets() });
      data.push(run ? [run.cols.x, run.cols.y] : [[], []]);
      series.push({ ...seriesOpts('desired x_r, y_r', COLOR.reference, { ref: true }), facets: facets() });
      data.push(run ? [run.desired.x, run.desired.y] : [[], []]);
    } else {
      runs.forEach((run, i) => {
        series.push({ ...seriesOpts(`x, y · ${runName(run)}`, runColor(run, i)), facets: facets() });
        data.push([run.cols.x, run.cols.y]);
      });
      const groups = referenceGroups(runs);
      for (const g of groups) {
        series.push({ ...(groups.length > 1
          ? seriesOpts(`desired · run ${g.run.id}`, runColor(g.owner, g.index), { ref: true, dash: MULTI_REF_DASH })
          : seriesOpts('desired x_r, y_r', MULTI_REF_GREYS[0], { ref: true, dash: REF_DASH })), facets: facets() });
        data.push([g.run.desired.x, g.run.desired.y]);
      }
    }
    for (const s of series.slice(1)) s.paths = uPlot.paths.linear();
    let bounds = bboxOf(data.slice(1));
    // While a route is edited on the preview, the view only grows (a click must not move the
    // plot under the pointer); clearing the route starts it afresh.
    if (editor?.active && !runs[0]?.id) {
      if (editor.points.length) {
        const b = bboxOf([[editor.points.map((p) => p[0]), editor.points.map((p) => p[1])]]);
        const grown = [Math.min(bounds[0], b[0]), Math.max(bounds[1], b[1]), Math.min(bounds[2], b[2]), Math.max(bounds[3], b[3])];
        // A route begun by clicks grows from the empty plot's [-1, 1]².
        const from = editBounds ?? (editor.points.length <= 1 ? [-1, 1, -1, 1] : grown);
        bounds = [Math.min(from[0], grown[0]), Math.max(from[1], grown[1]), Math.min(from[2], grown[2]), Math.max(from[3], grown[3])];
      }
      editBounds = editor.points.length ? bounds : null;
    } else editBounds = null;
    return {
      signature: `4a|${series.map((s) => s.label).join('|')}`,
      points: runs[0]?.sampleCount ?? 0,
      comparePoints: runs[1]?.sampleCount ?? 0,
      runPoints: sampleCounts(runs),
      runs: runs.length,
      data,
      resetScales: false,
      afterData: (u) => equalAxes(u, bounds),
      opts: {
        mode: 2,
        series,
        scales: { x: { time: false, auto: false }, y: { auto: false } },
        axes: [{ label: 'x [m]' }, { label: 'y [m]', size: 50 }],
        legend: { live: false },
        cursor: { drag: { x: false, y: false }, points: { show: false } },
        hooks: { draw: [poseHook] },
      },
    };
  };
  describe.setPrediction = (value) => { predicted = value; };
  describe.setEditor = (value) => { editor = value; };
  return describe;
}

//! One colour per parameter (up to 17), spread around the hue circle by the golden angle so that
//! neighbours in the list differ; lightness alternates so that lines of similar hue part.
export const paramColor = (i) => `hsl(${Math.round((i * 137.508) % 360)}, 70%, ${i % 2 ? 34 : 46}%)`;

//! The swarm of the current run: the band between the best and worst personal best with the mean
//! (log scale), and the diversity on a second axis. x is t online, the PSO iteration offline.
function swarmFigure(caption) {
  let xEnd = 1;
  return (runs) => {
    const run = runs[0];
    const offline = run?.mode === 'offline';
    const w = run?.swarm;
    const x = w ? w.x : [];
    const series = [
      { label: offline ? 'iteration' : 't [s]', value: (u, v) => fmt(v) },
      { ...seriesOpts('worst', '#d4a000', { width: 1 }), scale: 'y' },
      { ...seriesOpts('mean', '#7c3aed', { width: 1.5, dash: [5, 3] }), scale: 'y' },
      { ...seriesOpts('best', COLOR.cost, { width: 2 }), scale: 'y' },
      { ...seriesOpts('diversity', '#0f766e', { width: 1.5 }), scale: 'div' },
    ];
    const data = [x, w ? positive(w.worst) : [], w ? positive(w.mean) : [], w ? positive(w.best) : [], w ? w.diversity : []];
    xEnd = offline ? Math.max(1, run?.config?.pso?.iterations ?? 1) : Math.max(1, run?.config?.trajectory?.duration ?? 1);
    if (caption) {
      caption.textContent = !run?.id ? '(best, mean, worst personal best; log scale · diversity, right axis)'
        : offline ? `(${runName(run)}, per PSO iteration: personal bests' fitness, log scale · diversity, right axis)`
          : `(${runName(run)}, per sample: personal bests' predicted horizon cost, log scale · diversity, right axis)`;
    }
    return {
      axis: offline ? 'iteration' : 'time',
      drawn: run ? [run] : [],
      signature: `swarm|${offline ? 'offline' : 'online'}`,
      points: x.length,
      runPoints: String(x.length),
      runs: run?.id ? 1 : 0,
      data,
      opts: {
        series,
        bands: [{ series: [1, 3], fill: 'rgba(176, 58, 46, 0.12)' }],
        scales: {
          x: { time: false, range: (u, min, max) => [offline ? 1 : 0, Math.max(xEnd, max ?? 0, offline ? 2 : 0)] },
          y: { distr: 3, log: 10, range: logRange },
          div: { range: (u, min, max) => [0, Math.max(0.05, (max ?? 0) * 1.1)] },
        },
        axes: [{ label: offline ? 'PSO iteration' : 't [s]' },
          { label: 'fitness', size: 56, splits: decades, values: decadeLabel, scale: 'y' },
          { label: 'diversity [box widths]', side: 1, scale: 'div', size: 56, grid: { show: false } }],
        cursor: offline ? {} : { sync: { key: SYNC.key } },
        legend: { live: true },
      },
    };
  };
}

//! The weights that drive the current run over time (online: the global best at each sample;
//! offline: at each PSO iteration), one line per parameter, named from GET /api/controllers.
function weightsFigure(names, caption) {
  let xEnd = 1;
  return (runs) => {
    const run = runs[0];
    const offline = run?.mode === 'offline';
    const kind = run?.kind ?? 'cdnc';
    const w = run?.swarm;
    const count = w?.weights.find((v) => v.length)?.length ?? names.get(kind)?.length ?? 0;
    const labels = Array.from({ length: count }, (_, i) => names.get(kind)?.[i] ?? `w${i + 1}`);
    const series = [{ label: offline ? 'iteration' : 't [s]', value: (u, v) => fmt(v) },
      ...labels.map((label, i) => seriesOpts(label, paramColor(i), { width: 1.4 }))];
    const data = [w ? w.x : [], ...labels.map((_, i) => (w ? w.weights.map((v) => v[i] ?? null) : []))];
    xEnd = offline ? Math.max(1, run?.config?.pso?.iterations ?? 1) : Math.max(1, run?.config?.trajectory?.duration ?? 1);
    if (caption) {
      caption.textContent = !run?.id ? '(the global best, as it drives the robot)'
        : offline ? `(${runName(run)}: the global best after each PSO iteration; the last drives the run)`
          : `(${runName(run)}: the global best that drives each sample)`;
    }
    return {
      axis: offline ? 'iteration' : 'time',
      drawn: run ? [run] : [],
      signature: `weights|${offline ? 'offline' : 'online'}|${kind}|${labels.join(',')}`,
      points: w ? w.x.length : 0,
      runPoints: String(w ? w.x.length : 0),
      runs: run?.id ? 1 : 0,
      data,
      opts: {
        series,
        scales: { x: { time: false, range: (u, min, max) => [offline ? 1 : 0, Math.max(xEnd, max ?? 0, offline ? 2 : 0)] } },
        axes: [{ label: offline ? 'PSO iteration' : 't [s]' }, { label: 'value', size: 56 }],
        cursor: offline ? {} : { sync: { key: SYNC.key } },
        legend: { live: true },
      },
    };
  };
}

//! All seven figures of the page, keyed by their data-figure id.
export class Figures {
  constructor(root) {
    this.items = {};
    this.names = new Map();   // kind → parameter names (GET /api/controllers)
    this.onInspect = null;    // (x, axis 'time' | 'iteration', pinned) from any figure's cursor
    for (const panel of root.querySelectorAll('[data-figure]')) {
      const id = panel.dataset.figure;
      const caption = panel.querySelector('[data-caption-note]');
      const describe = id === '4a' ? pathFigure() : id === '8' ? performanceFigure(root.querySelector('[data-fig8-mode]'))
        : id === 'swarm' ? swarmFigure(caption) : id === 'weights' ? weightsFigure(this.names, caption) : timeFigure(id);
      const figure = new Figure(panel, describe);
      figure.onInspect = (x, axis, pinned) => this.onInspect?.(x, axis, pinned);
      this.items[id] = figure;
    }
  }

  //! The parameter names of each kind, from GET /api/controllers.
  setCatalogue(controllers) {
    for (const c of controllers ?? []) this.names.set(c.kind, c.parameters ?? []);
  }

  //! Draws the shown runs (at most MAX_RUNS; the first is the current run) in every figure.
  update(runs) {
    const list = runs.filter(Boolean).slice(0, MAX_RUNS);
    for (const f of Object.values(this.items)) f.update(list);
  }

  //! Draws the path editor's points on 4a (paths.js) while it is open.
  setPathEditor(editor) { this.items['4a']?.describe.setEditor?.(editor); }

  //! Draws on 4a the predicted path of `run`'s sample at `at` ({x, axis} from a figure's cursor,
  //! or null); the panel's data-prediction-at is that sample's time, absent when none is drawn.
  showPrediction(run, at) {
    const f = this.items['4a'];
    if (!f) return;
    const p = at?.axis === 'time' && run ? run.planAt(at.x) : null;
    const key = p ? `${run.id}|${p.t}|${p.index}` : '';
    if (key === this.predictionKey) return;
    this.predictionKey = key;
    f.describe.setPrediction?.(p ? { run, p } : null);
    if (p) f.panel.dataset.predictionAt = String(p.t);
    else delete f.panel.dataset.predictionAt;
    f.u?.redraw(false, false);
  }

  png(id) { return this.items[id].png(); }

  //! The ids of the runs figure `id` draws now (for the PNG's file name).
  drawnIds(id) { return (this.items[id].drawnRuns ?? []).map((r) => r.id); }
}
