// What every figure builds its uPlot options and data from: number formatting, one series' look,
// runs grouped by the reference they share, joined [x, ...ys] tables, the log axes with one line a
// decade, and the x range of figures over time or PSO iterations.

import uPlot from '../../vendor/uPlot.esm.js';
import { REF_DASH } from './colors.js';

export const fmt = (v) => (v == null || !Number.isFinite(v) ? '–' : Math.abs(v) >= 1e4 || (v !== 0 && Math.abs(v) < 1e-3) ? v.toExponential(2) : v.toFixed(3));
//! The time axes' cursors move together (the offline figures, over iterations, keep their own).
export const SYNC = uPlot.sync('cdnc-time');

export function seriesOpts(label, color, { ref = false, dash, width, points = false } = {}) {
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
export function referenceGroups(runs) {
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
export const table = (run, cols, x = 't') => (run ? [run.cols[x], ...cols.map((c) => run.cols[c])] : [[], ...cols.map(() => [])]);

//! Joins tables [x, ...ys] on x (uPlot.join); an empty table becomes null columns.
export function joinTables(tables) {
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

export function logRange(u, min, max) {
  if (min == null || !Number.isFinite(min) || min <= 0) return [1e-3, 1];
  return uPlot.rangeLog(min, max, 10, true);
}

// One grid line per decade: uPlot's default 1…9 minor lines turn a busy log axis into grey bands.
export function decades(u, axisIdx, min, max) {
  const out = [];
  if (!(min > 0 && max > 0)) return out;
  for (let e = Math.ceil(Math.log10(min) - 1e-9); e <= Math.floor(Math.log10(max) + 1e-9); e++) out.push(10 ** e);
  return out;
}
export const decadeLabel = (u, splits) => splits.map((v) => (v == null ? null : v >= 1e-2 && v <= 1e3 ? String(+v.toPrecision(3)) : `1e${Math.round(Math.log10(v))}`));

//! The values a log axis can draw: the positive finite ones, the others null.
export const positive = (arr) => arr.map((v) => (v > 0 && Number.isFinite(v) ? v : null));

//! The x range of a figure over t [s] (from 0) or, offline, over PSO iterations (from 1): at
//! least up to `end()`, further when the data go further. A chart outlives one describe(), so the
//! range reads the end through `end` rather than keeping the value it was made with.
export const xRange = (offline, end) => (u, min, max) => [offline ? 1 : 0, Math.max(end(), max ?? 0, offline ? 2 : 0)];

//! Where the x axis of `runs` ends at the least: their PSO iterations offline, their duration
//! online (1 when there is no run).
export const xEnd = (runs, offline) => Math.max(1, ...runs.map((r) => (offline ? r.config?.pso?.iterations ?? 1 : r.config?.trajectory?.duration ?? 1)));
