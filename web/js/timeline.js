// The timeline of finished runs: a slider over the run's time with play/pause and a playback
// speed, as in Foxglove or PlotJuggler. Moving it moves everything together: the robot's pose and
// the plan on 4a, the cursor line of every time figure, the "At …" panel and the scorecard's
// "at t" rows, for one run and for an overlay. The address keeps the time (`t=`).
//
// It is laid out always (so that nothing below it moves when a run ends) and works once every
// shown run is finished (a live run has its own clock: the stream). Its time is `null` until the
// user moves it (the figures then show the runs' ends, as before).

//! Playback speeds offered [× real time].
export const SPEEDS = [0.25, 0.5, 1, 2, 5, 10, 20];
//! The slider's step [s]: finer than any sample time a run takes.
const STEP = 0.001;

export class Timeline {
  //! `root` is the [data-timeline] element; `onTime(t, {final})` is told of every move (final:
  //! the move has ended: a release, a pause, a typed key, so the address may be written).
  constructor(root, { onTime }) {
    this.root = root;
    this.onTime = onTime;
    this.slider = root.querySelector('[data-timeline-slider]');
    this.play = root.querySelector('[data-action="timeline-play"]');
    this.speed = root.querySelector('[data-timeline-speed]');
    this.label = root.querySelector('[data-timeline-at]');
    this.end = 0;
    this.time = null;
    this.playing = false;
    this.pending = null;          // a time from the address before the runs are known
    this.speed.replaceChildren(...SPEEDS.map((s) => new Option(`${s}×`, String(s))));
    this.speed.value = '1';
    this.slider.step = String(STEP);
    this.slider.addEventListener('input', () => { this.pause(false); this.set(Number(this.slider.value), false); });
    this.slider.addEventListener('change', () => this.set(Number(this.slider.value), true));
    this.play.addEventListener('click', () => (this.playing ? this.pause() : this.start()));
    this.active = false;
    this.setActive(false);
    this.render('the timeline of a finished run');
  }

  //! Enables the controls (every shown run finished) or disables them, saying why.
  setActive(on) {
    this.active = on;
    this.root.dataset.active = String(on);
    for (const c of [this.slider, this.play, this.speed]) c.disabled = !on;
  }

  //! The shown runs changed or grew: shown (and ranged over the longest run) once all are finished.
  update(runs) {
    const done = runs.length > 0 && runs.every((r) => r.finished && r.sampleCount > 0);
    const end = done ? Math.max(...runs.map((r) => r.cols.t[r.sampleCount - 1] ?? 0)) : 0;
    const key = done ? runs.map((r) => `${r.id}:${r.sampleCount}`).join(',') : '';
    if (done !== this.active) this.setActive(done);
    this.root.dataset.runs = key;
    if (key === this.key) return;
    this.key = key;
    this.end = end;
    // Time moves sample by sample (the figures have nothing between samples): the finest sample time shown.
    this.step = done ? Math.min(...runs.map((r) => r.config?.sample_time ?? STEP)) : STEP;
    this.slider.step = String(this.step);
    this.slider.max = String(end);
    if (!done) { this.pause(false); this.time = null; this.render(runs.length ? 'the timeline opens when the runs are done' : 'the timeline of a finished run'); return; }
    if (this.pending != null) {
      const t = this.pending;
      this.pending = null;
      this.set(t, false);
    } else if (this.time != null) {
      this.set(Math.min(this.time, end), false);
    } else this.render();
  }

  //! The time the address names (null: none); kept until the runs are finished and loaded.
  follow(t) {
    if (t == null) { if (this.time != null && this.active) { this.time = null; this.pause(false); this.onTime(null, { final: false }); this.render(); } return; }
    if (!this.active) { this.pending = t; return; }
    if (this.time == null || Math.abs(t - this.time) > STEP / 2) this.set(t, false);
  }

  //! Moves to time t [s] (clamped to the runs, on a sample); `raw` keeps play's unrounded clock.
  set(t, final, raw = null) {
    const step = this.step ?? STEP;
    const clamped = Math.max(0, Math.min(this.end, t));
    this.raw = raw ?? clamped;
    this.time = Math.min(this.end, Number((Math.round(clamped / step) * step).toFixed(9)));
    this.render();
    this.onTime(this.time, { final });
  }

  start() {
    if (!this.active) return;
    if (this.time == null || this.time >= this.end) this.set(0, false);
    this.playing = true;
    this.root.dataset.playing = 'true';
    this.play.textContent = 'pause';
    this.play.setAttribute('aria-label', 'pause the timeline');
    let last = performance.now();
    const tick = (now) => {
      if (!this.playing) return;
      const dt = (now - last) / 1000;
      last = now;
      const next = (this.raw ?? this.time) + dt * Number(this.speed.value);
      if (next >= this.end) { this.set(this.end, false); this.pause(); return; }
      if (Math.abs(next - this.time) >= (this.step ?? STEP) / 2) this.set(next, false, next);
      else this.raw = next;
      this.frame = requestAnimationFrame(tick);
    };
    this.frame = requestAnimationFrame(tick);
  }

  //! Stops playing; `final` writes the time where it stopped into the address.
  pause(final = true) {
    const was = this.playing;
    this.playing = false;
    cancelAnimationFrame(this.frame);
    this.root.dataset.playing = 'false';
    this.play.textContent = 'play';
    this.play.setAttribute('aria-label', 'play the timeline');
    if (was && final && this.time != null) this.onTime(this.time, { final: true });
  }

  render(idle = null) {
    const t = this.time;
    this.slider.value = String(t ?? this.end);
    this.root.dataset.time = t == null ? '' : String(t);
    this.label.textContent = idle ?? (t == null ? `end · ${this.end.toFixed(2)} s` : `t = ${t.toFixed(2)} s of ${this.end.toFixed(2)} s`);
    this.slider.setAttribute('aria-valuetext', this.label.textContent);
  }
}
