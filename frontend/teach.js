// The instructor's tablet: live sessions, the suggestion card, the initiate grid, decisions.
import { Socket, clock, COLOURS, STYLE_COLOUR, LABEL } from "/static/socket.js";
import { el } from "/static/dom.js";
import { StallWatch, drawStall } from "/static/stall.js";
import { drawReadiness } from "/static/readiness.js";

const $ = (id) => document.getElementById(id);
const sessions = new Map(); // id -> what the tablet knows of it
const UNDO_MS = 15000; // the server's undo window (the server has the last word)
let current = null;
let socket = null;
let space = null;
let overview = false; // all sessions side by side, or one in full
const stalls = new StallWatch();

function view(id) {
  if (!sessions.has(id)) {
    sessions.set(id, { id, info: null, state: null, suggestion: null, decisions: [], style: null,
      hr: [], mode: "supervised", ended: false });
  }
  return sessions.get(id);
}

// -- signing in -----------------------------------------------------------------------------

async function signIn(event) {
  event.preventDefault();
  const form = new URLSearchParams({ username: $("email").value, password: $("password").value });
  const answer = await fetch("/api/auth/login", { method: "POST", body: form });
  if (!answer.ok) {
    $("login-error").textContent = "Wrong email or password.";
    return;
  }
  sessionStorage.setItem("token", (await answer.json()).access_token);
  start();
}

function start() {
  const token = sessionStorage.getItem("token");
  if (!token) {
    $("login").classList.remove("hidden");
    return;
  }
  $("login").classList.add("hidden");
  $("signout").classList.remove("hidden");
  $("pair").classList.remove("hidden");
  socket = new Socket({ token }, {
    onEvent: receive,
    onOther: (message) => { if (message.type === "alert") { stalls.alert(message); render(); } },
    onStatus: (status, error) => {
      $("offline").classList.toggle("hidden", status !== "offline");
      if (status === "error" && error?.code === "unauthorized") signOut();
      if (status === "online") refreshSessions();
    },
  });
  setInterval(refreshSessions, 3000);
  setInterval(tickCard, 250);
  setInterval(() => { const s = sessions.get(current); if (s && !s.scenario && !s.ended) drawStall($("stalled"), stalls.stalled(s.id)); }, 1000);
}

function signOut() {
  sessionStorage.removeItem("token");
  location.reload();
}

async function refreshSessions() {
  if (!socket?.open) return;
  const live = await socket.call("sessions.list");
  for (const s of live) {
    const known = view(s.session_id);
    known.summary = s;
    stalls.seen(s.session_id);
    if (!socket.subscribed.has(s.session_id)) await socket.subscribe(s.session_id);
  }
  for (const s of await socket.call("scenarios.list")) {
    const known = view(s.session_id);
    known.scenario = s.scenario;
    known.summary = s;
    if (!socket.subscribed.has(s.session_id)) await socket.subscribe(s.session_id);
  }
  if (current === null && sessions.size) current = [...sessions.keys()][0];
  render();
}

// -- the other scenarios: watched, not taught ------------------------------------------------

const pct = (p) => `${Math.round(p * 100)} %`;
const CATEGORY_NAMES = ["information", "tangible", "esteem", "emotional"]; // the arms, in order
// Each category's chance of being this person's best (Thompson) or of being drawn (Exp3).
const bestOdds = (p) => (p ?? []).map((v, i) => `${CATEGORY_NAMES[i]} ${pct(v)}`).join(", ");
function describe(event) {
  switch (event.type) {
    case "puzzle_started": return [`Puzzle ${event.index} of ${event.of} (${event.phase}): ${event.puzzle.level}, ${event.puzzle.height}×${event.puzzle.width}`];
    case "puzzle_solved": return [`Solved puzzle ${event.index} in ${Math.round(event.seconds)} s: ${event.moves} moves, ${event.mistakes} mistakes, ${event.supports} supports`];
    case "difficulty": return [`In difficulty: ${LABEL(event.rule)}`];
    case "support_given": return [`Robot gives ${event.category} support (p ${pct(event.probability)}, ${event.condition})`, "support"];
    case "support_declined": return [`${event.category} drawn, not given: ${event.reason}`, "declined"];
    case "support_rewarded": return event.learned ? [`${event.policy === "thompson" ? "Thompson" : "Exp3"}: ${event.category} rewarded ${event.reward.toFixed(2)} · best now ${bestOdds(event.probabilities)}`] : null;
    case "activity_announced": return [`${event.by === "robot" ? "Robot" : "They"} chose ${event.label}${event.probability ? ` (p ${pct(event.probability)})` : ""}`];
    case "activity_finished": return [`${event.completed ? "Finished" : "Stopped"} ${LABEL(event.activity)} after ${Math.round(event.execution_s)} s`];
    case "q_updated": return event.reward == null ? [`No rating for ${LABEL(event.activity)}`] : [`Q(${LABEL(event.activity)}) ${event.q_before.toFixed(2)} → ${event.q_after.toFixed(2)} (reward ${event.reward})`, "support"];
    case "subtitle": return [`“${event.text}”`, "declined"];
    case "session_ended": return [`Session ended: ${event.reason}`];
    default: return null;
  }
}

