// The two figures of the swarm that tunes the current run: its fitness band and diversity, and the
// weights that drive the robot. x is t [s] online and the PSO iteration offline. A run tuned by a
// pagmo optimiser (tuning.optimizer) shows its population under its own name (run.js, searchWords).

import { COLOR, paramColor, runName } from './colors.js';
import { SYNC, decadeLabel, decades, fmt, logRange, positive, seriesOpts, xEnd, xRange } from './series.js';
import { currentRunCounts } from './telemetry.js';
import { searchWords } from '../run.js';

//! The swarm of the current run: the band between the best and worst personal best with the mean
//! (log scale), and the diversity on a second axis. x is t online, the PSO iteration offline.
//! A pagmo optimiser's run (tuning.optimizer) draws its population the same way, named for what
//! it is: best = the incumbent, the population's mean and worst, x its generation offline.
export function swarmFigure(caption) {
  let end = 1;
  const title = caption?.parentElement?.querySelector('[data-caption-title]');
  return (runs) => {
    const run = runs[0];
    const offline = run?.mode === 'offline';
    const words = searchWords(run);
    const pso = words.optimizer === 'pso';
    const w = run?.swarm;
    const x = w ? w.x : [];
    const series = [
      { label: offline ? (pso ? 'iteration' : 'generation') : 't [s]', value: (u, v) => fmt(v) },
      { ...seriesOpts('worst', '#d4a000', { width: 1 }), scale: 'y' },
      { ...seriesOpts('mean', '#7c3aed', { width: 1.5, dash: [5, 3] }), scale: 'y' },
      { ...seriesOpts('best', COLOR.cost, { width: 2 }), scale: 'y' },
      { ...seriesOpts('diversity', '#0f766e', { width: 1.5 }), scale: 'div' },
    ];
    const data = [x, w ? positive(w.worst) : [], w ? positive(w.mean) : [], w ? positive(w.best) : [], w ? w.diversity : []];
    end = xEnd(run ? [run] : [], offline);
    if (title && title.textContent !== words.title) title.textContent = words.title;
    if (caption) {
      caption.textContent = !run?.id ? '(best, mean, worst personal best; log scale · diversity, right axis)'
        : pso ? (offline ? `(${runName(run)}, per PSO iteration: personal bests' fitness, log scale · diversity, right axis)`
          : `(${runName(run)}, per sample: personal bests' predicted horizon cost, log scale · diversity, right axis)`)
          : offline ? `(${runName(run)}, per ${words.step}: best = the incumbent, the population's mean and worst fitness, log scale · diversity, right axis)`
            : `(${runName(run)}, per sample: predicted horizon cost, best = the incumbent, the population's mean and worst, log scale · diversity, right axis)`;
    }
    return {
      axis: offline ? 'iteration' : 'time',
      drawn: run ? [run] : [],
      signature: `swarm|${offline ? 'offline' : 'online'}|${words.optimizer}`,
      counts: currentRunCounts(run, x.length),
      data,
      opts: {
        series,
        bands: [{ series: [1, 3], fill: 'rgba(176, 58, 46, 0.12)' }],
        scales: {
          x: { time: false, range: xRange(offline, () => end) },
          y: { distr: 3, log: 10, range: logRange },
          div: { range: (u, min, max) => [0, Math.max(0.05, (max ?? 0) * 1.1)] },
        },
        axes: [{ label: offline ? words.step : 't [s]' },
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
export function weightsFigure(names, caption) {
  let end = 1;
  return (runs) => {
    const run = runs[0];
    const offline = run?.mode === 'offline';
    const kind = run?.kind ?? 'cdnc';
    const words = searchWords(run);
    const w = run?.swarm;
    const count = w?.weights.find((v) => v.length)?.length ?? names.get(kind)?.length ?? 0;
    const labels = Array.from({ length: count }, (_, i) => names.get(kind)?.[i] ?? `w${i + 1}`);
    const series = [{ label: offline ? (words.optimizer === 'pso' ? 'iteration' : 'generation') : 't [s]', value: (u, v) => fmt(v) },
      ...labels.map((label, i) => seriesOpts(label, paramColor(i), { width: 1.4 }))];
    const data = [w ? w.x : [], ...labels.map((_, i) => (w ? w.weights.map((v) => v[i] ?? null) : []))];
    end = xEnd(run ? [run] : [], offline);
    if (caption) {
      caption.textContent = !run?.id ? '(the global best, as it drives the robot)'
        : offline ? `(${runName(run)}: the ${words.best} after each ${words.step}; the last drives the run)`
          : `(${runName(run)}: the ${words.best} that drives each sample)`;
    }
    return {
      axis: offline ? 'iteration' : 'time',
      drawn: run ? [run] : [],
      signature: `weights|${offline ? 'offline' : 'online'}|${kind}|${labels.join(',')}|${words.optimizer}`,
      counts: currentRunCounts(run, w ? w.x.length : 0),
      data,
      opts: {
        series,
        scales: { x: { time: false, range: xRange(offline, () => end) } },
        axes: [{ label: offline ? words.step : 't [s]' }, { label: 'value', size: 56 }],
        cursor: offline ? {} : { sync: { key: SYNC.key } },
        legend: { live: true },
      },
    };
  };
}
