// The reference trajectory (MODEL.md, "Reference (eqs. 24-26)"), evaluated in the browser.
//
// The server streams x_ref, y_ref and theta_ref for each sample, but not the reference velocities
// v_r, ω_r nor the reference wheel speeds ω_rr, ω_rl that figures 6 and 7 compare against. MODEL.md
// defines them by forward differences, so sample k needs p_{k+1} and θ_r(k+1):
//   v_r(k) = |p_{k+1} − p_k| / Ts,  ω_r(k) = (θ_r(k+1) − θ_r(k)) / Ts,
//   ω_rr = (v_r + ω_r L/2) / r,     ω_rl = (v_r − ω_r L/2) / r.
// We take p_k and θ_r(k) from the streamed row and evaluate p_{k+1}, p_{k+2} (hence θ_r(k+1)) from
// the path formula, which MODEL.md says also holds past the end of the run. Every sample's reference
// is then known the moment it arrives, the last one included. The browser test checks the result
// against the server: with these references eq. 21 reproduces each row's `cost`.
//
// The server's reference (POST /api/paths/preview, v_ref, omega_ref and the wheel columns) is not
// used for these kinds: the preview before a run is drawn as the form is typed in, and each
// sample's reference as the sample arrives, neither waiting for an answer; a form with an invalid
// field would also log a refused request at every key. The sample events do not carry the
// columns. So the rules here are core's (core/src/reference.cpp, reference_steps.cpp), and the
// browser test holds the two together. Waypoint routes have no formula here: their path is the
// server's (page/runs.js, paths.js).

const PI = Math.PI;

//! The path p(t) = [x_r, y_r] of a trajectory config, or null for a kind we do not know.
export function pathFunction(trajectory) {
  const kind = trajectory?.kind;
  if (kind === 'paper') {
    return (t) => [1.5 * Math.cos(PI * t / 60) - Math.cos(5 * PI * t / 60),
                   1.5 * Math.sin(PI * t / 60) - Math.sin(4 * PI * t / 60)];   // eqs. 24-25
  }
  if (kind === 'circle') {
    const R = trajectory.radius, P = trajectory.period;
    return (t) => [R * Math.cos(2 * PI * t / P), R * Math.sin(2 * PI * t / P)];
  }
  if (kind === 'figure_eight') {
    const A = trajectory.amplitude, P = trajectory.period;
    return (t) => [A * Math.sin(2 * PI * t / P), A * Math.sin(2 * PI * t / P) * Math.cos(2 * PI * t / P)];
  }
  return null;
}

//! std::round's rule, halves away from zero (Math.round takes halves up), so that a heading
//! exactly half a turn away unwraps the way core's does.
const roundHalfAway = (x) => Math.sign(x) * Math.round(Math.abs(x));

//! The heading `raw` moved by whole turns to within half a turn of `previous`: core's rule for
//! θ_r along k (unwrapped_headings in core/src/reference_steps.cpp), so that θ_r(k+1) here is the
//! value the server would stream for sample k+1.
export function unwrapNear(raw, previous) {
  return raw + 2 * PI * roundHalfAway((previous - raw) / (2 * PI));
}

//! Number of samples of a run: N = round(duration / Ts).
export function plannedSampleCount(config) {
  return Math.round(config.trajectory.duration / config.sample_time);
}

//! The whole desired path of a run, k = 0 … N−1, drawn before the robot gets there.
export function desiredPath(config) {
  const p = pathFunction(config.trajectory);
  const xs = [], ys = [];
  if (!p) return { x: xs, y: ys };
  const n = Math.min(plannedSampleCount(config), 1_000_000), Ts = config.sample_time;   // a typo must not hang the page
  for (let k = 0; k < n; k++) {
    const [x, y] = p(k * Ts);
    xs.push(x); ys.push(y);
  }
  return { x: xs, y: ys };
}

//! Reference velocities and wheel speeds at one sample, from its streamed row and the formula.
//! `next` (the following row, if already known) is used when the path has no formula here.
export function referenceAt(config, row, next) {
  const Ts = config.sample_time, r = config.robot.wheel_radius, L = config.robot.track_width;
  const p = pathFunction(config.trajectory);
  let x1, y1, th1;
  if (p) {
    [x1, y1] = p(row.t + Ts);
    const [x2, y2] = p(row.t + 2 * Ts);
    th1 = unwrapNear(Math.atan2(y2 - y1, x2 - x1), row.theta_ref);   // eq. 26, unwrapped along k
  } else if (next) {
    x1 = next.x_ref; y1 = next.y_ref; th1 = next.theta_ref;
  } else {
    return null;
  }
  const v_r = Math.hypot(x1 - row.x_ref, y1 - row.y_ref) / Ts;
  const omega_r = (th1 - row.theta_ref) / Ts;
  return {
    v_r,
    omega_r,
    wheel_right_ref: (v_r + omega_r * L / 2) / r,
    wheel_left_ref: (v_r - omega_r * L / 2) / r,
  };
}