function drawWatch(s) {
  $("watch-who").textContent = s.summary?.display_name ?? s.info?.name ?? "";
  $("watch-what").textContent = s.scenario === "nonogram" ? "nonogram tutor" : "activity companion";
  $("watch-now").textContent = s.ended ? `ended: ${s.endReason ?? ""}` : s.now ?? "";
  $("watch-odds").textContent = s.scenario === "nonogram" && s.odds ? `Chance each support is the one that helps most: ${bestOdds(s.odds)}` : "";
  $("watch-stop").classList.toggle("hidden", s.ended);
  $("watch-feed").replaceChildren(...s.feed.map(([text, kind]) => {
    const li = document.createElement("li");
    li.textContent = text;
    if (kind) li.className = kind;
    return li;
  }));
}

// -- events ---------------------------------------------------------------------------------

function receive(event) {
  const s = view(event.session_id);
  if (event.type === "session_started" && event.scenario) s.scenario = event.scenario;
  if (s.scenario) {
    const line = describe(event);
    if (line) s.feed = [line, ...(s.feed ?? [])].slice(0, 80);
    if (event.type === "puzzle_started") s.now = `Puzzle ${event.index} of ${event.of}`;
    if (event.type === "activity_started") s.now = event.label;
    if (Array.isArray(event.probabilities) && event.probabilities.length === CATEGORY_NAMES.length) s.odds = event.probabilities;
    if (event.type === "session_ended") { s.ended = true; s.endReason = event.reason; }
    if (event.session_id === current || current === null) { current = current ?? event.session_id; render(); }
    return;
  }
  switch (event.type) {
    case "session_started": s.info = event; s.mode = event.condition; break;
    case "state":
      stalls.beat(event.session_id);
      s.state = event;
      s.mode = event.mode;
      if (event.heart_rate_bpm != null) s.hr = [...s.hr.slice(-119), event.heart_rate_bpm];
      if (!event.pending) s.suggestion = null;
      break;
    case "suggestion": s.suggestion = { ...event, shownAt: performance.now() }; break;
    case "decision":
      s.decisions = [event, ...s.decisions].slice(0, 60);
      if (s.suggestion?.id === event.id) s.suggestion = null;
      if (event.trained) s.undoUntil = performance.now() + UNDO_MS;
      break;
    case "decision_undone": {
      const last = s.decisions.find((d) => d.trained && !d.undone);
      if (last) last.undone = true;
      s.undoUntil = 0;
      break;
    }
    case "action_executed": s.style = event.style; break;
    case "mode_changed": s.mode = event.mode; break;
    case "session_ended": s.ended = true; s.endReason = event.reason; s.suggestion = null; break;
  }
  if (event.session_id === current || current === null) {
    current = current ?? event.session_id;
    render();
  }
}

// -- drawing --------------------------------------------------------------------------------

