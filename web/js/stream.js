// Follows a run's server-sent events into a Run.
//
// EventSource reconnects by itself after a dropped connection and sends Last-Event-ID, so the
// server resumes after the last event we saw. If the browser gives up instead (readyState CLOSED,
// e.g. the server answered 5xx during a restart), we open a fresh stream after a pause and ask for
// the events after our cursor with `?last_event_id=` (cdnc-server's query form of the header, for a
// first connection). Run.apply() also skips any id it has already applied, so even a server that
// replayed from id 1 would duplicate nothing; a skipped id is counted in Run.gaps. The stream is closed on `done`, the last event, so that EventSource does
// not reconnect to a finished run.

import { eventsUrl } from './api.js';
import { showSignIn, signInShown } from './signin.js';

// plan (kind mpc) and prediction (online tuning): each sample's predicted horizon (issue 20).
const TYPES = ['sample', 'iteration', 'swarm', 'plan', 'prediction', 'status', 'done'];

export class RunStream {
  constructor(run, onChange) {
    this.run = run;
    this.onChange = onChange;
    this.source = null;
    this.closed = false;
    this.retryTimer = null;
  }

  open() {
    if (this.closed) return;
    const after = this.run.lastEventId;
    const es = new EventSource(after > 0 ? `${eventsUrl(this.run.id)}?last_event_id=${after}` : eventsUrl(this.run.id));
    this.source = es;
    this.run.connects++;
    for (const type of TYPES) {
      es.addEventListener(type, (e) => this.handle(type, e));
    }
    es.onerror = () => {
      if (this.closed || es !== this.source) return;
      if (es.readyState === EventSource.CLOSED) {
        clearTimeout(this.retryTimer);
        // EventSource hides the status: a 401 (a session the server no longer holds) shows the
        // sign-in form instead of a retry every 1.5 s.
        this.retryTimer = setTimeout(() => this.retryUnlessSignedOut(), 1500);
      }
      this.onChange(this.run, 'reconnecting');
    };
  }

  async retryUnlessSignedOut() {
    if (this.closed || signInShown()) return;
    const res = await fetch('/api/session', { headers: { Accept: 'application/json' } }).catch(() => null);
    if (res?.status === 401) {
      showSignIn((await res.json().catch(() => null))?.error);
      return;
    }
    this.open();
  }

  handle(type, e) {
    let data;
    try {
      data = JSON.parse(e.data);
    } catch {
      return;   // The server sends JSON only: an event that is not has nothing to apply.
    }
    const id = Number.parseInt(e.lastEventId, 10);
    if (!this.run.apply(id, type, data)) return;
    if (type === 'done') this.close();
    this.onChange(this.run, type);
  }

  //! Simulates a dropped connection (used by the browser test): the next stream must resume.
  drop() {
    if (this.closed || !this.source) return;
    this.source.close();
    this.open();
  }

  close() {
    this.closed = true;
    clearTimeout(this.retryTimer);
    if (this.source) this.source.close();
  }
}
