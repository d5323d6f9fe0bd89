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

export function reportError(context, error) {
  console.warn(`cdnc: ${context}:`, error);
  if (error instanceof ApiError) form?.showErrors(error.errors);
  else form?.showError('', `${context}: ${error?.message ?? error}`);
  requestDraw();
}
