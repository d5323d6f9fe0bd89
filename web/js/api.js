// Thin client for cdnc-server's REST API (issue 3). Every error answer is JSON {error, field}; a
// 400 for invalid input also lists every invalid field in `errors: [{field, message}]`.

import { showSignIn } from './signin.js';

export class ApiError extends Error {
  constructor(status, body) {
    super(body?.error ?? `HTTP ${status}`);
    this.status = status;
    this.field = body?.field ?? '';
    //! Every invalid field (an older server names only the first).
    this.errors = Array.isArray(body?.errors) && body.errors.length
      ? body.errors.map((e) => ({ field: e.field ?? '', message: e.message ?? '' }))
      : [{ field: this.field, message: this.message }];
  }
}

async function request(method, path, body) {
  const init = { method, headers: { Accept: 'application/json' } };
  if (body !== undefined) {
    init.headers['Content-Type'] = 'application/json';
    init.body = JSON.stringify(body);
  }
  const res = await fetch(path, init);
  const text = await res.text();
  let json = null;
  try { json = text ? JSON.parse(text) : null; } catch { json = { error: text.slice(0, 200) }; }   // not JSON (a proxy's page): its text is the error
  if (res.status === 401) showSignIn(json?.error);
  if (!res.ok) throw new ApiError(res.status, json);
  return json;
}

export const health = () => request('GET', '/api/health');
//! GET /api/config, of a controller kind and (`trajectory: 'waypoints'`) a trajectory kind as given.
export const defaultConfig = (kind, { trajectory } = {}) => {
  const query = new URLSearchParams({ ...(kind ? { kind } : {}), ...(trajectory ? { trajectory } : {}) }).toString();
  return request('GET', query ? `/api/config?${query}` : '/api/config');
};
export const controllers = () => request('GET', '/api/controllers');
//! GET /api/runs, optionally of one compare group, with more filters (`label`, `status`) as given.
export const listRuns = (group, filters = {}) => {
  const query = new URLSearchParams(Object.entries({ ...(group != null ? { group } : {}), ...filters }).map(([k, v]) => [k, String(v)])).toString();
  return request('GET', query ? `/api/runs?${query}` : '/api/runs');
};
//! A finished run's result document (samples, and kind mpc's `plans` or an online run's `predictions`).
export const getResult = (id) => request('GET', `/api/runs/${encodeURIComponent(id)}/result`);
//! POST /api/paths/preview: a trajectory's reference samples and its warnings, without a run.
export const previewPath = (body) => request('POST', '/api/paths/preview', body);
export const getRun = (id) => request('GET', `/api/runs/${encodeURIComponent(id)}`);
export const startRun = (body) => request('POST', '/api/runs', body);
//! One run per controller kind on the same settings: 201 {group, runs: [ids]}.
export const startCompare = (body) => request('POST', '/api/compare', body);
export const cancelRun = (id) => request('DELETE', `/api/runs/${encodeURIComponent(id)}`);
export const eventsUrl = (id) => `/api/runs/${encodeURIComponent(id)}/events`;
export const csvUrl = (id) => `/api/runs/${encodeURIComponent(id)}/result.csv`;
export const jsonUrl = (id) => `/api/runs/${encodeURIComponent(id)}/result`;
// Robustness studies (README, "Robustness studies").
export const startStudy = (body) => request('POST', '/api/studies', body);
export const getStudy = (id) => request('GET', `/api/studies/${encodeURIComponent(id)}`);
export const cancelStudy = (id) => request('DELETE', `/api/studies/${encodeURIComponent(id)}`);
export const studyEventsUrl = (id) => `/api/studies/${encodeURIComponent(id)}/events`;
