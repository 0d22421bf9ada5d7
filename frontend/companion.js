// The activity companion's kiosk (paper 002): the menu, photos, videos and music, stop, rating.
// Every item is generated here from its activity and number: nothing is fetched from outside.
import { deviceAuth, askToPair, needsPairing } from "/static/pairing.js";
import { Socket } from "/static/socket.js";
import { el } from "/static/dom.js";
import { showPeople as listPeople, askToStart, tell } from "/static/people.js";
import { plainWords } from "/static/words.js";
import { offerHelp } from "/static/help.js";
import { render, stopMedia } from "/static/media.js";

const $ = (id) => document.getElementById(id);
const condition = new URLSearchParams(location.search).get("condition") || "combined";
let sessionId = Number(sessionStorage.getItem("companion")) || null;
let running = null;

const socket = new Socket(deviceAuth("kiosk"), {
  onEvent: receive,
  onStatus: async (status, error) => {
    if (status === "error" && needsPairing(error)) return askToPair("kiosk");
    $("offline").classList.toggle("hidden", status !== "offline");
    if (status !== "online") return;
    if (sessionId) await resume();
    else showPeople();
  },
});

function only(id) {
  for (const s of ["pick", "choose", "show", "done"]) $(s).classList.toggle("hidden", s !== id);
}

async function showPeople() {
  only("pick");
  await listPeople(socket, $("people"), (person) => askToStart(person, {
    question: `Start the activities, ${person.display_name}?`,
    detail: ["Pick photos, videos or music, or let the robot choose. Afterwards, say how much you liked it."],
    onStart: () => begin(person),
  }));
}

async function begin(person) {
  try {
    const view = await socket.call("companion.start", { participant_id: person.id, condition });
    sessionId = view.session_id;
    sessionStorage.setItem("companion", sessionId);
    socket.subscribed.set(sessionId, 0);
    await socket.subscribe(sessionId);
  } catch (error) {
    tell(person, plainWords(error, person.display_name));
    showPeople();
  }
}

async function resume() {
  try {
    await socket.call("companion.view", { session_id: sessionId });
    await socket.subscribe(sessionId);
  } catch {
    sessionStorage.removeItem("companion");
    sessionId = null;
    showPeople();
  }
}

function menu(categories) {
  only("choose");
  $("menu").replaceChildren(...Object.entries(categories).map(([category, list]) => {
    const column = document.createElement("div");
    column.append(el("h2", { text: category }));
    const buttons = document.createElement("div");
    buttons.className = "list";
    for (const a of list) {
      const b = document.createElement("button");
      b.textContent = a.label[0].toUpperCase() + a.label.slice(1);
      b.dataset.activity = a.name;
      b.onclick = () => socket.call("companion.pick", { session_id: sessionId, activity: a.name }).catch((e) => say(e.message));
      buttons.append(b);
    }
    column.append(buttons);
    return column;
  }));
}

function receive(event, seq) {
  if (event.session_id !== sessionId) return;
  if (event.type === "menu_opened" || event.type === "activity_announced") $("rating").classList.add("hidden");
  switch (event.type) {
    case "menu_opened": menu(event.categories); break;
    case "activity_started":
      running = event;
      only("show");
      $("what").textContent = event.label[0].toUpperCase() + event.label.slice(1);
      progress(0, 0, 0);
      break;
    case "item_shown":
      if (!running) break;
      render($("stage"), running.category, event.activity, event.number, running.item_s);
      progress(event.index / running.items.length, (event.index + 1) / running.items.length, running.item_s);
      break;
    case "activity_paused":
      $("confirm-text").textContent = event.text;
      $("confirm").classList.remove("hidden");
      break;
    // The stop question was said as a subtitle too: answered, it goes (issue 33, item 15).
    case "activity_resumed": $("confirm").classList.add("hidden"); say(""); break;
    case "activity_finished":
      $("confirm").classList.add("hidden");
      say("");
      stopMedia();
      running = null;
      break;
    case "rating_requested":
      $("rating-text").textContent = event.text;
      $("rating").classList.remove("hidden");
      break;
    case "subtitle": say(event.text); break;
    case "companion_finished":
    case "session_ended":
      stopMedia();
      $("rating").classList.add("hidden");
      $("confirm").classList.add("hidden");
      say(""); // the last announcement is not left under the end screen
      only("done");
      sessionStorage.removeItem("companion");
      setTimeout(() => location.reload(), 20000);
      break;
  }
}

function say(text) { $("subtitle").textContent = text; }

// The bar fills over the item's own time: a song's three minutes move it from empty to full.
function progress(from, to, seconds) {
  const bar = $("progress").firstElementChild;
  bar.style.transition = "none";
  bar.style.width = `${from * 100}%`;
  requestAnimationFrame(() => {
    bar.style.transition = `width ${seconds}s linear`;
    bar.style.width = `${to * 100}%`;
  });
}

$("stop").onclick = () => socket.call("companion.stop_activity", { session_id: sessionId }).catch((e) => say(e.message));
$("confirm-yes").onclick = () => socket.call("companion.confirm", { session_id: sessionId, stop: true });
$("confirm-no").onclick = () => socket.call("companion.confirm", { session_id: sessionId, stop: false });
$("stars").replaceChildren(...[0, 1, 2, 3, 4, 5].map((n) => {
  const b = document.createElement("button");
  b.dataset.rating = n;
  b.setAttribute("aria-label", `${n} out of 5`);
  // The number, and its stars below it: six buttons of one width in one row (the five stars
  // wrapped onto a row of their own, issue 33, item 15).
  b.append(el("span", { class: "n", text: String(n) }), el("span", { class: "stars", text: n === 0 ? "–" : "★".repeat(n), "aria-hidden": "true" }));
  b.onclick = () => socket.call("companion.rate", { session_id: sessionId, rating: n })
    .then(() => $("rating").classList.add("hidden"))
    .catch((e) => say(e.message));
  return b;
}));
// "I need to stop" or "I need help", to the instructor, while there is a session (issue 33, item 16).
offerHelp(socket, () => ($("done").classList.contains("hidden") && $("pick").classList.contains("hidden") ? sessionId : null));