function render() {
  const live = [...sessions.values()].filter((s) => !s.ended || s.id === current);
  $("empty").classList.toggle("hidden", live.length > 0);
  $("main").classList.toggle("hidden", live.length === 0 || overview);
  $("overview").classList.toggle("hidden", live.length === 0 || !overview);
  $("overview-toggle").classList.toggle("hidden", live.length < 2);
  $("overview-toggle").classList.toggle("active", overview);
  if (overview) drawOverview(live);
  $("tabs").replaceChildren(...live.map((s) => {
    const b = document.createElement("button");
    b.textContent = s.scenario
      ? `${s.summary?.display_name ?? "…"} · ${s.scenario === "nonogram" ? "puzzles" : "activities"}`
      : `${s.info?.display_name ?? s.summary?.display_name ?? "…"} · W${s.info?.week ?? s.summary?.week}R${s.info?.run ?? s.summary?.run}`;
    b.className = s.id === current && !overview ? "active" : "";
    b.onclick = () => { current = s.id; overview = false; render(); };
    return b;
  }));
  const s = sessions.get(current);
  $("watch").classList.toggle("hidden", !s?.scenario || overview);
  if (!s) return;
  if (s.scenario) {
    $("main").classList.add("hidden");
    drawWatch(s);
    return;
  }
  drawLive(s);
  drawCard(s);
  drawSide(s);
}

function drawOverview(live) {
  $("overview").replaceChildren(...live.map((s) => {
    const b = document.createElement("button");
    const st = s.state;
    b.className = s.suggestion ? "waiting" : "";
    b.dataset.session = s.id;
    const segment = st ? [el("span", { class: `chip ${st.segment.kind}`, text: LABEL(st.segment.kind) }), " ", el("b", { text: clock(st.segment.remaining_s) })] : [];
    b.append(
      el("div", { class: "row" },
        el("b", { class: "overview-name", text: s.info?.display_name ?? "" }),
        el("span", { class: "muted", text: `W${s.info?.week ?? ""}R${s.info?.run ?? ""} · ${s.mode}` })),
      el("div", { class: "row" }, ...segment),
      el("div", { class: "row" },
        el("span", { text: `${st?.heart_rate_bpm == null ? "–" : Math.round(st.heart_rate_bpm)} bpm` }),
        el("span", { text: `${st?.speed_mph == null ? "–" : st.speed_mph.toFixed(1)} mph` })),
      el("div", { class: "muted", text: s.suggestion ? `waiting: ${LABEL(s.suggestion.action)} · ${s.suggestion.style}` : "no suggestion" }),
    );
    b.onclick = () => { current = s.id; overview = false; render(); };
    return b;
  }));
}

function drawLive(s) {
  const st = s.state;
  drawStall($("stalled"), s.ended ? null : stalls.stalled(s.id));
  if (!st) for (const id of ["segment", "segment-left", "hr", "speed", "pre", "robot", "sensors"]) $(id).textContent = "–";
  $("who").textContent = s.info?.display_name ?? "";
  $("programme").textContent = s.info ? `week ${s.info.week} · run ${s.info.run}` : "";
  if (st) {
    $("segment").textContent = LABEL(st.segment.kind);
    $("segment").className = `chip ${st.segment.kind}`;
    $("segment-left").textContent = clock(st.segment.remaining_s);
    $("progress").value = s.info ? st.elapsed_s / s.info.duration_s : 0;
    $("hr").textContent = st.heart_rate_bpm == null ? "–" : Math.round(st.heart_rate_bpm);
    $("speed").textContent = st.speed_mph == null ? "–" : st.speed_mph.toFixed(1);
    $("pre").textContent = st.pre ? LABEL(st.pre) : "–";
    $("robot").textContent = !st.robot.online ? "offline" : st.robot.speaking ? "speaking" : "ready";
    $("robot").style.color = st.robot.online ? "" : "#f87171";
    const stale = Object.entries(st.sensors ?? {}).filter(([k, v]) => v.stale && k !== "face").map(([k]) => LABEL(k));
    $("sensors").textContent = stale.length ? `no ${stale.join(", ")}` : "all live";
  }
  $("style").textContent = s.style ?? "–";
  $("eye").style.background = s.style ? COLOURS[STYLE_COLOUR[s.style]] : "transparent";
  const hr = s.hr;
  if (hr.length > 1) {
    const lo = Math.min(...hr) - 2, hi = Math.max(...hr) + 2;
    $("spark-line").setAttribute("points", hr.map((v, i) => `${(i / (hr.length - 1)) * 120},${42 - ((v - lo) / (hi - lo)) * 42}`).join(" "));
  }
}

