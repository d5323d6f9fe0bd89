// The run panel: the current run's status, id, progress (tuning and playback), MSE and failure
// note, the Start, Compare and Stop buttons' states, and the key of the shown runs (colour, id,
// controller, status, MSE, "remove").

import { runColor } from '../figures/colors.js';
import { failureNote, tuningLabel } from '../run.js';
import { el } from './dom.js';
import { removeShown } from './runs.js';
import { busy, current, shownActive, state } from './state.js';

export function renderRunPanel() {
  const run = current();
  const status = run ? run.status : 'idle';
  el.status.textContent = status;
  el.status.dataset.state = status;
  el.runId.textContent = run ? `${run.id} · ${run.kind}` : '–';
  // Online the swarm tunes as the robot moves: one bar. Offline the search comes first and the
  // playback of the tuned run after it: two bars, each in its own words.
  const offline = run?.mode === 'offline';
  const iterations = run?.config?.pso?.iterations ?? 0;
  const tuned = offline ? Math.min(1, run.status === 'done' ? 1 : run.iter.iteration.length / Math.max(1, iterations)) : 0;
  const played = run ? (run.status === 'done' ? 1 : Math.min(1, run.sampleCount / Math.max(1, run.expected))) : 0;
  el.progress.value = !run ? 0 : offline ? tuned : run.displayProgress();
  el.progressLabel.textContent = !run ? 'progress' : offline
    ? `tuning ${Math.round(tuned * 100)} % · ${run.iter.iteration.length}/${iterations} PSO iterations`
    : `tuning and playback ${Math.round(run.displayProgress() * 100)} % · ${run.sampleCount}/${run.expected} samples`;
  el.playback.hidden = !offline;
  el.playbackLabel.hidden = !offline;
  el.playback.value = played;
  el.playbackLabel.textContent = offline ? `playback ${Math.round(played * 100)} % · ${run.sampleCount}/${run.expected} samples` : '';
  el.mse.textContent = run && Number.isFinite(run.mse) ? run.mse.toPrecision(4) : '–';
  if (run) {
    const parts = [tuningLabel(run.kind, run.mode)];
    if (run.error) parts.push(`error: ${run.error}`);
    el.detail.textContent = parts.join(' · ');
  }
  renderFailure(el.failure, run);
  const active = shownActive().length > 0;
  el.stop.disabled = !active;
  el.start.disabled = busy();
  el.compare.disabled = busy();
  // Focus that sat on a button now disabled would fall to the page: move it to the other one.
  if (document.activeElement === el.start && el.start.disabled && !el.stop.disabled) el.stop.focus({ preventScroll: true });
  else if (document.activeElement === el.stop && el.stop.disabled && !el.start.disabled) el.start.focus({ preventScroll: true });
}

//! The one-line explanation of a run that failed to track (or none), with its docs link.
function renderFailure(slot, run) {
  const note = failureNote(run);
  slot.hidden = !note;
  slot.dataset.reason = note?.reason ?? '';
  if (!note) { slot.replaceChildren(); return; }
  const link = document.createElement('a');
  link.href = note.href;
  link.textContent = note.linkText;
  link.target = '_blank';
  slot.replaceChildren(document.createTextNode(`${note.text} `), link);
}

//! The key of the shown runs: colour, id, controller, status and MSE; a way to remove overlays.
export function renderShown() {
  const multi = state.shown.length > 1;
  el.compareLine.hidden = !multi;
  const signature = state.shown.map((r) => `${r.id}|${r.kind}|${r.status}|${r.mse}|${Math.round(r.displayProgress() * 100)}`).join(';');
  if (el.shown.dataset.signature === signature) return;
  el.shown.dataset.signature = signature;
  el.shown.hidden = !multi;
  el.shown.replaceChildren(...(multi ? state.shown.map((run, i) => {
    const li = document.createElement('li');
    li.dataset.runId = run.id;
    li.dataset.kind = run.kind;
    li.innerHTML = `<span class="swatch" aria-hidden="true"></span><span class="who">run <code></code> · <span class="kind"></span></span>
      <span class="st"></span><span class="val"></span>
      <button type="button" class="link" data-action="remove-shown" title="stop showing this run">remove</button>`;
    li.querySelector('.swatch').style.background = runColor(run, i);
    li.querySelector('code').textContent = run.id;
    li.querySelector('.kind').textContent = run.kind;
    li.querySelector('.st').textContent = run.finished ? run.status : `${run.status} ${Math.round(run.displayProgress() * 100)} %`;
    li.querySelector('.st').dataset.state = run.status;
    li.querySelector('.val').textContent = Number.isFinite(run.mse) ? `MSE ${run.mse.toPrecision(4)}` : '';
    li.querySelector('[data-action="remove-shown"]').onclick = () => removeShown(run);
    return li;
  }) : []));
}
