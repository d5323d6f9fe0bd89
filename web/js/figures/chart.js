// One figure: a uPlot chart in its page panel, sized to the panel, remade when its series change
// and fed new data otherwise, reporting the x under the cursor (hover) or clicked (pin).

import uPlot from '../../vendor/uPlot.esm.js';
import { figurePng } from './png.js';
import { countDraw, report } from './telemetry.js';

//! A series' legend swatch style: dotted for short dashes, dashed for long, else solid.
export function legendDash(u, i) {
  const dash = u.series[i]?.dash;
  if (!Array.isArray(dash) || !dash.length) return 'solid';
  return dash[0] <= 3 ? 'dotted' : 'dashed';
}

//! One chart in one panel; `describe(runs)` returns its series, data and axes.
export class Figure {
  constructor(panel, describe) {
    this.panel = panel;
    this.plotEl = panel.querySelector('.plot');
    this.describe = describe;
    this.u = null;
    this.signature = '';
    this.marker = null;       // x [s] of the pinned time or the timeline, drawn as a line on time figures
    new ResizeObserver(() => this.resize()).observe(this.plotEl);
  }

  size() {
    const width = Math.max(200, Math.floor(this.plotEl.clientWidth));
    const square = this.panel.dataset.figure === '4a';
    const phone = window.innerWidth < 900;
    const height = square ? Math.round(Math.min(Math.max(width * (phone ? 0.9 : 1.02), 260), 640)) : phone ? 210 : 230;
    return { width, height };
  }

  resize() {
    if (!this.u) return;
    const s = this.size();
    if (s.width !== this.u.width || s.height !== this.u.height) {
      this.u.setSize(s);
      this.afterData?.(this.u);
    }
  }

  //! Redraws from the shown runs (first = the current run); an empty list draws empty axes.
  update(runs) {
    const d = this.describe(runs);
    this.axis = d.axis ?? null;   // 'time' (x = t [s]), 'iteration' (x = PSO iteration) or null
    if (d.signature !== this.signature || !this.u) {
      this.u?.destroy();
      this.signature = d.signature;
      const opts = { ...this.size(), ...d.opts };
      // The legend's swatches show each line's dashes (τ_l dashed beside τ_r solid), as the PNG does.
      opts.legend = { ...(opts.legend ?? {}), markers: { ...(opts.legend?.markers ?? {}), dash: legendDash } };
      // Hovering reports the x under the cursor, a click pins it (Figures.onInspect).
      const inspect = (u, pinned) => {
        const i = u.cursor.idx;
        if (this.axis && i != null && u.data[0][i] != null) this.onInspect?.(u.data[0][i], this.axis, pinned);
      };
      opts.hooks = { ...(opts.hooks ?? {}), draw: [...(opts.hooks?.draw ?? []), (u) => this.drawMarker(u), () => countDraw(this.panel)],
        setCursor: [...(opts.hooks?.setCursor ?? []), (u) => inspect(u, false)],
        ready: [...(opts.hooks?.ready ?? []), (u) => u.over.addEventListener('click', () => inspect(u, true))] };
      this.afterData = d.afterData;
      this.u = new uPlot(opts, d.data, this.plotEl);
    } else {
      this.afterData = d.afterData;
      this.u.setData(d.data, d.resetScales ?? true);
    }
    this.afterData?.(this.u);
    this.drawnRuns = (d.drawn ?? runs).filter((r) => r?.id);
    report(this.panel, d.counts);
  }

  //! Sets the marked time (null: none) and redraws: the line stays when the pointer leaves.
  setMarker(x) {
    if (x === this.marker) return;
    this.marker = x;
    if (x == null) delete this.panel.dataset.marker; else this.panel.dataset.marker = String(x);
    this.u?.redraw(false, false);
  }

  //! The marked time as a solid grey line over a time figure's plot.
  drawMarker(u) {
    if (this.marker == null || this.axis !== 'time') return;
    const x = u.valToPos(this.marker, 'x', true);
    if (!(x >= u.bbox.left && x <= u.bbox.left + u.bbox.width)) return;
    const ctx = u.ctx;
    ctx.save();
    ctx.setLineDash([]);          // uPlot leaves the last series' dash set
    ctx.strokeStyle = '#111827';
    ctx.lineWidth = 1.5 * (devicePixelRatio || 1);
    ctx.beginPath();
    ctx.moveTo(x, u.bbox.top);
    ctx.lineTo(x, u.bbox.top + u.bbox.height);
    ctx.stroke();
    ctx.restore();
  }

  //! The runs this figure draws now (the swarm and weights figures: the current run only).
  runsLabel() {
    const runs = this.drawnRuns ?? [];
    return runs.length > 1 ? `runs ${runs.map((r) => `${r.id} (${r.kind})`).join(', ')}`
      : runs.length ? `run ${runs[0].id} (${runs[0].kind})` : '';
  }

  //! The chart as a PNG data URL (png.js).
  png() { return figurePng(this.u, this.panel, this.runsLabel()); }
}