function drawCard(s) {
  const g = s.suggestion;
  const supervised = s.mode === "supervised";
  $("card-empty").classList.toggle("hidden", !!g);
  $("card-body").classList.toggle("hidden", !g);
  $("card").classList.toggle("waiting", !!g);
  $("card-empty").textContent = supervised
    ? "No suggestion right now. Initiate an action below when you want one."
    : `Running ${s.mode}: the robot acts on its own.`;
  if (!g) return;
  $("card-what").textContent = `${LABEL(g.action)} · ${g.style}`;
  $("card-say").textContent = g.utterance ? `“${g.utterance}”` : "(no speech)";
  $("card-why").textContent = g.task ? "From the programme: check its style." : g.why;
  $("notnow").classList.toggle("hidden", g.task);
  $("answers").style.gridTemplateColumns = g.task ? "2fr 1fr" : "2fr 1fr 1fr";
  $("restyle").classList.toggle("hidden", !g.task);
  if (g.task && space) {
    $("restyle").replaceChildren(...space.styles.filter((st) => st !== g.style).map((st) => {
      const b = document.createElement("button");
      b.textContent = `as ${st}`;
      b.onclick = () => answer("accept", st);
      return b;
    }));
  }
  tickCard();
}

function tickCard() {
  const s = sessions.get(current);
  const g = s?.suggestion;
  if (!g) return;
  // The server's clock decides; this bar shows what is left of the timeout since it arrived.
  const elapsed = (performance.now() - g.shownAt) / 1000;
  const fromState = s.state ? g.expires_at_elapsed_s - s.state.elapsed_s : g.expires_in_s - elapsed;
  const left = Math.max(0, Math.min(fromState, g.expires_in_s));
  $("card-left").textContent = `${Math.ceil(left)} s`;
  $("countdown").firstElementChild.style.width = `${(left / g.expires_in_s) * 100}%`;
}

function drawSide(s) {
  // After a crash the restarted server closes the session and says so: the tablet shows why.
  $("mode-now").textContent = s.ended ? `ended: ${s.endReason ?? "stopped"}` : s.mode;
  const sw = $("switch");
  sw.classList.toggle("hidden", s.mode === "heuristic" || s.ended);
  if (!sw.classList.contains("confirm")) {
    sw.textContent = s.mode === "supervised" ? "Switch to autonomous" : "Back to supervised";
  }
  const count = (o) => s.decisions.filter((d) => d.outcome === o).length;
  const t = s.state?.thresholds;
  const rows = [["suggested", s.decisions.filter((d) => d.origin === "learner").length],
    ["accepted", count("accepted")], ["refused", count("refused")], ["not now", count("not_now")],
    ["timed out", count("passive_accepted")], ["initiated", count("initiated")],
    ["threshold (style)", t ? t.style.toFixed(2) : "–"], ["threshold (action)", t ? t.action_type.toFixed(2) : "–"]];
  $("stats").replaceChildren(...rows.flatMap(([k, v]) => {
    const a = document.createElement("span"); a.className = "muted"; a.textContent = k;
    const b = document.createElement("span"); b.textContent = v; b.dataset.stat = k;
    return [a, b];
  }));
  $("history").replaceChildren(...s.decisions.map((d) => {
    const div = document.createElement("div");
    div.className = d.undone ? `${d.outcome} undone` : d.outcome;
    div.textContent = `${LABEL(d.outcome)} · ${LABEL(d.action)} (${d.style})${d.undone ? " · undone" : ""}`;
    return div;
  }));
  $("undo").disabled = !(s.undoUntil > performance.now()) || s.mode !== "supervised";
  drawReadiness($("readiness"), s.state?.readiness, s.mode);
}

