// The settings form: built from a field table, filled from GET /api/config, read back into the
// partial configuration that POST /api/runs takes. Each field has an error slot, addressed by the
// dotted path the server names in a 400 (`errors: [{field, message}]`, every invalid field at once).
//
// Number fields are text inputs with our own parser (`parseNumber`): a browser's number input
// drops letters silently and refuses "1e" without a word; here every refusal says why.
//
// The controller kind (`controller.kind`) picks the PSO search box shown under "More": one row
// per parameter of that kind (names, units and default box from GET /api/controllers), with
// `pso.lower` / `pso.upper` inputs. Each kind keeps its own box: switching away and back restores
// what was typed for it.

//! How the controller selector names each kind (a kind the server adds later shows its bare name).
import { lastKnot, routeCoverage } from './paths.js';

export const KIND_LABEL = { cdnc: 'CDNC (neural)', kanayama: 'Kanayama', ramsete: 'Ramsete', mpc: 'MPC (torques)' };

const TRAJECTORY_KINDS = [['paper', 'paper'], ['circle', 'circle'], ['figure_eight', 'figure eight'],
  ['waypoints', 'waypoints (your route)']];
const waypoints = (v) => v['trajectory.kind'] === 'waypoints';
//! The fields that belong to one trajectory kind (the server refuses them for the others).
const KIND_FIELDS = { radius: 'circle', amplitude: 'figure_eight', period: ['circle', 'figure_eight'],
  points: 'waypoints', times: 'waypoints', speed: 'waypoints', interpolation: 'waypoints', closed: 'waypoints' };
const ownField = (name, kind) => !(name in KIND_FIELDS) || [KIND_FIELDS[name]].flat().includes(kind);

