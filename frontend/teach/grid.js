// The initiate grid (Table II): one button per social action type and style; pairings the table
// lacks are disabled, and the whole grid is while the session shown cannot be taught (ended,
// autonomous, heuristic), so no tap goes to a session that is over (issue 23, item 8).
import { el } from "/static/dom.js";
import { COLOURS, LABEL } from "/static/socket.js";
import { actionWords } from "/static/words.js";
import { store, shown, onPaint } from "/static/teach/store.js";
import { declared } from "/static/teach/scenarios.js";

const $ = (id) => document.getElementById(id);
let socket = null;
let flash = () => {};
const cooling = new Set(); // buttons just tapped, off for a moment against double taps

function build() {
  const space = store.space;
  const grid = $("grid");
  const social = space.action_types.filter((t) => !space.task_types.includes(t));
  grid.append(el("h2", { class: "head corner label", text: "initiate" }));
  for (const st of space.styles) {
    grid.append(el("span", { class: "head" }, el("span", { class: "dot", style: { background: COLOURS[space.eye_colours[st]] } }), ` ${st}`));
  }
  for (const type of social) {
    grid.append(el("span", { class: "type", text: LABEL(type) }));
    for (const st of space.styles) {
      const pairing = space.pairings.find((p) => p.action_type === type && p.style === st);
      // Its style under its words, shown where the grid is a flow of buttons, not a table.
      const b = el("button", {}, el("span", { class: "act", text: pairing ? pairing.actions.map(actionWords).join(" / ") : "–" }),
        el("span", { class: "sty" }, el("span", { class: "dot", style: { background: COLOURS[space.eye_colours[st]] } }), ` ${st}`));
      b.dataset.action = `${type}/${st}`;
      b.dataset.exists = pairing ? "yes" : "no";
      if (!pairing) b.setAttribute("aria-label", `${LABEL(type)} ${st}: no such action`);
      b.onclick = () => initiate(type, st, b);
      grid.append(b);
    }
  }
}

async function initiate(type, style, button) {
  cooling.add(button);
  button.disabled = true;
  try { await socket.call("action.initiate", { session_id: store.current, action_type: type, style }); }
  catch (error) { flash(error.message); }
  finally { setTimeout(() => { cooling.delete(button); paint(new Set(["side"])); }, 800); }
}

function paint(parts) {
  const s = shown();
  if (!store.space || !s || declared(s.scenario)?.panel !== "coach" || !parts.has("side")) return;
  if (!$("grid").childElementCount) build();
  const teachable = !s.ended && s.mode === "supervised";
  $("grid-note").classList.toggle("hidden", teachable);
  $("grid").classList.toggle("hidden", !teachable); // the note takes its place: nothing moves
  $("grid-note").textContent = s.ended ? "The session has ended: nothing to initiate."
    : `Running ${s.mode}: nobody initiates.`;
  for (const b of $("grid").querySelectorAll("button")) {
    b.disabled = !teachable || b.dataset.exists === "no" || cooling.has(b);
  }
}

export function wireGrid(theSocket, theFlash) {
  socket = theSocket;
  flash = theFlash;
}

onPaint(paint);
