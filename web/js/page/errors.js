// The page's one way to report an error, reportError(context, error). A request the server
// refused (api.ApiError) is shown in the server's own words, each message beside the field it
// names or on the form's error line when it names none (the server lists every invalid field at
// once). Any other error (no answer, a broken one) goes on the form's error line after `context`,
// what the page was doing. Each is also logged to the console as a warning.

import { ApiError } from '../api.js';
import { requestDraw } from './scheduler.js';

let form = null;

//! The settings form whose error slots show the errors (main.js sets it).
export function setErrorForm(settings) { form = settings; }

//! `context` says what the page was doing ("start the run"); the console line names what went
//! wrong: the server's refusal with its status and messages, or no answer at all.
export function reportError(context, error) {
  if (error instanceof ApiError) {
    const what = error.status === 400 ? 'refused as invalid' : error.status === 401 ? 'needs a sign-in'
      : error.status === 403 ? 'not allowed for this account' : error.status === 404 ? 'not found' : 'refused';
    console.warn(`cdnc: ${context}: ${what} by the server (HTTP ${error.status}): ${error.errors.map((e) => e.message).join('; ')}`);
    form?.showErrors(error.errors);
  } else {
    const reason = error instanceof TypeError ? `could not reach the server (${error.message})` : `${error?.message ?? error}`;
    console.warn(`cdnc: ${context}: ${reason}`);
    form?.showError('', `${context}: ${reason}`);
  }
  requestDraw();
}
