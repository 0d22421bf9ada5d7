// The instructor's tablet: sign-in, the socket, and the events that fill the store. Each panel
// (frontend/teach/) paints its own part of the page from the store when that part changes.
import { Socket } from "/static/socket.js";
import { wireSignIn } from "/static/signin.js";
import { StallWatch } from "/static/stall.js";
import { store, view, shown, touch, select } from "/static/teach/store.js";
import { need } from "/static/teach/scenarios.js";
import "/static/teach/tabs.js";
import "/static/teach/overview.js";
import "/static/teach/live.js";
import "/static/teach/acted.js";
import { watchStalls } from "/static/teach/live.js";
import { answer, wireCard } from "/static/teach/card.js";
import { wireGrid } from "/static/teach/grid.js";
import { twoTap, wireSide } from "/static/teach/side.js";
import { wireWatch } from "/static/teach/watch.js";
import { arrived, wireScreen } from "/static/teach/screen.js";
import { tickTabs } from "/static/teach/tabs.js";

const $ = (id) => document.getElementById(id);
const UNDO_MS = 15000; // the server's undo window (the server has the last word)
const EVENTS_KEPT = 200; // a watched session's feed: its last events
const ACTED_KEPT = 60; // what the robot did, as the decision list keeps 60
const stalls = new StallWatch();
let socket = null;

// -- signing in -----------------------------------------------------------------------------

const bearer = () => ({ Authorization: `Bearer ${sessionStorage.getItem("token")}` });

async function start() {
  const token = sessionStorage.getItem("token");
  if (!token) {
    $("login").classList.remove("hidden");
    return;
  }
  $("login").classList.add("hidden");
  for (const id of ["signout", "pair", "whoami", "sound"]) $(id).classList.remove("hidden");
  fetch("/api/auth/me", { headers: bearer() }).then((r) => (r.ok ? r.json() : null))
    .then((me) => { store.staff = me; touch(null, "list"); });
  socket = new Socket({ token }, {
    onEvent: receive,
    onOther: (message) => { if (message.type === "alert") { stalls.alert(message); touch(message.session_id, "live"); } },
    onStatus: (status, error) => {
      $("offline").classList.toggle("hidden", status !== "offline");
      if (status === "error" && error?.code === "unauthorized") signOut();
      if (status === "online") refreshSessions();
    },
  });
  wireCard(socket, flash);
  wireGrid(socket, flash);
  wireSide(socket, flash);
  wireWatch(socket, close);
  wireScreen(socket);
  $("close-ended").onclick = () => close(store.current);
  watchStalls(stalls);
  setInterval(tickTabs, 250);
  setInterval(refreshSessions, 3000);
}

function signOut() {
  sessionStorage.removeItem("token");
  location.reload();
}

// An ended session leaves the tablet when the instructor closes it (issue 33, item 11): never by
// itself, so that no tap meant for it lands on another runner's session. The tablet then shows
// the next live session, or the empty page with its link to the participants.
async function close(id) {
  const s = store.sessions.get(id);
  if (!s?.ended) return;
  store.closed.add(id);
  store.sessions.delete(id);
  socket.subscribed.delete(id);
  socket.call("session.unsubscribe", { session_id: id }).catch(() => {});
  const next = [...store.sessions.values()].find((o) => !o.ended);
  select(next ? next.id : null);
}

async function follow(list, scenario) {
  for (const s of list) {
    if (store.closed.has(s.session_id)) continue;
    const known = view(s.session_id);
    known.scenario = s.scenario ?? scenario;
    known.summary = s;
    need(known.scenario);
    stalls.seen(s.session_id);
    if (!socket.subscribed.has(s.session_id)) await socket.subscribe(s.session_id);
  }
}

async function refreshSessions() {
  if (!socket?.open) return;
  const live = await socket.call("sessions.list");
  const watched = await socket.call("scenarios.list");
  await follow(live, "c25k");
  await follow(watched);
  // A session the server no longer lists has ended, though its end may never have reached us
  // (a server restart): the tablet must not offer to teach it (issue 23, item 8).
  const listed = new Set([...live, ...watched].map((s) => s.session_id));
  for (const s of store.sessions.values()) {
    if (!s.ended && !listed.has(s.id) && s.summary) { s.ended = true; s.endReason ??= "no longer running"; touch(s.id, "all"); }
  }
  const next = [...store.sessions.values()].find((o) => !o.ended);
  if (store.current === null && next) select(next.id);
  touch(null, "list");
}

// -- events ---------------------------------------------------------------------------------

