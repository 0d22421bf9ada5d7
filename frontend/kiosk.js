// The participant's kiosk: pick yourself, then subtitles, the run's countdown and PRE answers.
import { deviceAuth, askToPair, needsPairing } from "/static/pairing.js";
import { Socket, clock, LABEL } from "/static/socket.js";
import { showPeople as listPeople } from "/static/people.js";

const $ = (id) => document.getElementById(id);
let sessionId = Number(sessionStorage.getItem("session")) || null;
let chosen = null;

const socket = new Socket(deviceAuth("kiosk"), {
  onEvent: receive,
  onStatus: async (status, error) => {
    if (status === "error" && needsPairing(error)) return askToPair("kiosk");
    $("offline").classList.toggle("hidden", status !== "offline");
    if (status === "online" && !sessionId) showPeople();
  },
});
if (sessionId) socket.subscribed.set(sessionId, 0), showRun();

async function showPeople() {
  await listPeople(socket, $("people"), ask);
}

function ask(person) {
  chosen = person;
  $("confirm-text").textContent = `Start your next run, ${person.display_name}?`;
  $("confirm").classList.remove("hidden");
}

async function begin() {
  $("confirm").classList.add("hidden");
  try {
    const started = await socket.call("session.start", { participant_id: chosen.id });
    sessionId = started.session_id;
    sessionStorage.setItem("session", sessionId);
    showRun();
    $("subtitle").textContent = `Week ${started.week}, run ${started.run}. Get ready, ${chosen.display_name}!`;
    await socket.subscribe(sessionId);
  } catch (error) {
    $("confirm-text").textContent = error.message;
    $("confirm").classList.remove("hidden");
  }
}

function showRun() {
  $("pick").classList.add("hidden");
  $("run").classList.remove("hidden");
  navigator.wakeLock?.request("screen").catch(() => {}); // keep the screen on at the treadmill
}

function receive(event) {
  if (event.session_id !== sessionId) return;
  if (event.type === "state" || event.type === "segment_started") {
    const segment = event.segment ?? event;
    $("segment").textContent = LABEL(segment.kind);
    $("segment").className = `chip ${segment.kind}`;
    if (event.segment) $("left").textContent = clock(event.segment.remaining_s);
  } else if (event.type === "subtitle") {
    $("subtitle").textContent = event.text;
  } else if (event.type === "pre_prompt") {
    $("pre").classList.remove("hidden");
  } else if (event.type === "pre_answered") {
    $("pre").classList.add("hidden");
    $("subtitle").textContent = "Thank you!";
  } else if (event.type === "session_ended") {
    $("subtitle").textContent = event.status === "completed" ? "Well done, that's the run complete!" : "The session has ended.";
    $("pre").classList.add("hidden");
    sessionStorage.removeItem("session");
    setTimeout(() => location.reload(), 15000);
  }
}

for (const button of document.querySelectorAll("#pre button")) {
  button.onclick = async () => {
    $("pre").classList.add("hidden");
    await socket.call("pre.answer", { session_id: sessionId, answer: button.dataset.answer });
  };
}
$("go").onclick = begin;
$("back").onclick = () => $("confirm").classList.add("hidden");
