// The staff pages' sign-in form (#login with #email, #password, #login-error): one POST to
// /api/auth/login, a refusal said on the form, the token handed to the page.
export function wireSignIn(onToken) {
  const $ = (id) => document.getElementById(id);
  $("login").onsubmit = async (event) => {
    event.preventDefault();
    const form = new URLSearchParams({ username: $("email").value, password: $("password").value });
    const answer = await fetch("/api/auth/login", { method: "POST", body: form });
    if (!answer.ok) {
      $("login-error").textContent = answer.status === 429
        ? "Too many tries: wait a minute, then sign in again." : "Wrong email or password.";
      return;
    }
    onToken((await answer.json()).access_token);
  };
}