// key: dotted JSON path (or `realtime_factor`, sent beside the config); int: sent as an integer;
// when: shown only while the predicate on the form's current values holds.
const GROUPS = [
  { legend: 'Path', fields: [
    { key: 'trajectory.kind', label: 'Path', options: TRAJECTORY_KINDS },
    { key: 'trajectory.duration', label: 'Duration', unit: 's', min: 0 },
    { key: 'trajectory.radius', label: 'Radius', unit: 'm', when: (v) => v['trajectory.kind'] === 'circle' },
    { key: 'trajectory.amplitude', label: 'Amplitude', unit: 'm', when: (v) => v['trajectory.kind'] === 'figure_eight' },
    { key: 'trajectory.period', label: 'Period', unit: 's', when: (v) => !['paper', 'waypoints'].includes(v['trajectory.kind']) },
    // A waypoint route's own fields; its points are the path editor's (paths.js).
    { key: 'trajectory.speed', label: 'Speed along the route', unit: 'm/s', when: waypoints },
    { key: 'trajectory.interpolation', label: 'Interpolation', options: [['cubic', 'cubic spline'], ['linear', 'linear']], when: waypoints },
    { key: 'trajectory.closed', label: 'Closed (laps)', options: [['false', 'no'], ['true', 'yes']], bool: true, when: waypoints },
  ] },
  { legend: 'Controller and tuning', fields: [
    { key: 'controller.kind', label: 'Controller', options: [['cdnc', KIND_LABEL.cdnc]] },
    { key: 'tuning.mode', label: 'Mode', options: [['online', 'online'], ['offline', 'offline']] },
    { key: 'tuning.horizon', label: 'Horizon', unit: 'samples', int: true, when: (v) => v['tuning.mode'] === 'online' },
    // tuning.optimizer (docs/tuning.md): sent only when not pso, so a PSO run's request is as it was.
    { key: 'tuning.optimizer', label: 'Optimiser', options: [['pso', 'PSO (the paper\'s swarm)'], ['cmaes', 'CMA-ES'], ['xnes', 'xNES'], ['sade', 'SaDE']],
      omit: 'pso' },
    { key: 'pso.particles', label: 'Particles', int: true },
    { key: 'pso.iterations', label: 'Iterations', unit: 'per step', int: true },
    { key: 'pso.seed', label: 'Seed', int: true },
  ] },
  { legend: 'Robot and disturbance', fields: [
    { key: 'robot.mass', label: 'Mass m', unit: 'kg' },
    { key: 'robot.inertia', label: 'Inertia I', unit: 'kg·m²' },
    { key: 'disturbance.amplitude', label: 'Disturbance A', unit: 'm/s, rad/s' },
    { key: 'disturbance.frequency', label: 'Disturbance f', unit: 'rad/s' },
  ] },
  // The robot that is driven (docs/plant.md): the controllers and the tuner keep the nominal
  // robot above. An empty real-robot value is the nominal one (sent as null).
  { legend: 'Plant (the real robot)', fields: [
    { key: 'plant.engine', label: 'Engine', options: [['model', 'model (MODEL.md)'], ['mujoco', 'MuJoCo physics']] },
    { key: 'plant.sensing.position_noise', label: 'Position noise σ', unit: 'm', min: 0 },
    { key: 'plant.sensing.heading_noise', label: 'Heading noise σ', unit: 'rad', min: 0 },
    { key: 'plant.sensing.latency', label: 'Sensing latency', unit: 's', min: 0 },
    { key: 'plant.actuator.latency', label: 'Motor latency', unit: 's', min: 0 },
    { key: 'plant.actuator.time_constant', label: 'Motor lag T', unit: 's', min: 0 },
    { key: 'plant.robot.mass', label: 'Real mass', unit: 'kg (empty: nominal)', nullable: true },
    { key: 'plant.robot.wheel_radius', label: 'Real wheel radius', unit: 'm (empty: nominal)', nullable: true },
    { key: 'plant.substeps', label: 'Plant substeps', unit: 'a sample (latencies on its grid)', int: true,
      when: (v) => v['plant.engine'] === 'model' },
    { key: 'plant.mujoco.friction', label: 'Friction μ', min: 0, when: (v) => v['plant.engine'] === 'mujoco' },
  ] },
  { legend: 'Playback', fields: [
    { key: 'realtime_factor', label: 'Speed', unit: '× real time (0 = max)', min: 0 },
  ] },
  { legend: 'More', details: true, fields: [
    { key: 'sample_time', label: 'Sample time Ts', unit: 's' },
    { key: 'substeps', label: 'RK4 substeps', int: true },
    { key: 'initial_pose.x', label: 'Initial x', unit: 'm' },
    { key: 'initial_pose.y', label: 'Initial y', unit: 'm' },
    { key: 'initial_pose.theta', label: 'Initial θ', unit: 'rad' },
    { key: 'controller.torque_limit', label: 'Torque limit', unit: 'N·m' },
    { key: 'robot.wheel_radius', label: 'Wheel radius r', unit: 'm' },
    { key: 'robot.track_width', label: 'Track width L', unit: 'm' },
    { key: 'robot.max_wheel_speed', label: 'Max wheel speed', unit: 'rad/s' },
  ] },
];
const FIELDS = GROUPS.flatMap((g) => g.fields);
//! The fields a kind brings its own defaults for when it is picked.
const KIND_DEFAULT_FIELDS = ['tuning.mode', 'tuning.horizon', 'pso.particles', 'pso.iterations', 'pso.seed'];

//! A playback speed at which the default 120 s run takes 12 s: visibly animated, well under 20 s.
export const DEFAULT_REALTIME_FACTOR = 10;

const get = (obj, path) => path.split('.').reduce((o, k) => (o == null ? undefined : o[k]), obj);
function set(obj, path, value) {
  const keys = path.split('.');
  let o = obj;
  for (const k of keys.slice(0, -1)) o = o[k] ??= {};
  o[keys[keys.length - 1]] = value;
}
//! A duration within this of the route's last knot drives the whole route [s].
const KNOT_TOLERANCE = 1e-6;
const cssId = (key) => `f-${key.replace(/[^a-z0-9]+/gi, '-')}`;

