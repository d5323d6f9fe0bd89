// How the figures tell quantities and runs apart: the colour of each quantity for one run, the
// colour of each run for two to four, the dashes of references, and a run's name in legends.
//
// One run: one colour per quantity in every figure. The robot's own motion (x–y, θ, v, ω) is blue,
// its reference orange dashed; the right wheel (τ_r, ω_R) green, the left wheel (τ_l, ω_L) purple,
// their references the same hue dashed; the performance index red-brown.
// Two to four runs (a comparison): one colour per RUN instead, the same in every figure and in the
// scorecard and the exports (RUN_COLORS, by the run's colour slot: a run keeps its colour for as
// long as it is shown, whatever is removed around it). Within a run the left wheel is
// dashed; the reference, shared by runs that follow the same path, is grey and dotted.

export const COLOR = {
  actual: '#1f6fb4',
  reference: '#e8710a',
  right: '#2a9d3a',
  left: '#8e44ad',
  cost: '#b03a2e',
  measured: 'rgba(31, 111, 180, 0.35)',  // the actual path's blue, faint: the sensor's dots
};
//! Colours of the shown runs, by position: blue, vermilion, green, purple (told apart by
//! colour-blind viewers too; Okabe–Ito's vermilion keeps clear of the single-run orange reference).
export const RUN_COLORS = ['#1f6fb4', '#d55e00', '#1b9e57', '#8e44ad'];
export const MAX_RUNS = RUN_COLORS.length;
//! A shown run's colour: its slot (set by the page when the run is first shown), else its position.
export const runColor = (run, index) => RUN_COLORS[run?.colorSlot ?? index] ?? RUN_COLORS[0];
export const REF_DASH = [7, 4];
//! The predicted path drawn on 4a for a hovered or pinned time (kind mpc's plan, or an online
//! run's prediction): magenta, dashed, clear of every run and reference colour.
export const PREDICTION_COLOR = '#e0218a';
export const PREDICTION_DASH = [6, 4];
export const MULTI_REF_DASH = [2, 3];
export const MULTI_REF_GREYS = ['#4b5563', '#9ca3af'];    // first / second reference of a figure
export const OWN_DASH = [undefined, [9, 4]];               // first / second quantity of a run (right, left wheel)

//! One colour per parameter (up to 17), spread around the hue circle by the golden angle so that
//! neighbours in the list differ; lightness alternates so that lines of similar hue part.
export const paramColor = (i) => `hsl(${Math.round((i * 137.508) % 360)}, 70%, ${i % 2 ? 34 : 46}%)`;

//! How a run is named in legends and table headers: its id and its controller.
export const runName = (run) => (run?.id ? `run ${run.id} (${run.kind})` : 'preview');