// What the learner figures count, kept for the whole session (the decision list keeps 60).
function counted(s, d) {
  const key = d.origin === "learner" ? d.outcome : d.outcome === "initiated" ? "initiated" : null;
  if (key) s.counts[key] = (s.counts[key] ?? 0) + 1;
}

function receive(event, seq) {
  if (store.closed.has(event.session_id)) return;
  const s = view(event.session_id);
  if (event.type === "session_started") {
    s.scenario = event.scenario ?? s.scenario ?? "c25k";
    need(s.scenario);
  }
  if (store.current === null && event.type !== "session_ended") select(event.session_id);
  if (s.scenario && s.scenario !== "c25k") {
    s.events = [...s.events, event].slice(-EVENTS_KEPT);
    if (event.type === "session_ended") { s.ended = true; s.endReason = event.reason; }
    touch(s.id, "watch", "list");
    return;
  }
  switch (event.type) {
    case "session_started": s.info = event; s.mode = event.condition; touch(s.id, "all"); break;
    case "state":
      stalls.beat(event.session_id);
      if (s.state?.readiness?.needs_examples !== event.readiness?.needs_examples) touch(s.id, "card");
      s.state = event;
      if (s.mode !== event.mode) touch(s.id, "side", "card");
      s.mode = event.mode;
      if (event.heart_rate_bpm != null) s.hr = [...s.hr.slice(-119), event.heart_rate_bpm];
      if (!event.pending && s.suggestion) { s.suggestion = null; touch(s.id, "card"); }
      touch(s.id, "live", "list", "side");
      break;
    case "suggestion":
      s.suggestion = { ...event, shownAt: performance.now() };
      if (event.origin === "learner") s.suggested = true;
      arrived(s, event);
      touch(s.id, "card", "list");
      break;
    case "decision":
      s.decisions = [event, ...s.decisions].slice(0, 60);
      counted(s, event);
      if (s.suggestion?.id === event.id) s.suggestion = null;
      if (event.trained) s.undoUntil = performance.now() + UNDO_MS;
      touch(s.id, "card", "side", "list");
      break;
    case "decision_undone": {
      const last = s.decisions.find((d) => d.trained && !d.undone);
      if (last) last.undone = true;
      if (last) s.counts.undone = (s.counts.undone ?? 0) + 1;
      s.undoUntil = 0;
      touch(s.id, "side", "card");
      break;
    }
    case "action_executed":
      s.style = event.style;
      s.acted = [...s.acted, { ...event, seq }].slice(-ACTED_KEPT);
      touch(s.id, "live", "acted");
      break;
    case "mode_changed": s.mode = event.mode; touch(s.id, "side", "card", "list"); break;
    case "session_ended": s.ended = true; s.endReason = event.reason; s.suggestion = null; touch(s.id, "all"); break;
  }
}

function flash(text) {
  $("card-why").textContent = text;
  $("card-empty").textContent = text;
}

// -- the header -----------------------------------------------------------------------------

wireSignIn((token) => {
  sessionStorage.setItem("token", token);
  start();
});
// Sign out sits apart from "Pair a screen" and asks for a second tap (issue 23, item 8).
twoTap($("signout"), { ask: () => "Tap again: sign out", act: async () => signOut(), idle: () => { $("signout").textContent = "Sign out"; } });
// A kiosk or robot page that is not paired asks for a code: the instructor makes one here.
$("pair").onclick = async () => {
  const made = await fetch("/api/devices/pairing", {
    method: "POST",
    headers: { "Content-Type": "application/json", ...bearer() },
    body: JSON.stringify({ name: `screen ${new Date().toISOString().slice(0, 16)}`, role: "kiosk" }),
  });
  if (!made.ok) return;
  $("pair-digits").textContent = (await made.json()).code;
  $("pair-code").classList.remove("hidden");
  $("pair-close").focus();
};
$("pair-close").onclick = () => { $("pair-code").classList.add("hidden"); $("pair").focus(); };
$("overview-toggle").onclick = () => select(store.current, { overview: !store.overview });
document.addEventListener("keydown", (e) => {
  if (e.target.tagName === "INPUT" || e.ctrlKey || e.metaKey || e.altKey) return;
  const key = e.key.toLowerCase();
  if (key === "a") answer("accept");
  if (key === "r") answer("refuse");
  if (key === "n" && !shown()?.suggestion?.task) answer("not_now");
});
fetch("/api/actions").then((r) => r.json()).then((data) => { store.space = data; touch(null, "side"); });
start();
