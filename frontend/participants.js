// Staff's list of participants and the picture each has on the kiosks (issue 23, item 9). The
// kiosks show a picture and an initial, not a name; the picture is one of the vendored Twemoji
// animals the API checks (GET /api/participants/icons), picked here with radio buttons: native
// keyboard use (Tab into the group, arrows between pictures), each target at least 44 px.
import { el } from "/static/dom.js";
import { picture } from "/static/people.js";

const $ = (id) => document.getElementById(id);
let icons = [];
let editing = null; // the participant whose picture the form shows

const bearer = () => ({ Authorization: `Bearer ${sessionStorage.getItem("token")}` });
const named = (icon) => icon.charAt(0).toUpperCase() + icon.slice(1);

async function api(path, options = {}) {
  const answer = await fetch(path, { ...options, headers: { ...bearer(), ...(options.headers ?? {}) } });
  if (answer.status === 401) { signOut("Sign in again."); throw new Error("signed out"); }
  return answer;
}

function signOut(why) {
  sessionStorage.removeItem("token");
  $("login-error").textContent = why;
  show();
}

async function signIn(event) {
  event.preventDefault();
  const form = new URLSearchParams({ username: $("email").value, password: $("password").value });
  const answer = await fetch("/api/auth/login", { method: "POST", body: form });
  if (!answer.ok) {
    $("login-error").textContent = answer.status === 429 ? "Too many tries: wait a minute, then sign in again." : "Wrong email or password.";
    return;
  }
  sessionStorage.setItem("token", (await answer.json()).access_token); // the tablet's, too
  show();
}

async function show() {
  const signedIn = !!sessionStorage.getItem("token");
  $("login").classList.toggle("hidden", signedIn);
  $("app").classList.toggle("hidden", !signedIn);
  if (!signedIn) return;
  icons = await (await api("/api/participants/icons")).json();
  await list();
}

async function list() {
  const people = await (await api("/api/participants")).json();
  $("list").replaceChildren(...people.map((p) => {
    const change = el("button", { class: "plain", text: `Change ${p.display_name}'s picture` });
    change.onclick = () => edit(p);
    return el("li", { data: { participant: p.id } }, picture(p.icon, "avatar small"),
      el("span", { class: "who" }, el("b", { text: p.display_name }), el("span", { class: "muted", text: ` ${p.code} · ${named(p.icon)}` })), change);
  }));
}

function edit(person) {
  editing = person;
  $("edit-title").textContent = `${person.display_name}'s picture`;
  $("saved").textContent = "";
  $("pictures").replaceChildren(el("legend", { text: `Pick ${person.display_name}'s picture` }), ...icons.map((icon) => {
    const radio = el("input", { type: "radio", name: "icon", value: icon, id: `icon-${icon}` });
    radio.checked = icon === person.icon;
    return el("label", { for: `icon-${icon}`, class: "picture" }, radio, picture(icon, "avatar small"), el("span", { text: named(icon) }));
  }));
  $("edit").classList.remove("hidden");
  ($("pictures").querySelector("input:checked") ?? $("pictures").querySelector("input")).focus();
}

async function save(event) {
  event.preventDefault();
  const icon = $("pictures").querySelector("input:checked")?.value;
  if (!editing || !icon) return;
  const answer = await api(`/api/participants/${editing.id}`, {
    method: "PATCH", headers: { "Content-Type": "application/json" }, body: JSON.stringify({ icon }),
  });
  if (!answer.ok) {
    $("saved").textContent = answer.status === 403 ? "Only an instructor or an admin can change a picture." : "Not saved: try again.";
    return;
  }
  $("saved").textContent = `Saved: ${editing.display_name}'s picture is the ${icon}.`;
  editing = await answer.json();
  await list();
}

$("login").onsubmit = signIn;
$("edit").onsubmit = save;
$("cancel").onclick = () => { editing = null; $("edit").classList.add("hidden"); };
show().catch((error) => console.error(error));
