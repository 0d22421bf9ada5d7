// The side panel of a coached session: mode and its two-tap switch, the learner's figures,
// readiness, the decision log with undo, and stopping the session (issue 23, item 1).
import { el, keyed, setText } from "/static/dom.js";
import { LABEL } from "/static/socket.js";
import { drawReadiness } from "/static/readiness.js";
import { store, shown, touch, onPaint } from "/static/teach/store.js";
import { declared } from "/static/teach/scenarios.js";

const $ = (id) => document.getElementById(id);
const CONFIRM_MS = 4000; // a second tap within this confirms a switch, a stop or a sign-out
let socket = null;
let flash = () => {};

// A button that acts on the second tap only, saying what the second tap will do.
export function twoTap(button, { ask, act, idle }) {
  let timer = null;
  const reset = () => { button.classList.remove("confirm"); timer = null; idle(); };
  button.onclick = async () => {
    if (!button.classList.contains("confirm")) {
      button.classList.add("confirm");
      button.textContent = ask();
      timer = setTimeout(reset, CONFIRM_MS);
      return;
    }
    clearTimeout(timer);
    reset();
    await act();
  };
  return () => button.classList.contains("confirm");
}

function paint(parts) {
  const s = shown();
  if (!s || declared(s.scenario)?.panel !== "coach" || !parts.has("side")) return;
  // After a crash the restarted server closes the session and says so: the tablet shows why.
  setText($("mode-now"), s.ended ? `ended: ${(s.endReason ?? "stopped").replace(/^interrupted: /, "")}` : s.mode);
  $("switch").classList.toggle("hidden", s.mode === "heuristic" || s.ended);
  if (!switching()) setText($("switch"), s.mode === "supervised" ? "Switch to autonomous" : "Back to supervised");
  $("stop").classList.toggle("hidden", s.ended);
  if (!stopping()) setText($("stop"), "Stop the session");
  // The robot's own suggestions only (not the programme's runs and walks), each counted once
  // by how it ended, so the rows under "suggested" add up to it (issue 33, item 7: programme
  // cues were counted in some rows only, and "accepted 8" stood beside "suggested 10").
  const c = s.counts;
  const n = (k) => c[k] ?? 0;
  const ends = [["accepted", n("accepted") + n("restyled")], ["refused", n("refused")],
    ["not now", n("not_now")], ["let pass", n("passive_accepted")],
    ["unseen, not run", n("unseen")], ["withdrawn", n("withdrawn")]];
  const t = s.state?.thresholds;
  // In three short groups that wrap to the panel's width, so that the panel is whole on the
  // screen at every tablet size (a row a figure scrolled inside it at 1280x800 and 768x1024):
  // what it suggested and how each ended, what you did, and its two thresholds.
  const groups = [
    [["suggested", ends.reduce((sum, [, v]) => sum + v, 0)],
      ...ends.filter(([k, v]) => v > 0 || ["accepted", "refused", "not now", "let pass"].includes(k))],
    [["you initiated", n("initiated")], ["undone", n("undone")]],
    [["threshold (style)", t ? t.style.toFixed(2) : "–", "threshold: style"],
      ["threshold (action)", t ? t.action_type.toFixed(2) : "–", "action"]],
  ];
  setText($("stats-note"), "Its suggestions (not runs and walks):");
  keyed($("stats"), groups, ([[k]]) => k, () => el("div", { class: "stat-group" }), (group, rows) => {
    keyed(group, rows, ([k]) => k, ([k, , shown]) => el("span", { class: "stat" }, el("span", { class: "muted", text: shown ?? k }), el("span")),
      (row, [k, v]) => { const b = row.lastElementChild; b.dataset.stat = k; setText(b, v); });
  });
  keyed($("history"), s.decisions, (d) => `${d.id}/${d.at ?? ""}/${d.outcome}`, () => el("div"), (div, d) => {
    div.className = d.undone ? `${d.outcome} undone` : d.outcome;
    setText(div, `${LABEL(d.outcome)} · ${LABEL(d.action)} (${d.style})${d.undone ? " · undone" : ""}`);
  });
  $("undo").disabled = !(s.undoUntil > performance.now()) || s.mode !== "supervised" || s.ended;
  // An ended session keeps its counts; there is nothing to undo, and no advice on going on.
  $("undo").classList.toggle("hidden", !!s.ended);
  drawReadiness($("readiness"), s.ended ? null : s.state?.readiness, s.mode);
}

let switching = () => false;
let stopping = () => false;

export function wireSide(theSocket, theFlash) {
  socket = theSocket;
  flash = theFlash;
  switching = twoTap($("switch"), {
    ask: () => (shown()?.mode === "supervised" ? "Tap again: run on its own" : "Tap again: supervise"),
    act: async () => {
      const s = shown();
      const mode = s.mode === "supervised" ? "autonomous" : "supervised";
      try { await socket.call("session.mode", { session_id: s.id, mode }); } catch (error) { flash(error.message); }
    },
    idle: () => touch(null, "side"),
  });
  stopping = twoTap($("stop"), {
    ask: () => `Tap again: stop ${shown()?.info?.display_name ?? "this"}'s run`,
    act: async () => {
      const s = shown();
      try { await socket.call(declared(s.scenario).stop.type, { session_id: s.id, reason: "stopped by the instructor" }); }
      catch (error) { flash(error.message); }
    },
    idle: () => touch(null, "side"),
  });
  $("undo").onclick = async () => {
    try { await socket.call("decision.undo", { session_id: store.current }); } catch (error) { flash(error.message); }
  };
  setInterval(() => touch(null, "side"), 1000); // the undo window closes with no event
}

onPaint(paint);
