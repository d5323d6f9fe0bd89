// The figures over time: the paper's 4b, 5, 6a, 6b and 7 (one quantity and its reference each)
// and 8 (the cost of each sample online, the best MSE of each PSO iteration offline).
//
// Each figure is a describe(runs) function: from the shown runs (the first is the current run) it
// returns its series, data, axes and signature (a new signature makes a new chart).

import { COLOR, MULTI_REF_DASH, MULTI_REF_GREYS, OWN_DASH, runColor, runName } from './colors.js';
import { SYNC, decadeLabel, decades, fmt, joinTables, logRange, positive, referenceGroups, seriesOpts, table, xEnd, xRange } from './series.js';
import { runCounts } from './telemetry.js';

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

//! Figure `id` of TIME_FIGURES: one run in the quantities' colours, several in the runs' colours
//! with each shared reference drawn once.
export function timeFigure(id) {
  const spec = TIME_FIGURES[id];
  const own = spec.series.filter((s) => !s.ref);
  const refs = spec.series.filter((s) => s.ref);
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
      counts: runCounts(runs),
      data: joinTables(tables),
      opts: {
        series,
        scales: { x: { time: false, range: xRange(false, () => tEnd) } },
        axes: [{ label: 't [s]' }, { label: spec.y, size: 56 }],
        cursor: { sync: { key: SYNC.key } },
        legend: { live: true },
      },
    };
  };
}

//! Figure 8: the performance index of the runs tuned like the current one; `modeLabel` is the
//! caption's note, which says which and how many were left out.
export function performanceFigure(modeLabel) {
  let end = 1;
  return (runs) => {
    const mode = runs[0]?.mode ?? 'online';
    const offline = mode === 'offline';
    // A run tuned the other way has another x axis (iterations vs seconds): it is left out here.
    const drawn = runs.filter((r) => r.mode === mode);
    const xOf = (r) => (offline ? r.iter.iteration : r.cols.t);
    const yOf = (r) => positive(offline ? r.iter.best_mse : r.cols.cost);
    const count = (r) => (r.mode !== mode ? 0 : offline ? r.iter.iteration.length : r.sampleCount);
    const label = offline ? 'best MSE' : 'cost c(k)';
    const series = [{ label: offline ? 'iteration' : 't [s]', value: (u, v) => fmt(v) }];
    if (runs.length <= 1) series.push(seriesOpts(label, COLOR.cost, { points: offline }));
    else for (const r of drawn) series.push(seriesOpts(`${label} · ${runName(r)}`, runColor(r, runs.indexOf(r)), { points: offline }));
    const tables = runs.length <= 1 ? [runs[0] ? [xOf(runs[0]), yOf(runs[0])] : [[], []]] : drawn.map((r) => [xOf(r), yOf(r)]);
    const left = runs.length - drawn.length;
    modeLabel.textContent = (offline
      ? '(offline: best-so-far MSE of the cost per PSO iteration, log scale'
      : '(online: the cost c(k) of each sample, log scale') + (left ? `; ${left} run${left > 1 ? 's' : ''} tuned the other way not drawn)` : ')');
    end = xEnd(drawn, offline);
    return {
      axis: offline ? 'iteration' : 'time',
      drawn: runs.length <= 1 ? runs : drawn,
      signature: `8|${mode}|${series.map((s) => s.label).join('|')}`,
      counts: runCounts(runs, count, runs.length <= 1 ? runs.length : drawn.length),
      data: joinTables(tables),
      opts: {
        series,
        scales: {
          x: { time: false, range: xRange(offline, () => end) },
          y: { distr: 3, log: 10, range: logRange },
        },
        axes: [{ label: offline ? 'PSO iteration' : 't [s]' }, { label: offline ? 'MSE' : 'c(k)', size: 56, splits: decades, values: decadeLabel }],
        cursor: offline ? {} : { sync: { key: SYNC.key } },
        legend: { live: true },
      },
    };
  };
}
