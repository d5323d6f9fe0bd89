// All the figures of the page, keyed by their panel's data-figure id: the paper's figures 4–8 as
// uPlot charts of up to four Runs (time.js, path.js), and two of the swarm (its fitness band and
// diversity; the driving weights) for the current run (swarm.js).

import { Figure } from './chart.js';
import { MAX_RUNS, PREDICTION_COLOR, runColor, runName } from './colors.js';
import { noSwarmReason } from '../run.js';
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
      figure.onInspect = (x, axis, pinned) => this.onInspect?.(x, axis, pinned, panel);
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
    // The swarm and weights figures of a run without a swarm (MPC's default weights) say why.
    const why = noSwarmReason(list[0]);
    for (const id of ['swarm', 'weights']) {
      const panel = this.items[id]?.panel;
      const slot = panel?.querySelector('[data-nothing-why]');
      if (!slot) continue;
      slot.hidden = !why;
      slot.textContent = why ?? '';
      panel.dataset.nothing = why ? 'true' : 'false';
      panel.querySelector('.plot').hidden = Boolean(why);
    }
    for (const f of Object.values(this.items)) f.update(list);
  }

  //! Draws the path editor's points on 4a (paths.js) while it is open.
  setPathEditor(editor) { this.items['4a']?.describe.setEditor?.(editor); }

  //! Draws on 4a the predicted path of every shown run (`runs`, the first the current run) at the
  //! sample of `at` ({x, axis} from a figure's cursor, or null), each in its run's colour (magenta
  //! for a run alone), and names them in the legend under 4a. The panel's data-prediction-at is
  //! the first drawn sample's time, absent when none is; data-predictions lists `id:t` of each.
  showPrediction(runs, at) {
    const f = this.items['4a'];
    if (!f) return;
    const list = (Array.isArray(runs) ? runs : [runs]).filter(Boolean);
    const multi = list.length > 1;
    const drawn = at?.axis === 'time' ? list.map((run, i) => {
      const p = run.planAt(at.x);
      return p ? { run, p, color: multi ? runColor(run, i) : PREDICTION_COLOR } : null;
    }).filter(Boolean) : [];
    const key = drawn.map((q) => `${q.run.id}|${q.p.t}|${q.p.index}|${q.color}`).join(';');
    if (key === this.predictionKey) return;
    this.predictionKey = key;
    f.describe.setPrediction?.(drawn);
    if (drawn.length) {
      f.panel.dataset.predictionAt = String(drawn[0].p.t);
      f.panel.dataset.predictions = drawn.map((q) => `${q.run.id}:${q.p.t}`).join(',');
    } else {
      delete f.panel.dataset.predictionAt;
      delete f.panel.dataset.predictions;
    }
    const legend = f.panel.querySelector('[data-plan-legend]');
    if (legend) {
      legend.hidden = !drawn.length;
      legend.replaceChildren(...drawn.map((q) => {
        const item = document.createElement('span');
        item.dataset.runId = q.run.id;
        const dash = document.createElement('span');
        dash.className = 'dash';
        dash.style.borderTopColor = q.color;
        item.append(dash, `${q.run.kind === 'mpc' ? 'plan' : 'prediction'} · ${runName(q.run)} at t = ${q.p.t.toFixed(2)} s`);
        return item;
      }));
    }
    f.u?.redraw(false, false);
  }

  //! The marked time t [s] (pinned, or the timeline's; null: none): a line on every time figure,
  //! and on 4a each run's pose at that time instead of its last.
  setTime(t) {
    for (const f of Object.values(this.items)) f.setMarker(t);
    const f = this.items['4a'];
    if (f?.describe.setTime?.(t)) f.u?.redraw(false, false);
  }

  png(id) { return this.items[id].png(); }

  //! The ids of the runs figure `id` draws now (for the PNG's file name).
  drawnIds(id) { return (this.items[id].drawnRuns ?? []).map((r) => r.id); }
}