function drawGrid() {
  const grid = $("grid");
  const social = space.action_types.filter((t) => !space.task_types.includes(t));
  const exists = new Set(space.pairings.map((p) => `${p.action_type}/${p.style}`));
  grid.append(Object.assign(document.createElement("span"), { className: "head" }));
  for (const st of space.styles) {
    const h = document.createElement("span");
    h.className = "head";
    h.append(el("span", { class: "dot", style: { background: COLOURS[space.eye_colours[st]] } }), ` ${st}`);
    grid.append(h);
  }
  for (const type of social) {
    grid.append(Object.assign(document.createElement("span"), { className: "type", textContent: LABEL(type) }));
    for (const st of space.styles) {
      const b = document.createElement("button");
      const pairing = space.pairings.find((p) => p.action_type === type && p.style === st);
      b.textContent = pairing ? pairing.actions.map(LABEL).join(" / ") : "–";
      b.disabled = !exists.has(`${type}/${st}`);
      b.dataset.action = `${type}/${st}`;
      b.onclick = () => initiate(type, st, b);
      grid.append(b);
    }
  }
}

// -- commands -------------------------------------------------------------------------------

async function answer(reply, style) {
  const s = sessions.get(current);
  if (!s?.suggestion) return;
  const body = { session_id: s.id, suggestion_id: s.suggestion.id, answer: reply };
  if (style) body.style = style;
  s.suggestion = null;
  render();
  try { await socket.call("suggestion.answer", body); } catch (error) { flash(error.message); }
}

async function initiate(type, style, button) {
  button.disabled = true;
  try { await socket.call("action.initiate", { session_id: current, action_type: type, style }); }
  catch (error) { flash(error.message); }
  finally { setTimeout(() => { button.disabled = false; }, 800); }
}

let confirmTimer = null;
async function switchMode() {
  const s = sessions.get(current);
  const sw = $("switch");
  const target = s.mode === "supervised" ? "autonomous" : "supervised";
  if (!sw.classList.contains("confirm")) {
    sw.classList.add("confirm");
    sw.textContent = target === "autonomous" ? "Tap again: run on its own" : "Tap again: supervise";
    confirmTimer = setTimeout(() => { sw.classList.remove("confirm"); render(); }, 4000);
    return;
  }
  clearTimeout(confirmTimer);
  sw.classList.remove("confirm");
  try { await socket.call("session.mode", { session_id: s.id, mode: target }); }
  catch (error) { flash(error.message); }
}

function flash(text) {
  $("card-why").textContent = text;
}

$("login").onsubmit = signIn;
$("signout").onclick = signOut;
// A kiosk or robot page that is not paired asks for a code: the instructor makes one here.
$("pair").onclick = async () => {
  const answer = await fetch("/api/devices/pairing", {
    method: "POST",
    headers: { "Content-Type": "application/json", Authorization: `Bearer ${sessionStorage.getItem("token")}` },
    body: JSON.stringify({ name: `screen ${new Date().toISOString().slice(0, 16)}`, role: "kiosk" }),
  });
  if (!answer.ok) return;
  $("pair-digits").textContent = (await answer.json()).code;
  $("pair-code").classList.remove("hidden");
};
$("watch-stop").onclick = () => {
  const s = sessions.get(current);
  if (!s?.scenario) return;
  const type = s.scenario === "nonogram" ? "nonogram.stop" : "companion.end";
  socket.call(type, { session_id: s.id, reason: "stopped by the instructor" }).catch(() => {});
};
$("pair-close").onclick = () => $("pair-code").classList.add("hidden");
$("accept").onclick = () => answer("accept");
$("refuse").onclick = () => answer("refuse");
$("notnow").onclick = () => answer("not_now");
$("switch").onclick = switchMode;
$("overview-toggle").onclick = () => { overview = !overview; render(); };
$("undo").onclick = async () => {
  try { await socket.call("decision.undo", { session_id: current }); }
  catch (error) { flash(error.message); }
};
setInterval(() => { if (current !== null) drawSide(sessions.get(current)); }, 1000);
document.addEventListener("keydown", (e) => {
  if (e.target.tagName === "INPUT") return;
  const key = e.key.toLowerCase();
  if (key === "a") answer("accept");
  if (key === "r") answer("refuse");
  if (key === "n" && !sessions.get(current)?.suggestion?.task) answer("not_now");
});
fetch("/api/actions").then((r) => r.json()).then((data) => { space = data; drawGrid(); });
start();
