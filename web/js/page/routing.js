// The address of the view: `#run=ID` for one run, `#runs=ID,ID,…&colours=S,S,…` for several, so
// that a reload or a shared link shows the same runs in the same colours.

import { MAX_RUNS } from '../figures/colors.js';

//! Writes the shown runs (the first is the current run) into the address, without a history entry.
export function writeHash(shown) {
  const ids = shown.map((r) => r.id).join(',');
  // The colour slots go into the address too, so that a reload keeps every run's colour.
  const slots = shown.map((r) => r.colorSlot).join(',');
  history.replaceState(null, '', shown.length > 1 ? `#runs=${encodeURIComponent(ids)}&colours=${slots}` : `#run=${encodeURIComponent(shown[0].id)}`);
}

//! The view the address asks for: {ids, slots} for `#runs=` (slots null unless they are distinct
//! valid slots, one a run), {id} for `#run=`, or null.
export function readHash(hash = location.hash) {
  const many = hash.match(/runs=([^&]+)/);
  if (many) {
    const ids = decodeURIComponent(many[1]).split(',').filter(Boolean).slice(0, MAX_RUNS);
    const slots = (hash.match(/colours=([\d,]+)/)?.[1] ?? '').split(',').map(Number);
    const valid = slots.length === ids.length && new Set(slots).size === slots.length && slots.every((c) => c >= 0 && c < MAX_RUNS);
    return { ids, slots: valid ? slots : null };
  }
  const one = hash.match(/run=([^&]+)/);
  return one ? { id: decodeURIComponent(one[1]) } : null;
}