//! What a person types for a number: `-0.5`, `.5`, `1e-3`, `2E6`, `+3`, spaces around it.
//! {value} or {error}, the error saying why (`integer` fields refuse fractions).
export function parseNumber(text, { integer = false } = {}) {
  const raw = String(text ?? '').trim();
  if (raw === '') return { error: 'a number is required' };
  if (/^[+-]?\d+,\d+$/.test(raw)) return { error: `"${raw}": write the decimal point as ".", not ","` };
  if (/^[+-]?(\d+\.?\d*|\.\d+)[eE][+-]?$/.test(raw)) return { error: `"${raw}": the exponent has no digits (1e-3 is 0.001)` };
  if (!/^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$/.test(raw)) {
    return { error: /[a-df-z]/i.test(raw) ? `"${raw}" is not a number: letters other than an exponent's e` : `"${raw}" is not a number` };
  }
  const value = Number(raw);
  if (!Number.isFinite(value)) return { error: `"${raw}" is too large` };
  if (integer && !Number.isInteger(value)) return { error: `"${raw}" must be a whole number` };
  return { value };
}

export class SettingsForm {
  constructor(form) {
    this.form = form;
    this.inputs = {};
    const host = form.querySelector('[data-fields]');
    for (const group of GROUPS) {
      const box = document.createElement(group.details ? 'details' : 'fieldset');
      if (group.details) {
        box.className = 'more';
        box.innerHTML = `<summary>${group.legend}: sample time, initial pose, limits, PSO box</summary>`;
      } else {
        box.innerHTML = `<legend>${group.legend}</legend>`;
      }
      for (const f of group.fields) box.append(this.fieldRow(f));
      if (group.details) box.append(this.boxBlock());
      host.append(box);
    }
    this.catalogue = new Map();       // kind → {parameters, units, defaults, lower, upper}
    this.boxes = new Map();           // kind → {lower, upper} as last typed for that kind
    this.boxKind = null;              // the kind whose box the inputs hold
    this.kindsKnown = false;          // GET /api/controllers answered: kind and box are sent
    form.addEventListener('input', (e) => {
      const key = e.target?.dataset?.field;
      if (key) this.clearError(key);
      if (e.target?.dataset?.bound) this.clearError('pso.box');
      this.applyVisibility();
    });
    this.inputs['controller.kind'].addEventListener('change', () => {
      this.kindChanged = this.kind !== this.boxKind;   // picking the kind shown again changes nothing
      if (this.kindChanged) this.kindEdits = new Set();
      this.showBox(this.kind);
      this.applyVisibility();
    });
    // What is typed after a kind is picked wins over that kind's defaults, which arrive later.
    this.kindEdits = new Set();
    form.addEventListener('input', (e) => { const key = e.target?.dataset?.field; if (key && key !== 'controller.kind') this.kindEdits.add(key); });
    // The path editor's place: under the trajectory kind (main.js gives it a PathEditor).
    this.pathRoot = document.createElement('div');
    this.pathRoot.className = 'path-editor';
    this.pathRoot.dataset.pathEditor = '';
    this.pathRoot.hidden = true;
    this.inputs['trajectory.kind'].closest('.field').after(this.pathRoot);
    this.pathEditor = null;
    // The duration follows the route's last knot (waypoints) or the kind's default until the user
    // types one; then a route that goes on past it says how much of it is left out.
    this.durationAuto = true;
    this.kindDuration = null;         // the default duration of the built-in paths [s]
    this.inputs['trajectory.duration'].addEventListener('input', () => { this.durationAuto = false; });
  }

  //! The route of the form (waypoints), as far as it parses, or null.
  route() {
    const v = this.values();
    if (!waypoints(v) || !this.pathEditor) return null;
    const speed = parseNumber(v['trajectory.speed']);
    return { points: this.pathEditor.points, times: this.pathEditor.times, closed: v['trajectory.closed'] === 'true',
      speed: speed.error ? null : speed.value };
  }

