// Sign-in, the session's role and sign-out, for a server that asks for a token
// (docs/operations.md, "Access control").
//
// The form POSTs the token to /sign-in (never in a URL, which a proxy's access log would keep);
// the server trades a valid token for an HttpOnly session cookie and redirects back to `next`,
// the page the sign-in interrupted (a shared `#runs=…` link included). A `/?token=…` link still
// signs in. An unknown session (the server restarted) is a plain 401, which shows this form:
// the page never retries on its own, so a tab left open cannot lock its owner out.
//
// Once signed in, GET /api/session names the role: it is shown in the header beside a sign-out
// control (DELETE /api/session), and for the read role the controls that start or stop work are
// disabled.

let shown = false;

//! The page's own address without a `?token=` (it is sent back to after signing in).
function returnPath() {
  const params = new URLSearchParams(location.search);
  params.delete('token');
  const query = params.toString();
  return `${location.pathname}${query ? `?${query}` : ''}${location.hash}`;
}

//! Whether the sign-in form is showing (the event streams stop retrying then).
export const signInShown = () => shown;

//! Shows the form once, over the page, with the server's reason (a 401's message).
export function showSignIn(reason) {
  if (shown) return;
  shown = true;
  const dialog = document.createElement('dialog');
  dialog.className = 'signin';
  dialog.setAttribute('data-signin', '');
  dialog.setAttribute('aria-labelledby', 'signin-title');
  dialog.innerHTML = `
    <form method="post" action="/sign-in">
      <h2 id="signin-title">Sign in</h2>
      <p class="small">This server asks for a token. Its operator has it (a server bound beyond
        loopback without one logs a sign-in URL when it starts).</p>
      <p class="small dim" data-signin-reason></p>
      <label for="signin-token">token</label>
      <input id="signin-token" name="token" type="password" autocomplete="current-password" required>
      <button type="submit">Sign in</button>
    </form>`;
  dialog.querySelector('[data-signin-reason]').textContent = reason ?? '';
  // Sent by fetch, not as a form navigation: under the page's Referrer-Policy (no-referrer) a
  // form's POST carries `Origin: null`, which the server refuses as a cross-site write.
  const form = dialog.querySelector('form');
  form.addEventListener('submit', async (event) => {
    event.preventDefault();
    const next = returnPath();   // read now: the fragment may have changed since the form was shown
    const body = new URLSearchParams({ token: form.elements.token.value, next });
    const reasonLine = dialog.querySelector('[data-signin-reason]');
    let res;
    try {
      res = await fetch('/sign-in', { method: 'POST', body });
    } catch {
      reasonLine.textContent = 'the server could not be reached';
      return;
    }
    if (!res.ok) {
      const text = await res.text();
      reasonLine.textContent = (new DOMParser().parseFromString(text, 'text/html').body.textContent ?? text).trim();
      form.elements.token.select();
      return;
    }
    // Signed in (the redirect was followed and the cookie set): load the page it interrupted.
    const here = `${location.pathname}${location.search}`;
    const target = new URL(next, location.origin);
    if (`${target.pathname}${target.search}` === here) {
      location.hash = target.hash;
      location.reload();
    } else {
      location.assign(target.href);
    }
  });
  document.body.append(dialog);
  dialog.showModal();
  dialog.querySelector('input').focus();
}

//! The controls that change something on the server: disabled for the read role.
const WRITE_CONTROLS = '[data-action="start"], [data-action="stop"], [data-action="compare"], [data-action="open-study"], [data-action="start-study"]';
const READ_ONLY_TITLE = 'signed in with the read token: it may read runs but not start or stop them';

function keepDisabled(button) {
  button.disabled = true;
  button.title = READ_ONLY_TITLE;
  new MutationObserver(() => { if (!button.disabled) button.disabled = true; })
    .observe(button, { attributes: true, attributeFilter: ['disabled'] });
}

//! Asks the server for this session's role and shows it in the header with a sign-out button;
//! with the read role, disables the controls that write. Nothing is shown without access control.
export async function showSession() {
  let session;
  try {
    const res = await fetch('/api/session', { headers: { Accept: 'application/json' } });
    if (res.status === 401) {
      showSignIn((await res.json().catch(() => null))?.error);
      return null;
    }
    if (!res.ok) return null;
    session = await res.json();
  } catch {
    return null;
  }
  document.body.dataset.role = session.role;
  if (!session.auth) return session;
  const header = document.querySelector('header.top') ?? document.body;
  const badge = document.createElement('span');
  badge.className = 'session';
  badge.setAttribute('data-session', '');
  badge.innerHTML = '<span data-role></span> <button type="button" class="link" data-action="sign-out">sign out</button>';
  badge.querySelector('[data-role]').textContent = session.role === 'read' ? 'read-only' : 'full access';
  badge.querySelector('[data-role]').title = session.role === 'read' ? READ_ONLY_TITLE : 'signed in with the full token';
  badge.querySelector('[data-action="sign-out"]').addEventListener('click', async () => {
    await fetch('/api/session', { method: 'DELETE' }).catch(() => null);
    location.reload();
  });
  header.append(badge);
  if (session.role === 'read') {
    for (const button of document.querySelectorAll(WRITE_CONTROLS)) keepDisabled(button);
  }
  return session;
}
