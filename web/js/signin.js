// The sign-in form of a server that asks for a token (docs/operations.md, "Access control").
// It is a plain GET form to `/?token=…`: the server trades a valid token for an HttpOnly session
// cookie and redirects to `/`, so the token never stays in the page, the URL or a script.

let shown = false;

//! Shows the form once, over the page, with the server's reason (a 401's message).
export function showSignIn(reason) {
  if (shown) return;
  shown = true;
  const dialog = document.createElement('dialog');
  dialog.className = 'signin';
  dialog.setAttribute('data-signin', '');
  dialog.setAttribute('aria-labelledby', 'signin-title');
  dialog.innerHTML = `
    <form method="get" action="/">
      <h2 id="signin-title">Sign in</h2>
      <p class="small">This server asks for a token. Its operator has it (a server bound beyond
        loopback without one logs a sign-in URL when it starts).</p>
      <p class="small dim" data-signin-reason></p>
      <label for="signin-token">token</label>
      <input id="signin-token" name="token" type="password" autocomplete="current-password" required>
      <button type="submit">Sign in</button>
    </form>`;
  dialog.querySelector('[data-signin-reason]').textContent = reason ?? '';
  document.body.append(dialog);
  dialog.showModal();
  dialog.querySelector('input').focus();
}
