// The downloads: the current run's CSV and JSON links once it is done, each figure's PNG, and the
// scorecard's CSV.

import * as api from '../api.js';
import { el } from './dom.js';

//! Saves `href` as the file `name`.
export function download(href, name) {
  const a = document.createElement('a');
  a.href = href;
  a.download = name;
  document.body.append(a);
  a.click();
  a.remove();
}

//! Saves `blob` as the file `name` (its object URL is freed once the download has it).
export function downloadBlob(blob, name) {
  const url = URL.createObjectURL(blob);
  download(url, name);
  setTimeout(() => URL.revokeObjectURL(url), 10000);
}

//! Links CSV and JSON to the current run `run` once it is done (disabled before); with `multi`
//! runs shown, says whose they are.
export function renderDownloads(run, multi) {
  const ready = run && run.status === 'done';
  for (const [a, url, ext] of [[el.csv, api.csvUrl, 'csv'], [el.json, api.jsonUrl, 'json']]) {
    if (ready) {
      a.href = url(run.id);
      a.download = `cdnc-run-${run.id}.${ext}`;
      a.removeAttribute('aria-disabled');
    } else {
      a.removeAttribute('href');
      a.setAttribute('aria-disabled', 'true');
    }
  }
  el.downloadRun.textContent = multi && run ? `run ${run.id}:` : '';
}

//! The PNG button of every figure and the scorecard's CSV button.
export function mountDownloads(figures, scorecard) {
  for (const button of document.querySelectorAll('[data-figure] [data-action="png"]')) {
    button.addEventListener('click', () => {
      const id = button.closest('[data-figure]').dataset.figure;
      // Named after the runs the figure draws (figure 8, swarm and weights may draw fewer).
      const ids = figures.drawnIds(id);
      download(figures.png(id), `cdnc-run-${ids.join('-') || 'preview'}-fig${id}.png`);
    });
  }
  el.scorecardCsv.addEventListener('click', () => {
    downloadBlob(new Blob([scorecard.csv()], { type: 'text/csv' }), scorecard.fileName());
  });
}
