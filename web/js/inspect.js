// The side panel that shows, for a time (or offline PSO iteration) picked in any figure, the
// weights that drove the robot there and the swarm's (or a pagmo optimiser's population's) state: hovering shows it, a click pins it
// (until "unpin" or another click). The numbers come from the run's `swarm` events.

import { searchWords } from './run.js';

const fmt = (v) => (v == null || !Number.isFinite(v) ? '–' : Math.abs(v) >= 1e4 || (v !== 0 && Math.abs(v) < 1e-3) ? v.toExponential(3) : v.toPrecision(4));

export class Inspector {
  constructor(root, names) {
    this.root = root;
    this.names = names;            // kind → parameter names
    this.at = null;                // {x, axis} shown
    this.pinned = false;
    this.heading = root.querySelector('[data-inspect-at]');
    this.hint = root.querySelector('[data-inspect-hint]');
    this.state = root.querySelector('[data-inspect-swarm]');
    this.table = root.querySelector('[data-inspect-weights]');
    this.unpin = root.querySelector('[data-action="unpin"]');
    this.onRelease = null;         // told when unpin or close releases the pinned time
    const release = () => { this.release(); this.onRelease?.(); };
    this.unpin.addEventListener('click', release);
    root.querySelector('[data-action="close-inspect"]')?.addEventListener('click', release);
    // On a touch screen there is no hover: a tap picks and pins.
    if (window.matchMedia?.('(hover: none)').matches) {
      this.hint.textContent = 'Tap a time in any figure to see the weights that drove the robot there and the search\'s state (the swarm\'s, or the optimiser\'s population).';
    }
    this.signature = '';
  }

  //! Lets go of the pinned time (hovering shows times again).
  release() { this.pinned = false; this.unpin.hidden = true; this.root.dataset.pinned = 'false'; document.body.dataset.pinned = 'false'; }

  //! From a figure's cursor: x is t [s] (axis 'time') or a PSO iteration (axis 'iteration').
  pick(run, x, axis, pinned) {
    if (this.pinned && !pinned) return;
    this.at = { x, axis };
    if (pinned) {
      this.pinned = true;
      this.unpin.hidden = false;
      this.root.dataset.pinned = 'true';
      document.body.dataset.pinned = 'true';
    }
    this.render(run);
  }

  //! The time picked in a run without a swarm: the sample, and for MPC its plan's objective.
  renderPlain(run, at) {
    const ts = run.config?.sample_time ?? 0.01;
    const k = Math.max(0, Math.min(run.sampleCount - 1, Math.round(at.x / ts)));
    const plan = run.planAt(at.x);
    const signature = `plain|${run.id}|${k}|${run.sampleCount}|${plan?.t}`;
    if (signature === this.signature) return;
    this.signature = signature;
    this.root.dataset.index = String(k);
    this.root.dataset.runId = run.id;
    this.root.dataset.x = String(run.cols.t[k]);
    this.hint.hidden = true;
    this.heading.textContent = `t = ${fmt(run.cols.t[k])} s · sample ${k}`;
    const rows = [['x [m]', run.cols.x[k]], ['y [m]', run.cols.y[k]], ['θ [rad]', run.cols.theta[k]],
      ['position error [m]', Math.hypot(run.cols.e_x[k] ?? NaN, run.cols.e_y[k] ?? NaN)]];
    if (run.kind === 'mpc') {
      rows.push(['plan objective J', plan ? run.plans.objective[run.plans.t.indexOf(plan.t)] : null]);
    }
    this.state.replaceChildren(...rows.flatMap(([name, value]) => {
      const dt = document.createElement('dt');
      dt.textContent = name;
      const dd = document.createElement('dd');
      dd.textContent = fmt(value);
      dd.dataset.key = name.split(' [')[0].replace(/ /g, '_');
      dd.dataset.value = String(value);
      return [dt, dd];
    }));
    const note = document.createElement('tr');
    const td = document.createElement('td');
    td.className = 'dim';
    td.textContent = run.kind === 'mpc' ? `${run.mode === 'offline' ? 'weights tuned offline' : 'default weights'}: no swarm; the plan is drawn on 4a` : 'no swarm recorded';
    note.append(td);
    this.table.replaceChildren(note);
  }