  //! Sets the duration the route (or the built-in path) asks for unless the user set one, and
  //! warns, beside the route, when a duration the user set ends before the route does.
  syncDuration() {
    const input = this.inputs['trajectory.duration'];
    const route = this.route();
    const end = route ? lastKnot(route) : null;
    if (this.durationAuto) {
      const want = route ? end : this.kindDuration;
      // Rounded up to the millisecond: never a hair short of the last knot.
      if (Number.isFinite(want) && want > 0) input.value = String(Math.ceil(want * 1000 - 1e-6) / 1000);
    }
    if (!this.pathEditor) return;
    const duration = parseNumber(input.value);
    let text = null;
    if (route && Number.isFinite(end) && !duration.error && duration.value < end - KNOT_TOLERANCE) {
      const c = routeCoverage(route, duration.value);
      const left = c.total - c.driven;
      text = `Duration ${duration.value} s ends before the route: it drives about ${c.driven.toFixed(1)} m of ${c.total.toFixed(1)} m, `
        + `leaving ${left.toFixed(1)} m (${Math.round((100 * left) / Math.max(1e-9, c.total))} %) out; the last knot is at ${end.toFixed(1)} s.`;
    }
    this.pathEditor.setDurationWarning(text);
  }

  //! "drive the whole route": the duration follows the route's last knot again.
  followRoute() {
    this.durationAuto = true;
    this.syncDuration();
  }

  //! How a route from a CSV is driven (its comments' `--closed`, `--speed`, `--interpolation`):
  //! an example sets all three (open and cubic unless it says otherwise), another file what it says.
  setRouteOptions(options, { example = false } = {}) {
    const set = (key, value) => { if (value !== undefined) this.inputs[key].value = String(value); };
    set('trajectory.closed', options.closed ?? (example ? false : undefined));
    set('trajectory.interpolation', options.interpolation ?? (example ? 'cubic' : undefined));
    set('trajectory.speed', options.speed);
    this.durationAuto = true;      // a new route is driven whole
    this.applyVisibility();
  }

  //! Fills a waypoint route's fields (its duration too) from a configuration, leaving the rest.
  fillTrajectory(trajectory) {
    for (const f of FIELDS) {
      if (!f.key.startsWith('trajectory.') || f.key === 'trajectory.kind') continue;
      const v = get({ trajectory }, f.key);
      if (v !== undefined && v !== null) this.inputs[f.key].value = String(v);
    }
    this.durationAuto = !(trajectory?.duration > 0) || Math.abs(trajectory.duration - (lastKnot(trajectory) ?? NaN)) <= 1e-3;
    this.applyVisibility();
  }

  get kind() { return this.inputs['controller.kind'].value; }

  boxBlock() {
    const block = document.createElement('div');
    block.className = 'box';
    block.dataset.box = '';
    block.innerHTML = `<div class="box-title">PSO search box <span class="dim" data-box-kind></span></div>
      <table class="box-table"><thead><tr><th scope="col">parameter</th><th scope="col" data-box-default>default</th>
      <th scope="col">lower</th><th scope="col">upper</th></tr></thead><tbody data-box-rows></tbody></table>
      <div class="field-error" data-error-for="pso.box" role="alert"></div>`;
    this.boxEl = block;
    return block;
  }

  //! The kinds the server offers (GET /api/controllers): fills the selector and the box.
  setCatalogue(controllers) {
    this.catalogue = new Map(controllers.map((c) => [c.kind, c]));
    this.kindsKnown = true;
    const select = this.inputs['controller.kind'];
    const keep = select.value;
    select.replaceChildren(...controllers.map((c) => new Option(KIND_LABEL[c.kind] ?? c.kind, c.kind)));
    if (this.catalogue.has(keep)) select.value = keep;
    this.boxKind = null;
    this.showBox(select.value);
  }

