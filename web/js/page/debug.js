// window.cdnc: a read-only handle on the page for the browser tests and for a look from the
// console. The tests read current, compare, shown, figures, pathEditor, streams and ready.

import { current, state } from './state.js';
import { requestDraw } from './scheduler.js';

//! Puts the handle on window; `ready` is the start-up's promise, set by main.js.
export function exposeDebugHandle({ figures, pathEditor, scorecard, study, timeline }) {
  window.cdnc = {
    get current() { return current(); },
    get compare() { return state.shown[1] ?? null; },
    get shown() { return [...state.shown]; },
    figures,
    pathEditor,
    scorecard,
    study,
    timeline,
    get time() { return state.time ?? null; },
    streams: state.streams,
    redraw: () => requestDraw(),
    ready: null,
  };
  return window.cdnc;
}
