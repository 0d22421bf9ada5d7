// Staff's list of participants and the picture each has on the kiosks (issue 23, item 9). The
// kiosks show a picture and an initial, not a name; the picture is one of the vendored Twemoji
// animals the API checks (GET /api/participants/icons), picked here with radio buttons: native
// keyboard use (Tab into the group, arrows between pictures), each target at least 44 px.
import { el } from "/static/dom.js";
import { picture } from "/static/people.js";
import { wireSignIn } from "/static/signin.js";

const $ = (id) => document.getElementById(id);
let icons = [];
let editing = null; // the participant whose picture the form shows
let editor = false; // an instructor or an admin: the API lets no one else enrol or change
const EDITORS = new Set(["instructor", "admin"]);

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

async function show() {
  const signedIn = !!sessionStorage.getItem("token");
  $("login").classList.toggle("hidden", signedIn);
  $("app").classList.toggle("hidden", !signedIn);
  if (!signedIn) return;
  const me = await (await api("/api/auth/me")).json();
  editor = EDITORS.has(me.role);
  // A researcher sees who is enrolled and with which picture, and is told who changes them,
  // rather than filling in a form that is refused on saving.
  $("enrol").classList.toggle("hidden", !editor);
  $("read-only").classList.toggle("hidden", editor);
  if (!editor) $("edit").classList.add("hidden");
  icons = await (await api("/api/participants/icons")).json();
  await list();
}

async function list() {
  people = await (await api("/api/participants")).json();
  $("list").replaceChildren(...people.map((p) => {
    const row = el("li", { data: { participant: p.id } }, picture(p.icon, "avatar small"),
      el("span", { class: "who" }, el("b", { text: p.display_name }), el("span", { class: "muted", text: ` ${p.code} · ${named(p.icon)}` })));
    if (editor) {
      const change = el("button", { class: "plain", text: `Change ${p.display_name}'s picture` });
      change.onclick = () => edit(p);
      row.append(change);
    }
    return row;
  }));
}

// The questionnaire's scores in Table III, each in [0, 1] (app/participants/schemas.py), in
// plain words: the form asked for "Elaboration self/expert" and gave no help (issue 33, item 12).
// A box left empty is "not known": the server stores null and the learner leaves the feature
// out, as it does a sensor that has not spoken.
const BIG_FIVE = "Big Five";
const SCORES = [
  ["extroversion", "Extroversion", `${BIG_FIVE}: 1 outgoing and sociable, 0 reserved.`],
  ["agreeableness", "Agreeableness", `${BIG_FIVE}: 1 warm and cooperative, 0 critical.`],
  ["conscientiousness", "Conscientiousness", `${BIG_FIVE}: 1 organised and dependable, 0 easy-going.`],
  ["emotional_stability", "Emotional stability", `${BIG_FIVE}: 1 calm under stress, 0 easily worried.`],
  ["openness", "Openness to experience", `${BIG_FIVE}: 1 curious about new things, 0 keeps to the known.`],
  ["activity_level", "Activity level", "Their answer to the activity question: 0 not active day to day, 1 very active."],
  ["elaboration_self", "Thinking it through, their own rating", "Elaboration: three questions on how much they think about and take in the exercise, answered by them; the sum as a share of the highest."],
  ["elaboration_expert", "Thinking it through, the instructor's rating", "The same three elaboration questions, answered by the instructor about them."],
];
const NOT_KNOWN = "not known";

function scoreFields() {
  const first = $("resting_heart_rate").parentElement;
  for (const [name, label, help] of SCORES) {
    const input = el("input", { id: name, type: "number", min: 0, max: 1, step: 0.01, placeholder: NOT_KNOWN, "aria-describedby": `${name}-help` });
    first.before(el("div", { class: "field" }, el("label", { for: name, text: `${label} (0 to 1)` }), input,
      el("small", { id: `${name}-help`, class: "muted help", text: help })));
  }
}

// A box left empty is null ("not known"); anything else is a number the API checks.
const value = (id) => ($(id).value.trim() === "" ? null : Number($(id).value));

let people = []; // every participant, for the pictures someone has already
const initialOf = (name) => ([...(name ?? "").trim()][0] ?? "").toUpperCase();