  //! Shows kind's box: what was typed for it before, else the box the server gave.
  showBox(kind, box) {
    if (this.boxKind && this.boxKind !== kind) this.boxes.set(this.boxKind, this.boxValues());
    const entry = this.catalogue.get(kind);
    const rows = this.boxEl.querySelector('[data-box-rows]');
    this.boxKind = kind;
    this.boxInputs = { lower: [], upper: [] };
    this.boxEl.dataset.boxKind = kind;
    if (!entry) { rows.replaceChildren(); this.boxEl.hidden = true; return; }
    this.boxEl.hidden = false;
    const saved = box ?? this.boxes.get(kind) ?? { lower: entry.lower.map(String), upper: entry.upper.map(String) };
    const hasDefaults = Array.isArray(entry.defaults);
    this.boxEl.querySelector('[data-box-default]').hidden = !hasDefaults;
    this.boxEl.querySelector('[data-box-kind]').textContent =
      `(${KIND_LABEL[kind] ?? kind}: ${entry.parameters.length} parameters, pso.lower / pso.upper)`;
    rows.replaceChildren(...entry.parameters.map((name, i) => {
      const tr = document.createElement('tr');
      tr.dataset.param = name;
      const unit = entry.units?.[i];
      const th = document.createElement('th');
      th.scope = 'row';
      th.innerHTML = '<span class="name"></span> <span class="unit"></span>';
      th.querySelector('.name').textContent = name;
      th.querySelector('.unit').textContent = unit && unit !== '1' ? `[${unit}]` : '';
      tr.append(th);
      if (hasDefaults) {
        const td = tr.insertCell();
        td.className = 'dflt';
        td.textContent = String(entry.defaults[i]);
      }
      for (const bound of ['lower', 'upper']) {
        const input = document.createElement('input');
        input.type = 'text';
        input.inputMode = 'decimal';
        input.autocomplete = 'off';
        input.spellcheck = false;
        input.name = `pso.${bound}[${i}]`;
        input.dataset.field = `pso.${bound}[${i}]`;
        input.dataset.bound = bound;
        input.setAttribute('aria-label', `${name} ${bound} bound`);
        input.value = saved[bound][i] ?? '';
        this.boxInputs[bound].push(input);
        tr.insertCell().append(input);
      }
      return tr;
    }));
  }

  boxValues() {
    return { lower: this.boxInputs.lower.map((i) => i.value), upper: this.boxInputs.upper.map((i) => i.value) };
  }

  fieldRow(f) {
    const row = document.createElement('div');
    row.className = 'field';
    row.dataset.fieldRow = f.key;
    const label = document.createElement('label');
    label.htmlFor = cssId(f.key);
    label.innerHTML = f.unit ? `${f.label} <span class="unit">[${f.unit}]</span>` : f.label;
    let input;
    if (f.options) {
      input = document.createElement('select');
      for (const [value, text] of f.options) input.append(new Option(text, value));
    } else {
      input = document.createElement('input');
      input.type = 'text';
      input.inputMode = f.int ? 'numeric' : 'decimal';
      input.autocomplete = 'off';
      input.spellcheck = false;
    }
    input.id = cssId(f.key);
    input.name = f.key;
    input.dataset.field = f.key;
    const err = document.createElement('div');
    err.className = 'field-error';
    err.dataset.errorFor = f.key;
    err.setAttribute('role', 'alert');
    input.setAttribute('aria-describedby', `${input.id}-err`);
    err.id = `${input.id}-err`;
    row.append(label, input, err);
    this.inputs[f.key] = input;
    return row;
  }

  //! Fills every field from a full configuration (GET /api/config).
  fill(config, realtimeFactor = DEFAULT_REALTIME_FACTOR) {
    for (const f of FIELDS) {
      const v = f.key === 'realtime_factor' ? realtimeFactor : get(config, f.key);
      if (v !== undefined) this.inputs[f.key].value = v === null ? '' : String(v);
    }
    this.boxes.clear();
    this.boxKind = null;
    this.kindDefaults = config;
    if (config.trajectory?.kind !== 'waypoints') {
      if (config.trajectory?.duration > 0) this.kindDuration = config.trajectory.duration;
      this.durationAuto = true;
    } else {
      this.durationAuto = Math.abs(config.trajectory.duration - (lastKnot(config.trajectory) ?? NaN)) <= 1e-3;
    }
    const kind = config.controller?.kind ?? 'cdnc';
    this.inputs['controller.kind'].value = kind;
    if (!this.catalogue.has(kind) && Array.isArray(config.pso?.lower)) {
      // No catalogue (an older server): the box of the configuration, parameters by position.
      this.catalogue.set(kind, { kind, parameters: config.pso.lower.map((_, i) => `w${i + 1}`), units: [], defaults: null,
        lower: config.pso.lower, upper: config.pso.upper });
    }
    const box = Array.isArray(config.pso?.lower) && Array.isArray(config.pso?.upper)
      && config.pso.lower.length === this.catalogue.get(kind)?.parameters.length
      ? { lower: config.pso.lower.map(String), upper: config.pso.upper.map(String) } : undefined;
    this.showBox(kind, box);
    this.clearErrors();
    this.applyVisibility();
  }

