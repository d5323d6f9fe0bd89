// The optimiser comparison's two figures (POST /api/optimizers, docs/tuning.md "Optimisers
// compared"): the convergence curves, best so far against evaluations (median line, q1–q3 band,
// one colour per optimiser, log MSE), and the ECDF of the final MSE over seeds (a step per run).

import uPlot from '../../vendor/uPlot.esm.js';
import { RUN_COLORS } from './colors.js';

//! One colour per optimiser, by its place in the summary (the runs' palette).
export const optimizerColor = (index) => RUN_COLORS[index % RUN_COLORS.length];

const finite = (v) => (v != null && Number.isFinite(v) && v > 0 ? v : null);

//! uPlot's series and data of the convergence figure: x the summary's grid, then per optimiser
//! its q1, median and q3 (the band drawn between q1 and q3).
export function convergenceData(summary) {
  const data = [summary.grid];
  const series = [{ label: 'evaluations' }];
  const bands = [];
  summary.optimizers.forEach((o, i) => {
    const color = optimizerColor(i);
    const first = data.length;
    data.push(o.curve.q1.map(finite), o.curve.median.map(finite), o.curve.q3.map(finite));
    series.push({ label: `${o.optimizer} q1`, stroke: color, width: 0, points: { show: false } },
      { label: `${o.optimizer} median`, stroke: color, width: 2 },
      { label: `${o.optimizer} q3`, stroke: color, width: 0, points: { show: false } });
    bands.push({ series: [first + 2, first], fill: `${color}33` });
  });
  return { data, series, bands };
}

//! The ECDF: per optimiser its sorted final MSEs against i/n, on one x axis of every value.
export function ecdfData(summary) {
  const xs = [...new Set(summary.optimizers.flatMap((o) => o.final_mse.map(finite).filter((v) => v != null)))]
    .sort((a, b) => a - b);
  const data = [xs];
  const series = [{ label: 'final MSE' }];
  summary.optimizers.forEach((o, i) => {
    const sorted = o.final_mse.map(finite).filter((v) => v != null).sort((a, b) => a - b);
    const n = o.final_mse.length;
    data.push(xs.map((x) => sorted.filter((v) => v <= x).length / n));
    series.push({ label: o.optimizer, stroke: optimizerColor(i), width: 2, paths: uPlot.paths.stepped({ align: 1 }) });
  });
  return { data, series };
}

//! Draws both figures into `convergenceEl` and `ecdfEl` (replacing what they held); returns the
//! two uPlot instances.
export function drawOptimizerFigures(summary, convergenceEl, ecdfEl, width = 560) {
  convergenceEl.replaceChildren();
  ecdfEl.replaceChildren();
  const c = convergenceData(summary);
  const convergence = new uPlot({
    width, height: 280, title: 'Best so far against evaluations (median, q1–q3)',
    scales: { x: { time: false }, y: { distr: 3 } },
    axes: [{ label: 'evaluations' }, { label: 'MSE' }],
    series: c.series, bands: c.bands,
  }, c.data, convergenceEl);
  const e = ecdfData(summary);
  const ecdf = new uPlot({
    width, height: 240, title: 'ECDF of the final MSE over seeds',
    scales: { x: { time: false, distr: 3 }, y: { range: [0, 1] } },
    axes: [{ label: 'final MSE' }, { label: 'fraction of seeds' }],
    series: e.series,
  }, e.data, ecdfEl);
  convergenceEl.dataset.optimizers = String(summary.optimizers.length);
  return [convergence, ecdf];
}