// The pictures as radio buttons, `checked` picked; `who` names whose they are. A picture that
// someone else with the same initial has is offered no more: the kiosk shows a picture and an
// initial, so the two would look the same (the server refuses it too).
function pictures(who, checked) {
  $("pictures").replaceChildren(el("legend", { text: `Pick ${who} picture` }), ...icons.map((icon) => {
    const radio = el("input", { type: "radio", name: "icon", value: icon, id: `icon-${icon}`, required: "" });
    radio.checked = icon === checked;
    return el("label", { for: `icon-${icon}`, class: "picture", data: { icon } }, radio, picture(icon, "avatar small"),
      el("span", { text: named(icon) }), el("span", { class: "owner muted" }));
  }));
  markTaken();
}

function markTaken() {
  const name = editing ? editing.display_name : $("display-name").value;
  const mine = initialOf(name);
  for (const label of $("pictures").querySelectorAll("label.picture")) {
    const icon = label.dataset.icon;
    const owners = people.filter((p) => p.icon === icon && p.id !== editing?.id);
    const clash = mine !== "" && owners.some((p) => initialOf(p.display_name) === mine);
    const radio = label.querySelector("input");
    radio.disabled = clash;
    if (clash) radio.checked = false;
    label.classList.toggle("taken", clash);
    label.querySelector(".owner").textContent = owners.length ? `${owners.map((p) => p.display_name).join(", ")}'s` : "";
  }
}

function showForm(enrolling) {
  $("record").disabled = !enrolling; // a disabled field is neither sent nor checked
  $("record").classList.toggle("hidden", !enrolling);
  $("save").textContent = enrolling ? "Enrol" : "Save the picture";
  $("saved").textContent = "";
  $("edit").classList.remove("hidden");
}

function edit(person) {
  editing = person;
  $("edit-title").textContent = `${person.display_name}'s picture`;
  pictures(`${person.display_name}'s`, person.icon);
  showForm(false);
  ($("pictures").querySelector("input:checked") ?? $("pictures").querySelector("input")).focus();
}

function enrol() {
  editing = null;
  $("edit-title").textContent = "Enrol a participant";
  for (const input of $("record").querySelectorAll("input")) input.value = "";
  pictures("their", null);
  showForm(true);
  $("code").focus();
}

// What the API refused, in words: the field it names, or the code already taken.
async function refusal(answer) {
  if (answer.status === 403) return "Only an instructor or an admin can do this.";
  const body = await answer.json().catch(() => ({}));
  if (answer.status === 409) return `Not saved: ${body.detail ?? "that code is taken"}.`;
  const fields = Array.isArray(body.detail) ? body.detail.map((e) => String(e.loc?.at(-1)).replaceAll("_", " ")) : [];
  return fields.length ? `Not saved: check ${fields.join(", ")}.` : "Not saved: try again.";
}

async function save(event) {
  event.preventDefault();
  const icon = $("pictures").querySelector("input:checked")?.value;
  if (!icon) return;
  const record = { code: $("code").value, display_name: $("display-name").value, icon,
    resting_heart_rate: value("resting_heart_rate"), ...Object.fromEntries(SCORES.map(([k]) => [k, value(k)])) };
  const answer = editing
    ? await api(`/api/participants/${editing.id}`, { method: "PATCH", headers: { "Content-Type": "application/json" }, body: JSON.stringify({ icon }) })
    : await api("/api/participants", { method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(record) });
  if (!answer.ok) {
    $("saved").textContent = await refusal(answer);
    return;
  }
  const person = await answer.json();
  await list();
  if (!editing) edit(person);
  editing = person;
  $("saved").textContent = `Saved: ${person.display_name}'s picture is the ${icon}.`;
}

scoreFields();
$("display-name").addEventListener("input", markTaken);
wireSignIn((token) => {
  sessionStorage.setItem("token", token); // the tablet's, too
  show();
});
$("enrol").onclick = enrol;
$("edit").onsubmit = save;
$("cancel").onclick = () => { editing = null; $("edit").classList.add("hidden"); };
show().catch((error) => console.error(error));
