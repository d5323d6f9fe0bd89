// All the figures of the page, keyed by their panel's data-figure id: the paper's figures 4–8 as
// uPlot charts of up to four Runs (time.js, path.js), and two of the swarm (its fitness band and
// diversity; the driving weights) for the current run (swarm.js).

import { Figure } from './chart.js';
import { MAX_RUNS } from './colors.js';
import { pathFigure } from './path.js';
import { swarmFigure, weightsFigure } from './swarm.js';
import { performanceFigure, timeFigure } from './time.js';

//! All seven figures of the page, keyed by their data-figure id.
export class Figures {
  constructor(root) {
    this.items = {};
    this.names = new Map();   // kind → parameter names (GET /api/controllers)
    this.onInspect = null;    // (x, axis 'time' | 'iteration', pinned) from any figure's cursor
    for (const panel of root.querySelectorAll('[data-figure]')) {
      const id = panel.dataset.figure;
      const caption = panel.querySelector('[data-caption-note]');
      const describe = id === '4a' ? pathFigure() : id === '8' ? performanceFigure(root.querySelector('[data-fig8-mode]'))
        : id === 'swarm' ? swarmFigure(caption) : id === 'weights' ? weightsFigure(this.names, caption) : timeFigure(id);
      const figure = new Figure(panel, describe);
      figure.onInspect = (x, axis, pinned) => this.onInspect?.(x, axis, pinned);
      this.items[id] = figure;
    }
  }

  //! The parameter names of each kind, from GET /api/controllers.
  setCatalogue(controllers) {
    for (const c of controllers ?? []) this.names.set(c.kind, c.parameters ?? []);
  }

  //! Draws the shown runs (at most MAX_RUNS; the first is the current run) in every figure.
  update(runs) {
    const list = runs.filter(Boolean).slice(0, MAX_RUNS);
    for (const f of Object.values(this.items)) f.update(list);
  }

  //! Draws the path editor's points on 4a (paths.js) while it is open.
  setPathEditor(editor) { this.items['4a']?.describe.setEditor?.(editor); }

  //! Draws on 4a the predicted path of `run`'s sample at `at` ({x, axis} from a figure's cursor,
  //! or null); the panel's data-prediction-at is that sample's time, absent when none is drawn.
  showPrediction(run, at) {
    const f = this.items['4a'];
    if (!f) return;
    const p = at?.axis === 'time' && run ? run.planAt(at.x) : null;
    const key = p ? `${run.id}|${p.t}|${p.index}` : '';
    if (key === this.predictionKey) return;
    this.predictionKey = key;
    f.describe.setPrediction?.(p ? { run, p } : null);
    if (p) f.panel.dataset.predictionAt = String(p.t);
    else delete f.panel.dataset.predictionAt;
    f.u?.redraw(false, false);
  }

  png(id) { return this.items[id].png(); }

  //! The ids of the runs figure `id` draws now (for the PNG's file name).
  drawnIds(id) { return (this.items[id].drawnRuns ?? []).map((r) => r.id); }
}
