// Figure 4a: the x–y paths of the shown runs over their desired path, with equal metres per pixel
// on both axes, a triangle at each run's latest pose, the path editor's points while a route is
// edited, and the predicted path of a hovered or pinned time.

import uPlot from '../../vendor/uPlot.esm.js';
import { COLOR, MULTI_REF_DASH, MULTI_REF_GREYS, PREDICTION_COLOR, PREDICTION_DASH, REF_DASH, runColor, runName } from './colors.js';
import { referenceGroups, seriesOpts } from './series.js';
import { runCounts } from './telemetry.js';
import { sampleAt } from '../run.js';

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

//! [x0, x1, y0, y1] of the finite points of the [xs, ys] pairs, or [-1, 1, -1, 1] when none.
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
function drawPrediction(u, run, p, color = PREDICTION_COLOR) {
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
  // A white halo under the dashes sets the plan apart from a run's own line of the same colour.
  ctx.strokeStyle = 'rgba(255, 255, 255, 0.85)';
  ctx.lineWidth = 5 * dpr;
  ctx.stroke();
  ctx.setLineDash(PREDICTION_DASH.map((d) => d * dpr));
  ctx.strokeStyle = color;
  ctx.lineWidth = 2.5 * dpr;
  ctx.stroke();
  ctx.restore();
  if (k >= 0) drawPose(u, run.cols.x[k], run.cols.y[k], run.cols.theta[k], color, 9);
}

//! Figure 4a's describe(runs), with setPrediction() and setEditor() for what it draws over the runs.
export function pathFigure() {
  let shown = [];
  let predicted = [];       // [{run, p, color}] to draw: one a shown run that has a plan or prediction there
  let editor = null;        // the path editor, whose points are drawn while it is open
  let editBounds = null;    // the view while a route is edited: [x0, x1, y0, y1]
  let time = null;          // the marked time [s]: the poses are drawn there (null: at each run's last sample)
  let epoch = -1;           // the editor's route the view was fitted to (a new route is fitted afresh)
  const poseHook = (u) => {
    // Over a shown run the route being edited brings its own reference (the preview draws it as the desired path).
    editor?.draw(u, { reference: Boolean(shown[0]?.id) });
    for (const q of predicted) drawPrediction(u, q.run, q.p, q.color);
    // The current run's triangle last, on top.
    for (let i = shown.length - 1; i >= 0; i--) {
      const run = shown[i];
      if (!run.sampleCount) continue;
      const k = time == null ? run.sampleCount - 1 : sampleAt(run, time);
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
    // While a route is edited on the preview by clicks, the view only grows (a click must not
    // move the plot under the pointer); a route replaced (example, CSV, clear, a reopened run) or
    // the "fit" button fits the view to the route afresh.
    if (editor && editor.viewEpoch !== epoch) { epoch = editor.viewEpoch; editBounds = null; }
    if (editor?.active && !runs[0]?.id) {
      if (editor.points.length) {
        const b = bboxOf([[editor.points.map((p) => p[0]), editor.points.map((p) => p[1])]]);
        const grown = [Math.min(bounds[0], b[0]), Math.max(bounds[1], b[1]), Math.min(bounds[2], b[2]), Math.max(bounds[3], b[3])];
        // A route begun by clicks grows from the empty plot's [-1, 1]².
        const from = editBounds ?? (editor.points.length <= 1 ? [-1, 1, -1, 1] : b);
        bounds = [Math.min(from[0], grown[0]), Math.max(from[1], grown[1]), Math.min(from[2], grown[2]), Math.max(from[3], grown[3])];
      }
      editBounds = editor.points.length ? bounds : null;
    } else editBounds = null;
    return {
      signature: `4a|${series.map((s) => s.label).join('|')}`,
      counts: runCounts(runs),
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
  describe.setPrediction = (value) => { predicted = value ?? []; };
  describe.setEditor = (value) => { editor = value; };
  //! Draws the poses at time t [s] (null: at the runs' last samples); true when that changed.
  describe.setTime = (t) => { const changed = t !== time; time = t; return changed; };
  //! The "fit" button: the next draw fits the view to what is drawn (the route, the runs).
  describe.fit = () => { editBounds = null; if (editor) epoch = editor.viewEpoch; };
  return describe;
}
