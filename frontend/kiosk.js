// The participant's kiosk: pick yourself, confirm the run, then subtitles, the countdown, the
// whole run's progress and PRE answers. Every message is in plain words with the person's name.
import { deviceAuth, askToPair, needsPairing } from "/static/pairing.js";
import { Socket, clock, LABEL } from "/static/socket.js";
import { showPeople as listPeople, askToStart, tell } from "/static/people.js";
import { plainWords } from "/static/words.js";
import { offerHelp } from "/static/help.js";

const $ = (id) => document.getElementById(id);
const PRE_OPEN_S = 30; // the faces close this long after the question if nobody answers (item 10)
const HOME_AFTER_MS = 15000; // after the end, back to the pictures by itself
// A line leaves the screen this long into the run after it came: "only 4 minutes and 24
// seconds of this warm-up to go!" stood for 70 s under a countdown reading 3:14.
const SUBTITLE_S = 10;
let sessionId = Number(sessionStorage.getItem("session")) || null;
let name = sessionStorage.getItem("name") ?? "";
let duration = null; // the whole run's length, from session_started
let preAskedAt = null; // elapsed_s when the PRE question came
let elapsed = 0; // the run's clock, from its 2 Hz state
let homeTimer = null;
let saidAt = null; // elapsed_s of the first state after the robot's line on screen came

function say(text) {
  $("subtitle").textContent = text;
  saidAt = NaN; // the next state's clock: the last one may be seconds old (a line went in 4.8 s)
}

const socket = new Socket(deviceAuth("kiosk"), {
  onEvent: receive,
  onStatus: async (status, error) => {
    if (status === "error" && needsPairing(error)) return askToPair("kiosk");
    $("offline").classList.toggle("hidden", status !== "offline");
    if (status !== "online") return;
    if (!sessionId) return showPeople();
    // After a server restart the session may be gone without a word: go back to the start.
    const live = await socket.call("sessions.list").catch(() => []);
    if (!live.some((s) => s.session_id === sessionId)) ended(restarted());
  },
});
if (sessionId) socket.subscribed.set(sessionId, 0), showRun();

async function showPeople() {
  await listPeople(socket, $("people"), ask);
}

function ask(person) {
  const which = person.week == null ? "your next run" : `week ${person.week}, run ${person.run}`;
  askToStart(person, {
    question: `Start ${which}, ${person.display_name}?`,
    detail: ["The robot will guide you: walk when it says walk, run when it says run, and go at your own pace."],
    onStart: () => begin(person),
  });
}

async function begin(person) {
  try {
    const started = await socket.call("session.start", { participant_id: person.id });
    sessionId = started.session_id;
    name = person.display_name;
    sessionStorage.setItem("session", sessionId);
    sessionStorage.setItem("name", name);
    showRun();
    $("subtitle").textContent = `Week ${started.week}, run ${started.run}. Get ready, ${name}!`;
    await socket.subscribe(sessionId);
  } catch (error) {
    tell(person, plainWords(error, person.display_name));
    showPeople();
  }
}

function showRun() {
  $("pick").classList.add("hidden");
  $("run").classList.remove("hidden");
  $("home").classList.add("hidden");
  navigator.wakeLock?.request("screen").catch(() => {}); // keep the screen on at the treadmill
}

function closePre() {
  $("pre").classList.add("hidden");
  preAskedAt = null;
}

// The server restarted under the run (a crash, an update): say so, and who can help.
const restarted = () => `Sorry${name ? `, ${name}` : ""}: the run stopped because the system had to restart. The instructor can start it again.`;

function ended(text) {
  $("subtitle").textContent = text;
  saidAt = null; // the last word stays
  $("now").style.visibility = "hidden"; // no part's clock after the end (its row stays, so
  // nothing below moves); the whole run's bar stays where the run stopped
  closePre();
  sessionStorage.removeItem("session");
  sessionStorage.removeItem("name");
  $("home").classList.remove("hidden");
  clearTimeout(homeTimer);
  homeTimer = setTimeout(() => location.reload(), HOME_AFTER_MS);
}

// What the kiosk answers a PRE answer with: "Not great" is heard, not thanked (item 12).
const REPLY = {
  good: (n) => `Great to hear, ${n}! Keep it up.`,
  ok: (n) => `Thanks, ${n}. Keep going at your own pace.`,
  not_great: (n) => `Thank you for telling me, ${n}. Slow down or walk whenever you need to: the instructor knows.`,
};

function receive(event) {
  if (event.session_id !== sessionId) return;
  if (event.type === "session_started") {
    duration = event.duration_s;
    name = event.display_name ?? name;
  } else if (event.type === "state" || event.type === "segment_started") {
    const segment = event.segment ?? event;
    $("segment").textContent = LABEL(segment.kind);
    $("segment").className = `chip ${segment.kind}`;
    if (event.segment) $("left").textContent = clock(event.segment.remaining_s);
    if (event.type === "state") elapsed = event.elapsed_s;
    if (event.type === "state" && duration) {
      $("overall-bar").value = Math.min(1, event.elapsed_s / duration);
      $("overall-text").textContent = `${clock(event.elapsed_s)} of ${clock(duration)}`;
    }
    if (event.type === "state" && preAskedAt != null && event.elapsed_s - preAskedAt > PRE_OPEN_S) closePre();
    if (event.type === "state" && Number.isNaN(saidAt)) saidAt = event.elapsed_s;
    if (event.type === "state" && saidAt != null && event.elapsed_s - saidAt >= SUBTITLE_S) {
      $("subtitle").textContent = "";
      saidAt = null;
    }
  } else if (event.type === "subtitle") {
    say(event.text);
  } else if (event.type === "pre_prompt") {
    $("pre").classList.remove("hidden");
    preAskedAt = elapsed;
  } else if (event.type === "pre_answered") {
    closePre();
    say((REPLY[event.answer] ?? REPLY.ok)(name || "friend"));
  } else if (event.type === "session_ended") {
    ended(event.status === "completed" ? `Well done, ${name}: that's the run complete!`
      : event.reason?.startsWith("interrupted") ? restarted()
      : `This run has stopped. Thank you, ${name}!`);
  }
}

for (const button of document.querySelectorAll("#pre button")) {
  button.onclick = async () => {
    closePre();
    await socket.call("pre.answer", { session_id: sessionId, answer: button.dataset.answer });
  };
}
$("home").onclick = () => location.reload();
// "I need to stop" or "I need help", to the instructor, while there is a session (issue 33, item 16).
offerHelp(socket, () => (!$("run").classList.contains("hidden") && $("home").classList.contains("hidden") ? sessionId : null));
