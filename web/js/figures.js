// The paper's figures 4-8 as uPlot charts, fed from Run columns.
//
// One colour per quantity in every figure: the robot's own motion (x–y, θ, v, ω) is blue, its
// reference orange; the right wheel (τ_r, ω_R) green, the left wheel (τ_l, ω_L) purple, their
// references the same hue dashed; the performance index red-brown. A comparison run is drawn in
// the same colours, faded and dotted.

import uPlot from '../vendor/uPlot.esm.js';

export const COLOR = {
  actual: '#1f6fb4',
  reference: '#e8710a',
  right: '#2a9d3a',
  left: '#8e44ad',
  cost: '#b03a2e',
};
const REF_DASH = [7, 4];
const CMP_DASH = [2, 3];
const fade = (hex) => `${hex}80`;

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

function seriesOpts(label, color, { ref = false, cmp = false, points = false } = {}) {
  return {
    label,
    stroke: cmp ? fade(color) : color,
    width: cmp ? 1.5 : ref ? 1.5 : 2,
    dash: cmp ? CMP_DASH : ref ? REF_DASH : undefined,
    spanGaps: true,
    points: { show: points, size: 5, fill: color },
    value: (u, v) => fmt(v),
  };
}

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

//! One chart in one panel; `describe(primary, compare)` returns its series, data and axes.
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

  update(primary, compare) {
    const d = this.describe(primary, compare);
    if (d.signature !== this.signature || !this.u) {
      this.u?.destroy();
      this.signature = d.signature;
      const opts = { ...this.size(), ...d.opts };
      opts.hooks = { ...(opts.hooks ?? {}), draw: [...(opts.hooks?.draw ?? []), () => this.drawn()] };
      this.afterData = d.afterData;
      this.u = new uPlot(opts, d.data, this.plotEl);
    } else {
      this.afterData = d.afterData;
      this.u.setData(d.data, d.resetScales ?? true);
    }
    this.afterData?.(this.u);
    this.panel.dataset.points = String(d.points);
    this.panel.dataset.comparePoints = String(d.comparePoints ?? 0);
  }

  drawn() {
    this.draws++;
    this.panel.dataset.draws = String(this.draws);
  }

  //! The chart as a PNG data URL: white background, title, canvas, and a legend line.
  png(runId) {
    const u = this.u;
    const canvas = u.ctx.canvas;
    const dpr = canvas.width / u.width;
    const caption = this.panel.querySelector('figcaption')?.cloneNode(true);
    caption?.querySelectorAll('.dim').forEach((n) => n.remove());
    const title = `${caption?.textContent.trim() ?? ''}${runId ? ` — run ${runId}` : ''}`;
    const legendH = 22 * dpr, titleH = 26 * dpr;
    const out = document.createElement('canvas');
    out.width = canvas.width;
    out.height = canvas.height + titleH + legendH;
    const g = out.getContext('2d');
    g.fillStyle = '#fff';
    g.fillRect(0, 0, out.width, out.height);
    g.fillStyle = '#1d2330';
    g.font = `600 ${13 * dpr}px system-ui, sans-serif`;
    g.fillText(title, 8 * dpr, 18 * dpr);
    g.drawImage(canvas, 0, titleH);
    let x = 8 * dpr;
    const y = titleH + canvas.height + 14 * dpr;
    g.font = `${12 * dpr}px system-ui, sans-serif`;
    u.series.forEach((s, i) => {
      if (i === 0 || !s.label || !s.show) return;
      const stroke = typeof s.stroke === 'function' ? s.stroke(u, i) : s.stroke;
      g.strokeStyle = stroke;
      g.lineWidth = 2 * dpr;
      g.setLineDash((s.dash ?? []).map((v) => v * dpr));
      g.beginPath(); g.moveTo(x, y - 4 * dpr); g.lineTo(x + 18 * dpr, y - 4 * dpr); g.stroke();
      g.setLineDash([]);
      g.fillStyle = '#1d2330';
      g.fillText(s.label, x + 22 * dpr, y);
      x += 22 * dpr + g.measureText(s.label).width + 14 * dpr;
    });
    return out.toDataURL('image/png');
  }
}