  values() {
    return Object.fromEntries(FIELDS.map((f) => [f.key, this.inputs[f.key].value]));
  }

  //! A kind just picked: its own tuning mode and PSO settings from its defaults
  //! (GET /api/config?kind=), the path, robot and playback kept. MPC is tuned offline only.
  //! A field the user changed from the previous kind's default keeps its value (unless the new kind
  //! refuses it: MPC's mode).
  applyKind(config) {
    const before = this.kindDefaults;
    for (const key of KIND_DEFAULT_FIELDS) {
      if (this.kindEdits.has(key)) continue;
      const v = get(config, key);
      const old = before ? get(before, key) : undefined;
      const untouched = old === undefined || this.inputs[key].value.trim() === String(old);
      if (v !== undefined && v !== null && untouched) this.inputs[key].value = String(v);
    }
    this.kindDefaults = config;
    this.applyVisibility();
  }

  applyVisibility() {
    const mode = this.inputs['tuning.mode'];
    // MPC already optimises at every sample: online tuning is refused, so it is not offered.
    const online = [...mode.options].find((o) => o.value === 'online');
    if (online) {
      online.disabled = this.kind === 'mpc';
      online.textContent = this.kind === 'mpc' ? 'online (not for MPC)' : 'online';
      if (online.disabled && mode.value === 'online') mode.value = 'offline';
    }
    const v = this.values();
    for (const f of FIELDS) {
      if (f.when) this.inputs[f.key].closest('.field').hidden = !f.when(v);
    }
    if (this.pathRoot) this.pathRoot.hidden = !waypoints(v);
  }

  //! The POST /api/runs body, or null after marking every field that is not a number (all of
  //! them at once; the ranges are the server's to check, and it names every one it refuses).
  //! `perKind: false` leaves out the kind and its box (and does not check the box).
  body({ perKind = true } = {}) {
    const { body, errors } = this.collect({ perKind });
    if (errors.length) { this.showErrors(errors); return null; }
    return body;
  }