  //! Redraws for the current run (its swarm series may have grown, or another run is shown).
  render(run) {
    const at = this.at;
    const w = run?.swarm;
    // A run without a swarm (MPC's default weights) still has its samples, and MPC its plans.
    if (at && at.axis === 'time' && run?.sampleCount && w && !w.x.length) { this.renderPlain(run, at); return; }
    if (!at || !w || !w.x.length) {
      this.root.dataset.index = '-1';
      if (this.signature !== 'empty') {
        this.signature = 'empty';
        this.heading.textContent = '–';
        this.hint.hidden = false;
        this.state.replaceChildren();
        this.table.replaceChildren();
      }
      return;
    }
    const offline = run.mode === 'offline';
    // Offline, every sample of the reported run is driven by the search's final best.
    const index = offline && at.axis === 'time' ? w.x.length - 1 : run.swarmIndexAt(at.x);
    const signature = `${run.id}|${index}|${w.x.length}|${at.axis}|${at.x}`;
    if (signature === this.signature) return;
    this.signature = signature;
    this.root.dataset.index = String(index);
    this.root.dataset.runId = run.id;
    this.hint.hidden = true;
    if (index < 0) {
      this.heading.textContent = at.axis === 'time' ? `t = ${fmt(at.x)} s` : `iteration ${at.x}`;
      this.state.replaceChildren();
      this.table.replaceChildren();
      return;
    }
    const k = offline ? null : Math.round(w.x[index] / (run.config?.sample_time ?? 1));
    // The swarm's words for PSO (as they always were); a pagmo optimiser's population by its name.
    const words = searchWords(run);
    const pso = words.optimizer === 'pso';
    const step = pso ? 'iteration' : 'generation';
    this.heading.textContent = at.axis === 'time'
      ? (offline ? `t = ${fmt(at.x)} s · tuned offline: final weights (${step} ${w.x[index]})`
        : `t = ${fmt(w.x[index])} s · sample ${k}${pso ? '' : ` · ${words.state}`}`)
      : `${words.step} ${w.x[index]}`;
    this.root.dataset.x = String(w.x[index]);
    this.root.dataset.search = words.optimizer;
    // The keys (data-key) stay the swarm record's fields whatever the words.
    const rows = pso
      ? [['best fitness', w.best[index]], ['mean fitness', w.mean[index]], ['worst fitness', w.worst[index]], ['diversity', w.diversity[index]]]
      : [['incumbent fitness', w.best[index], 'best_fitness'], ['population mean fitness', w.mean[index], 'mean_fitness'],
        ['population worst fitness', w.worst[index], 'worst_fitness'], ['diversity', w.diversity[index]]];
    this.state.replaceChildren(...rows.flatMap(([name, value, key]) => {
      const dt = document.createElement('dt');
      dt.textContent = name;
      const dd = document.createElement('dd');
      dd.textContent = fmt(value);
      dd.dataset.key = key ?? name.replace(' ', '_');
      dd.dataset.value = String(value);
      return [dt, dd];
    }));
    const names = this.names.get(run.kind) ?? [];
    const weights = w.weights[index] ?? [];
    const head = document.createElement('tr');
    head.innerHTML = '<th>parameter</th><th>value</th>';
    this.table.replaceChildren(head, ...weights.map((value, i) => {
      const tr = document.createElement('tr');
      tr.dataset.param = names[i] ?? `w${i + 1}`;
      const th = document.createElement('th');
      th.textContent = tr.dataset.param;
      const td = document.createElement('td');
      td.textContent = fmt(value);
      td.dataset.value = String(value);
      tr.append(th, td);
      return tr;
    }));
  }
}
