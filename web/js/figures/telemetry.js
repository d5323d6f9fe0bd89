// What each figure panel says about itself in data attributes, for the browser tests and the
// console; drawing never reads them back. `data-points` is the samples drawn of the current run,
// `data-compare-points` of the first overlay, `data-run-points` of each shown run (comma-separated),
// `data-runs` the runs drawn, and `data-draws` counts uPlot's draws.

//! The counts of a figure that draws `runs` (the first is the current run), `count(run)` points
//! each; `drawn` is how many of them it draws.
export function runCounts(runs, count = (r) => r.sampleCount, drawn = runs.length) {
  return {
    points: runs[0] ? count(runs[0]) : 0,
    comparePoints: runs[1] ? count(runs[1]) : 0,
    runPoints: runs.map(count).join(','),
    runs: drawn,
  };
}

//! The counts of a figure that draws the current run alone (`run`, null before any), `points` of it.
export const currentRunCounts = (run, points) => ({ points, comparePoints: 0, runPoints: String(points), runs: run?.id ? 1 : 0 });

//! Writes a figure's counts into its panel.
export function report(panel, counts) {
  panel.dataset.points = String(counts.points);
  panel.dataset.comparePoints = String(counts.comparePoints ?? 0);
  panel.dataset.runPoints = counts.runPoints ?? '';
  panel.dataset.runs = String(counts.runs ?? 0);
}

//! Counts one more draw of the panel's chart.
export function countDraw(panel) {
  panel.dataset.draws = String((Number(panel.dataset.draws) || 0) + 1);
}
