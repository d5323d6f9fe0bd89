// What the page holds: the default configuration, the preview run, the shown runs (the first is
// the current run, the others overlays), the open event streams, the Run of each id seen, and
// the runs this page owns.
//
// `preview` is an empty run of the form's settings, shown before any run so that 4a draws the
// path. `started` holds the runs this page owns: those it started, and after a load or a reload
// those of the address that the server says are still running. Stop cancels those, and Start
// waits for them.

import { MAX_RUNS } from '../figures/colors.js';

export const state = { defaults: null, preview: null, shown: [], streams: new Map(), runs: new Map(), started: new Set() };

//! The current run (the run panel, Stop, the downloads), or null.
export const current = () => state.shown[0] ?? null;

//! Whether a shown run this page owns is still going (Start and Compare wait for it).
export const busy = () => state.shown.some((r) => state.started.has(r) && !r.finished);

//! The shown runs that Stop acts on: those this page owns and, with the current run, the rest of
//! its compare group (a group stops as a group); else the current run alone.
export function shownActive() {
  const run = current();
  const live = state.shown.filter((r) => !r.finished);
  const mine = live.filter((r) => state.started.has(r) || (run?.group != null && r.group === run.group));
  return mine.length ? mine : live.filter((r) => r === run);
}

//! Shows `run` as the current run with `overlays` after it (at most MAX_RUNS in all). A run keeps
//! its colour slot while it stays shown; a newly shown one takes the first free slot.
export function setShown(run, overlays = []) {
  const next = [run, ...overlays.filter((r) => r && r !== run)].slice(0, MAX_RUNS);
  for (const r of state.shown) if (!next.includes(r)) delete r.colorSlot;
  const taken = new Set(next.map((r) => r.colorSlot).filter((c) => c != null));
  for (const r of next) {
    if (r.colorSlot != null) continue;
    let slot = 0;
    while (taken.has(slot)) slot++;
    r.colorSlot = slot;
    taken.add(slot);
  }
  state.shown = next;
}
