// What the robot did, for the instructor watching it run on its own (autonomous or heuristic):
// each action with when it happened, the line it spoke and why, in the words the supervised
// card gives (`action_executed.words`, docs/protocol.md). The initiate grid has nothing to do
// then, so this takes its place; newest first. Once the session has ended too: the grid can
// initiate nothing, and the instructor may want to look back at what was said (a tester's
// find: after Stop, the log was gone).
import { el, keyed, setText } from "/static/dom.js";
import { clock, LABEL } from "/static/socket.js";
import { actionWords } from "/static/words.js";
import { shown, onPaint } from "/static/teach/store.js";
import { declared } from "/static/teach/scenarios.js";

const $ = (id) => document.getElementById(id);

// Who decided it, in the instructor's words; the programme and the heuristic have no card.
function how(a) {
  if (a.origin === "programme") return "from the programme";
  if (a.origin === "instructor") return "you initiated";
  if (a.origin === "heuristic") return "its fixed rule";
  if (a.validation === "accepted") return "you accepted";
  if (a.validation === "passive_accepted") return "you let it pass";
  return "on its own";
}

function why(a) {
  if (a.origin === "programme") return "Runs and walks keep the programme's time.";
  if (a.origin === "instructor") return "You chose it from the grid.";
  if (a.origin === "heuristic") return "The heuristic session's fixed rule for this moment.";
  return a.words ?? "The robot learned this from your earlier choices.";
}

// Seconds into the run: from the session's start as logged (both times are the server's).
function into(s, a) {
  const start = Date.parse(s.info?.at ?? "");
  const at = Date.parse(a.at ?? "");
  return Number.isFinite(start) && Number.isFinite(at) ? (at - start) / 1000 : null;
}

function wall(a) {
  const at = new Date(a.at ?? "");
  return Number.isNaN(at.getTime()) ? "" : at.toLocaleTimeString([], { hour: "2-digit", minute: "2-digit", hourCycle: "h23" });
}

function paint(parts) {
  const s = shown();
  if (!s || declared(s.scenario)?.panel !== "coach" || !(parts.has("side") || parts.has("acted"))) return;
  const watching = s.mode !== "supervised" || !!s.ended;
  $("acted").classList.toggle("hidden", !watching);
  $("initiate").classList.toggle("hidden", watching);
  if (!watching) return;
  setText($("acted-note"), s.acted.length ? "newest first" : "nothing yet");
  keyed($("acted-list"), [...s.acted].reverse(), (a) => a.seq, () => el("div", {},
    el("div", { class: "acted-head" }, el("span", { class: "acted-when" }), el("span", { class: "acted-what" }),
      el("span", { class: "acted-how" })),
    el("div", { class: "acted-say" }), el("div", { class: "acted-why" })), (item, a) => {
    const [when, what, by] = item.firstElementChild.children;
    const seconds = into(s, a);
    setText(when, seconds == null ? "" : `${clock(seconds)} into the run`);
    const words = actionWords(a.action);
    setText(what, `${words[0].toUpperCase()}${words.slice(1)} · ${LABEL(a.style)}`);
    setText(by, [how(a), wall(a)].filter(Boolean).join(" · "));
    item.className = a.origin;
    setText(item.children[1], a.utterance ? `“${a.utterance}”` : "(no speech)");
    setText(item.children[2], why(a));
  });
}

onPaint(paint);
