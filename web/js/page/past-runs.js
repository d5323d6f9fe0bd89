// The list of past runs (GET /api/runs, optionally by label): each with its id, controller, mode,
// status, label, time and MSE, and buttons to open it, overlay it, or show its compare group.

import * as api from '../api.js';
import { MAX_RUNS } from '../figures/colors.js';
import { tuningLabel } from '../run.js';
import { el } from './dom.js';
import { state } from './state.js';

// What the list's buttons do and what redraws the run panel: main.js sets them (runs.js opens runs).
let actions = { open: () => {}, openGroup: () => {}, render: () => {} };

//! Sets what "open", "overlay" and "group N" do, and what redraws the panel after a refresh.
export function setPastRunActions(next) { actions = next; }

// A run's tuning mode never changes: read once from its detail when the summary lacks it.
const modes = new Map();
async function modeOf(r) {
  if (r.mode) return r.mode;
  const id = String(r.id);
  if (!modes.has(id)) {
    const known = state.runs.get(id);
    // A run whose detail cannot be read shows no mode rather than an error in a list line.
    modes.set(id, known ? Promise.resolve(known.mode) : api.getRun(id).then((d) => d.config?.tuning?.mode ?? null, () => null));
  }
  return modes.get(id);
}

//! Reloads the list from the server.
export async function refreshRuns() {
  let list;
  const label = el.runsFilter.value.trim();
  try {
    list = (await api.listRuns(null, label ? { label } : {})).runs ?? [];
  } catch {
    return;   // The list keeps what it showed: an unreachable server is shown by the health line and the streams.
  }
  // A server without label filtering answers every run: the filter also holds here.
  if (label) list = list.filter((r) => r.label == null || String(r.label).includes(label));
  el.runs.replaceChildren(...(list.length ? list.map(runItem) : [emptyItem(label)]));
  actions.render();
}

//! Marks the shown runs in the list (current, compared), their live status, and whether
//! "overlay" can add one more.
export function markShown() {
  for (const li of el.runs.children) {
    const shown = state.runs.get(li.dataset.runId);
    const at = shown ? state.shown.indexOf(shown) : -1;
    li.classList.toggle('current', at === 0);
    li.classList.toggle('compared', at > 0);
    const overlay = li.querySelector('[data-action="overlay"]');
    if (overlay) overlay.disabled = at >= 0 || state.shown.length >= MAX_RUNS;
    if (shown && shown.version) li.querySelector('.st').textContent = shown.status;   // live, between refreshes
  }
}

function emptyItem(label) {
  const li = document.createElement('li');
  li.className = 'empty';
  li.textContent = label ? `no run labelled "${label}"` : 'none yet';
  return li;
}

function runItem(r) {
  const li = document.createElement('li');
  li.dataset.runId = r.id;
  const created = r.created ? new Date(typeof r.created === 'number' && r.created < 1e12 ? r.created * 1000 : r.created) : null;
  const when = created && !Number.isNaN(created.getTime()) ? created.toLocaleTimeString() : '';
  const mse = Number.isFinite(r.mse) ? `MSE ${r.mse.toPrecision(4)}` : '';
  const rms = Number.isFinite(r.metrics?.rms_position) ? `RMS ${(r.metrics.rms_position * 100).toPrecision(3)} cm` : '';
  li.innerHTML = `<span><code></code> <span class="kind"></span> <span class="mode"></span> <b class="st"></b></span><span class="btns">
    <button type="button" data-action="open">open</button>
    <button type="button" data-action="overlay" title="overlay on the shown runs (at most ${MAX_RUNS} in all)">overlay</button></span>
    <span class="meta"></span>`;
  li.querySelector('code').textContent = r.id;
  li.querySelector('.kind').textContent = r.kind ?? '';
  li.querySelector('.st').textContent = r.status;
  li.querySelector('.meta').textContent = [r.label ? `“${r.label}”` : '', when, mse, rms].filter(Boolean).join(' · ');
  if (r.label) li.dataset.label = r.label;
  const mode = li.querySelector('.mode');
  modeOf(r).then((m) => { mode.textContent = m ? tuningLabel(r.kind ?? 'cdnc', m) : ''; li.dataset.mode = m ?? ''; });
  li.querySelector('[data-action="open"]').onclick = () => actions.open(String(r.id), false);
  li.querySelector('[data-action="overlay"]').onclick = () => actions.open(String(r.id), true);
  if (r.group != null) {
    li.dataset.group = r.group;
    const b = document.createElement('button');
    b.type = 'button';
    b.dataset.action = 'open-group';
    b.title = `show the runs of compare group ${r.group} together`;
    b.textContent = `group ${r.group}`;
    b.onclick = () => actions.openGroup(r.group);
    li.querySelector('.btns').append(b);
  }
  return li;
}