function timeFigure(id) {
  const spec = TIME_FIGURES[id];
  return (primary, compare) => {
    const cmpSeries = compare ? spec.series.filter((s) => !s.ref) : [];
    const series = [{ label: 't [s]', value: (u, v) => fmt(v) },
      ...spec.series.map((s) => seriesOpts(s.label, s.color, { ref: s.ref })),
      ...cmpSeries.map((s) => seriesOpts(`${s.label} (run ${compare.id})`, s.color, { cmp: true }))];
    const main = primary ? [primary.cols.t, ...spec.series.map((s) => primary.cols[s.col])] : [[], ...spec.series.map(() => [])];
    let data = main;
    if (compare) {
      const other = [compare.cols.t, ...cmpSeries.map((s) => compare.cols[s.col])];
      data = main[0].length && other[0].length ? uPlot.join([main, other]) : main[0].length ? [...main, ...cmpSeries.map(() => main[0].map(() => null))] : [other[0], ...spec.series.map(() => other[0].map(() => null)), ...other.slice(1)];
    }
    const tEnd = Math.max(primary ? primary.config.trajectory.duration : 0, compare ? compare.config.trajectory.duration : 0) || 1;
    return {
      signature: `${id}|${compare?.id ?? ''}`,
      points: primary ? primary.length : 0,
      comparePoints: compare ? compare.length : 0,
      data,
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
  return (primary, compare) => {
    const mode = primary?.mode ?? 'online';
    const offline = mode === 'offline';
    const cmp = compare && compare.mode === mode ? compare : null;
    const xOf = (r) => (offline ? r.iter.iteration : r.cols.t);
    const yOf = (r) => positive(offline ? r.iter.best_mse : r.cols.cost);
    const label = offline ? 'best MSE' : 'cost c(k)';
    const series = [{ label: offline ? 'iteration' : 't [s]', value: (u, v) => fmt(v) },
      seriesOpts(label, COLOR.cost, { points: offline })];
    let data = primary ? [xOf(primary), yOf(primary)] : [[], []];
    if (cmp) {
      series.push(seriesOpts(`${label} (run ${cmp.id})`, COLOR.cost, { cmp: true, points: offline }));
      const other = [xOf(cmp), yOf(cmp)];
      data = data[0].length && other[0].length ? uPlot.join([data, other]) : data[0].length ? [...data, data[0].map(() => null)] : [other[0], other[0].map(() => null), other[1]];
    }
    modeLabel.textContent = offline
      ? '(offline: best-so-far MSE per PSO iteration, eq. 21, log scale)'
      : '(online: per-sample cost c(k), eq. 21, log scale)';
    const xEnd = offline ? Math.max(primary?.config.pso.iterations ?? 1, cmp?.config.pso.iterations ?? 1)
      : Math.max(primary?.config.trajectory.duration ?? 1, cmp?.config.trajectory.duration ?? 0);
    return {
      signature: `8|${mode}|${cmp?.id ?? ''}`,
      points: primary ? (offline ? primary.iter.iteration.length : primary.length) : 0,
      comparePoints: cmp ? (offline ? cmp.iter.iteration.length : cmp.length) : 0,
      data,
      opts: {
        series,
        scales: {
          x: { time: false, range: (u, min, max) => [offline ? 1 : 0, Math.max(xEnd, max ?? 0, offline ? 2 : 0)] },
          y: { distr: 3, log: 10, range: logRange },
        },
        axes: [{ label: offline ? 'PSO iteration' : 't [s]' }, { label: offline ? 'MSE (eq. 21)' : 'c(k)', size: 56, splits: decades, values: decadeLabel }],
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

function pathFigure() {
  let state = { primary: null, compare: null };
  const poseHook = (u) => {
    for (const [run, color, size] of [[state.compare, fade(COLOR.actual), 9], [state.primary, COLOR.actual, 11]]) {
      if (!run || !run.length) continue;
      const k = run.length - 1;
      drawPose(u, run.cols.x[k], run.cols.y[k], run.cols.theta[k], color, size);
    }
  };
  return (primary, compare) => {
    state = { primary, compare };
    const desired = primary ? [primary.desired.x, primary.desired.y] : [[], []];
    const actual = primary ? [primary.cols.x, primary.cols.y] : [[], []];
    // The desired path is drawn last, dashed on top of the actual one, so both stay visible.
    const facets = () => [{ scale: 'x', auto: false }, { scale: 'y', auto: false }];
    const series = [{}, { ...seriesOpts('actual x, y', COLOR.actual), facets: facets() }];
    const data = [null, actual];
    if (compare) {
      series.push({ ...seriesOpts(`actual (run ${compare.id})`, COLOR.actual, { cmp: true }), facets: facets() });
      data.push([compare.cols.x, compare.cols.y]);
      if (!primary || primary.config.trajectory.kind !== compare.config.trajectory.kind) {
        series.push({ ...seriesOpts(`desired (run ${compare.id})`, COLOR.reference, { cmp: true }), facets: facets() });
        data.push([compare.desired.x, compare.desired.y]);
      }
    }
    series.push({ ...seriesOpts('desired x_r, y_r', COLOR.reference, { ref: true }), facets: facets() });
    data.push(desired);
    const pairs = data.slice(1);
    for (const s of series.slice(1)) s.paths = uPlot.paths.linear();
    const bounds = bboxOf(pairs);
    return {
      signature: `4a|${series.map((s) => s.label).join('|')}`,
      points: primary ? primary.length : 0,
      comparePoints: compare ? compare.length : 0,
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
}

//! All seven figures of the page, keyed by their data-figure id.
export class Figures {
  constructor(root) {
    this.items = {};
    for (const panel of root.querySelectorAll('[data-figure]')) {
      const id = panel.dataset.figure;
      const describe = id === '4a' ? pathFigure() : id === '8' ? performanceFigure(root.querySelector('[data-fig8-mode]')) : timeFigure(id);
      this.items[id] = new Figure(panel, describe);
    }
  }

  update(primary, compare) {
    for (const f of Object.values(this.items)) f.update(primary, compare);
  }

  png(id, runId) { return this.items[id].png(runId); }
}