  //! The body as far as it parses and every field that does not, without showing them:
  //! {body, errors: [{field, message}]} (the fields in error are left out of the body).
  collect({ perKind = true } = {}) {
    this.clearErrors();
    const body = {};
    const errors = [];
    const v = this.values();
    for (const f of FIELDS) {
      if (f.when && !f.when(v)) continue;          // hidden parameters keep the server's value
      if (f.key === 'controller.kind' && !(perKind && this.kindsKnown)) continue;   // compare, or a server without kinds
      const raw = this.inputs[f.key].value.trim();
      if (f.options) { if (raw !== f.omit) set(body, f.key, f.bool ? raw === 'true' : raw); continue; }
      if (f.nullable && raw === '') { set(body, f.key, null); continue; }
      const n = parseNumber(raw, { integer: f.int });
      if (n.error) errors.push({ field: f.key, message: n.error });
      else set(body, f.key, n.value);
    }
    if (perKind && this.kindsKnown && this.boxInputs?.lower.length) {
      const names = this.catalogue.get(this.boxKind)?.parameters ?? [];
      for (const bound of ['lower', 'upper']) {
        const values = this.boxInputs[bound].map((input, i) => {
          const n = parseNumber(input.value);
          if (n.error) errors.push({ field: `pso.${bound}[${i}]`, message: `${names[i] ?? `#${i + 1}`}'s ${bound} bound (pso.${bound}[${i}]): ${n.error}` });
          return n.value ?? null;
        });
        set(body, `pso.${bound}`, values);
      }
    }
    if (waypoints(v) && this.pathEditor) Object.assign(body.trajectory, this.pathEditor.fields());
    return { body, errors };
  }

  //! The POST /api/compare body: the same settings without what is per kind (the kind itself,
  //! its box and its weights: each run of a comparison uses its own kind's default box).
  compareBody() {
    return this.body({ perKind: false });
  }

  //! The form's configuration as far as it parses, quietly (for the preview of the path).
  draft(defaults) {
    const config = structuredClone(defaults);
    const v = this.values();
    for (const f of FIELDS) {
      if (f.key === 'realtime_factor' || (f.when && !f.when(v))) continue;
      const raw = v[f.key].trim();
      if (f.options) set(config, f.key, f.bool ? raw === 'true' : raw);
      else if (f.nullable && raw === '') set(config, f.key, null);
      else {
        const n = parseNumber(raw);
        if (!n.error) set(config, f.key, n.value);
      }
    }
    // Only the kind's own trajectory fields (the defaults are another kind's).
    const t = config.trajectory;
    for (const name of Object.keys(t)) if (!ownField(name, t.kind)) delete t[name];
    if (waypoints(v) && this.pathEditor) {
      Object.assign(t, this.pathEditor.fields());
      if (!this.pathEditor.times) delete t.times;
    }
    return config;
  }

  //! Shows every error next to its field, and focuses the first: [{field, message}].
  showErrors(errors) {
    let first = true;
    for (const e of errors) {
      this.showError(e.field, e.message, { focus: first, append: true });
      first = false;
    }
  }

  //! Shows an error next to the field it names; returns the key used ('' = whole form). With
  //! `append`, a slot that already holds a message keeps it (several errors of one box or form).
  showError(field, message, { focus = true, append = false } = {}) {
    const put = (slot, text) => {
      if (append && slot.textContent) {
        const line = document.createElement('div');
        line.textContent = text;
        slot.append(line);
      } else {
        slot.textContent = text;
      }
    };
    const pathMatch = /^trajectory\.(points|times)\b/.test(field ?? '') && this.pathEditor?.active;
    if (pathMatch) {
      put(this.pathEditor.error, `${field}: ${message}`);
      if (focus) this.pathEditor.root.scrollIntoView?.({ block: 'nearest' });
      return 'trajectory.points';
    }
    const boxMatch = /^(pso\.(lower|upper)|weights)(\[(\d+)\])?$/.exec(field ?? '');
    if (boxMatch && this.boxEl && !this.boxEl.hidden) {
      put(this.form.querySelector('[data-error-for="pso.box"]'), message);
      const inputs = boxMatch[2] ? this.boxInputs[boxMatch[2]] : [];
      const marked = boxMatch[4] !== undefined ? [inputs[Number(boxMatch[4])]].filter(Boolean) : inputs;
      for (const input of marked) input.setAttribute('aria-invalid', 'true');
      this.boxEl.closest('details').open = true;
      if (focus) {
        (marked[0] ?? this.boxEl).scrollIntoView?.({ block: 'nearest' });
        marked[0]?.focus({ preventScroll: true });
      }
      return 'pso.box';
    }
    const key = this.resolve(field);
    const slot = this.form.querySelector(`[data-error-for="${CSS.escape(key)}"]`);
    put(slot, key === field || !field ? message : `${field}: ${message}`);
    if (key) {
      const input = this.inputs[key];
      input.setAttribute('aria-invalid', 'true');
      const row = input.closest('.field');
      if (row.hidden) row.hidden = false;
      const more = input.closest('details');
      if (more) more.open = true;
      if (focus) input.focus({ preventScroll: false });
    }
    return key;
  }

  // `pso.lower[3]` or `pso.lower` → nearest field we show; otherwise the form-wide slot.
  resolve(field) {
    if (!field) return '';
    if (this.inputs[field]) return field;
    const parts = field.replace(/\[\d+\]/g, '').split('.');
    while (parts.length) {
      const k = parts.join('.');
      if (this.inputs[k]) return k;
      parts.pop();
    }
    return '';
  }

  clearError(key) {
    const slot = this.form.querySelector(`[data-error-for="${CSS.escape(key)}"]`);
    if (slot) slot.textContent = '';
    this.inputs[key]?.removeAttribute('aria-invalid');
    if (key === 'pso.box') for (const input of this.boxEl.querySelectorAll('input')) input.removeAttribute('aria-invalid');
  }

  clearErrors() {
    for (const slot of this.form.querySelectorAll('[data-error-for]')) slot.textContent = '';
    for (const input of this.form.querySelectorAll('[aria-invalid]')) input.removeAttribute('aria-invalid');
  }
}
