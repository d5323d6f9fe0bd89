// The elements of the page that the run panel, its buttons, the downloads and the past-runs list
// use, found once: the page's markup is static, only their contents change.

export const $ = (sel) => document.querySelector(sel);

export const el = {
  form: $('[data-form]'),
  start: $('[data-action="start"]'),
  compare: $('[data-action="compare"]'),
  compareEngines: $('[data-action="compare-engines"]'),
  stop: $('[data-action="stop"]'),
  reset: $('[data-action="reset"]'),
  overlayPrevious: $('[data-overlay-previous]'),
  status: $('[data-status]'),
  progress: $('[data-progress]'),
  progressLabel: $('[data-progress-label]'),
  playback: $('[data-playback]'),
  playbackLabel: $('[data-playback-label]'),
  failure: $('[data-run-failure]'),
  runsFilter: $('[data-runs-filter]'),
  refreshRuns: $('[data-action="refresh-runs"]'),
  runId: $('[data-run-id]'),
  detail: $('[data-run-detail]'),
  mse: $('[data-mse]'),
  shown: $('[data-shown]'),
  compareLine: $('[data-compare-line]'),
  clearCompare: $('[data-action="clear-compare"]'),
  csv: $('[data-download="csv"]'),
  json: $('[data-download="json"]'),
  downloadRun: $('[data-download-run]'),
  scorecardCsv: $('[data-action="scorecard-csv"]'),
  runs: $('[data-runs]'),
  health: $('[data-health]'),
  openStudy: $('[data-action="open-study"]'),
};
