// The virtual robot: acts out the commands of one session (?session=N) or of all of them, picked
// in the corner (issue 33, item 10: the pick was an unannounced URL parameter, and every
// session's lines came mixed). When its session ends the face goes idle: no last line and green
// eyes for ever.
import { deviceAuth, askToPair, needsPairing } from "/static/pairing.js";
import { el } from "/static/dom.js";

const COLOURS = { green: "#38d96b", yellow: "#ffd23f", blue: "#3b8cff", white: "#ffffff" };
const IDLE_EYE = "#5b6478"; // dimmed: nobody is being coached
const LIST_EVERY_MS = 5000; // the picker's live sessions, refreshed
const NAMES = { c25k: "coach", nonogram: "puzzles", companion: "activities" };
const head = document.getElementById("head");
const line = document.getElementById("line");
const status = document.getElementById("status");
const picker = document.getElementById("session");
const chosen = Number(new URLSearchParams(location.search).get("session")) || null;
let nextId = 1;
let socket = null;
let live = []; // from robot.sessions
let acting = null; // the session whose command the face shows now

const described = (id) => {
  const s = live.find((x) => x.session_id === id);
  return s ? `${s.display_name} · ${NAMES[s.scenario] ?? s.scenario} (session ${id})` : `session ${id}`;
};

function idle(text) {
  document.documentElement.style.setProperty("--eye", IDLE_EYE);
  head.classList.remove("forward", "back", "cheer", "speaking");
  head.classList.add("idle");
  line.textContent = text;
  if ("speechSynthesis" in window) speechSynthesis.cancel();
}

function act(sessionId, command, argument) {
  if (chosen !== null && sessionId !== chosen) return; // another session's: not this robot's
  if (command === "rest") {
    if (chosen !== null || acting === sessionId || acting === null) {
      idle(argument === "completed" ? "The session is complete. Thank you!" : "The session has ended.");
      acting = null;
      showStatus();
    }
    return;
  }
  acting = sessionId;
  head.classList.remove("idle");
  if (command === "eye_colour") {
    document.documentElement.style.setProperty("--eye", COLOURS[argument] || argument);
  } else if (command === "lean") {
    head.classList.remove("forward", "back");
    if (argument !== "upright") head.classList.add(argument);
  } else if (command === "animate") {
    head.classList.remove("cheer");
    void head.offsetWidth; // restart the animation
    head.classList.add("cheer");
  } else if (command === "say") {
    line.textContent = argument;
    if ("speechSynthesis" in window) {
      const utterance = new SpeechSynthesisUtterance(argument);
      utterance.onstart = () => head.classList.add("speaking");
      utterance.onend = () => head.classList.remove("speaking");
      speechSynthesis.cancel();
      speechSynthesis.speak(utterance);
    }
  }
  showStatus();
}

function showStatus() {
  if (chosen !== null) {
    const on = live.some((s) => s.session_id === chosen);
    status.textContent = on ? `acting out ${described(chosen)}` : `session ${chosen}: not running, idle`;
  } else {
    status.textContent = live.length ? `all sessions (${live.length} live)` : "all sessions: none live, idle";
  }
}

// The picker: every live session, and "all"; picking one reloads the page for it, so nothing of
// the other sessions' stays on the face.
function fillPicker() {
  const options = [el("option", { value: "", text: "All sessions" }),
    ...live.map((s) => el("option", { value: String(s.session_id), text: described(s.session_id) }))];
  if (chosen !== null && !live.some((s) => s.session_id === chosen)) {
    options.push(el("option", { value: String(chosen), text: `session ${chosen} (not running)` }));
  }
  const open = document.activeElement === picker;
  if (!open) {
    picker.replaceChildren(...options);
    picker.value = chosen === null ? "" : String(chosen);
  }
}

async function refresh() {
  if (!socket || socket.readyState !== WebSocket.OPEN) return;
  socket.send(JSON.stringify({ id: nextId++, type: "robot.sessions" }));
}

function connect() {
  socket = new WebSocket(`${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/ws`);
  const send = (type, body = {}) => { const id = nextId++; socket.send(JSON.stringify({ id, type, ...body })); return id; };
  let listing = null;
  socket.onopen = () => {
    send("auth", deviceAuth("robot"));
    send("robot.subscribe", chosen !== null ? { session_id: chosen } : {});
    listing = send("robot.sessions");
  };
  socket.onmessage = (message) => {
    const data = JSON.parse(message.data);
    if (data.type === "robot") act(data.session_id, data.command, data.argument);
    else if (data.type === "result" && Array.isArray(data.result)) {
      const before = new Set(live.map((s) => s.session_id));
      live = data.result;
      if (data.id === listing && !live.some((s) => chosen === null || s.session_id === chosen)) {
        idle(""); // opened with nothing to act out
      }
      if (acting !== null && before.has(acting) && !live.some((s) => s.session_id === acting)) {
        idle("The session has ended."); // its end came while this page was away
        acting = null;
      }
      fillPicker();
      showStatus();
    } else if (data.type === "error" && needsPairing(data.error)) askToPair("robot");
  };
  socket.onclose = () => {
    status.textContent = "offline, reconnecting…";
    setTimeout(connect, 2000);
  };
}

picker.onchange = () => {
  const url = new URL(location.href);
  if (picker.value) url.searchParams.set("session", picker.value);
  else url.searchParams.delete("session");
  location.assign(url);
};
setInterval(refresh, LIST_EVERY_MS);
connect();
