// The address of the view: `#run=ID` for one run, `#runs=ID,ID,…&colours=S,S,…` for several, so
// that a reload or a shared link shows the same runs in the same colours.

import { MAX_RUNS } from '../figures/colors.js';

//! The address of a view: `#run=ID`, or `#runs=ID,…&colours=S,…`, with `&t=T` (the timeline's
//! time [s]) when given; '' for no run.
export function hashOf(shown, t = null) {
  if (!shown.length) return '';
  const ids = shown.map((r) => r.id).join(',');
  // The colour slots go into the address too, so that a reload keeps every run's colour.
  const slots = shown.map((r) => r.colorSlot).join(',');
  const time = Number.isFinite(t) ? `&t=${Number(t.toFixed(3))}` : '';
  return shown.length > 1 ? `#runs=${encodeURIComponent(ids)}&colours=${slots}${time}` : `#run=${encodeURIComponent(shown[0].id)}${time}`;
}

//! The ids an address names ('' for none), to tell a new view from the same one.
export function idsOf(hash = location.hash) {
  const view = readHash(hash);
  return view?.ids ? view.ids.join(',') : view?.id ?? '';
}

//! Writes the shown runs (the first is the current run) into the address. Another set of runs is
//! a new history entry (Back returns to the view before); the same runs (their colours, the
//! timeline's time) replace the entry.
export function writeHash(shown, { t = null, push = true } = {}) {
  const next = hashOf(shown, t);
  if ((location.hash || '') === next) return;
  const url = next || `${location.pathname}${location.search}`;
  if (push && idsOf(next) !== idsOf()) history.pushState(null, '', url);
  else history.replaceState(null, '', url);
}

//! The view the address asks for: {ids, slots} for `#runs=` (slots null unless they are distinct
//! valid slots, one a run), {id} for `#run=`, or null.
export function readHash(hash = location.hash) {
  if (!hash) return null;
  const many = hash.match(/runs=([^&]+)/);
  if (many) {
    const ids = decodeURIComponent(many[1]).split(',').filter(Boolean).slice(0, MAX_RUNS);
    const slots = (hash.match(/colours=([\d,]+)/)?.[1] ?? '').split(',').map(Number);
    const valid = slots.length === ids.length && new Set(slots).size === slots.length && slots.every((c) => c >= 0 && c < MAX_RUNS);
    return { ids, slots: valid ? slots : null, t: timeOf(hash) };
  }
  const one = hash.match(/[#&]run=([^&]+)/);
  return one ? { id: decodeURIComponent(one[1]), t: timeOf(hash) } : null;
}

//! The time `t=` of an address [s], or null.
export function timeOf(hash = location.hash) {
  const m = hash.match(/[#&]t=([0-9.eE+-]+)/);
  const t = m ? Number(m[1]) : NaN;
  return Number.isFinite(t) && t >= 0 ? t : null;
}
