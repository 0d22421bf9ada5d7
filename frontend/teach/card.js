// The suggestion card: what the robot would do, in whose words why, and Accept / Refuse / Not now.
// Its box keeps one size whether it holds a suggestion or not (issue 23, item 5): the initiate
// grid under it never moves under the instructor's thumb.
import { el, setText } from "/static/dom.js";
import { LABEL } from "/static/socket.js";
import { store, shown, touch, onPaint, secondsLeft } from "/static/teach/store.js";
import { declared } from "/static/teach/scenarios.js";

const $ = (id) => document.getElementById(id);

// What the card says when it holds no suggestion. The learner is shared by every session, so a
// new runner's robot may suggest within seconds (issue 33, item 8: it said "has not been taught
// yet"). While the server says the learner would act in no moment yet (`readiness.needs_examples`,
// docs/protocol.md) the card asks for an example, as the cold start needs (issue 32, item 4);
// from an older server, until it has suggested something in this session. Once it has suggested
// here it does not ask again: a refusal can leave it acting nowhere, and "Show me" then read as
// if it had forgotten everything.
function idle(s) {
  const who = s.info?.display_name ?? s.summary?.display_name ?? "this runner";
  if (s.ended) {
    const why = s.endReason?.startsWith("interrupted") ? " The server stopped while it ran." : "";
    return `${who}'s session has ended.${why} Close it when you are done with it.`;
  }
  if (s.mode === "heuristic") return "Heuristic session: the robot follows its fixed rules.";
  if (s.mode !== "supervised") return `Running ${s.mode}: the robot acts on its own.`;
  if (!s.suggested && (s.state?.readiness?.needs_examples ?? true)) {
    return "Show me: initiate what you would do. The robot learns from every action you " +
      "initiate or answer, and suggests once it has seen moments like this one.";
  }
  return "No suggestion right now. Initiate an action when you want one.";
}

function paint(parts) {
  const s = shown();
  if (!s || declared(s.scenario)?.panel !== "coach" || !parts.has("card")) return;
  const g = s.suggestion;
  $("card-empty").classList.toggle("hidden", !!g);
  $("card-body").classList.toggle("hidden", !g);
  $("card").classList.toggle("waiting", !!g);
  setText($("card-empty"), idle(s));
  $("close-ended").classList.toggle("hidden", !s.ended);
  if (!g) return;
  if (g.id !== $("card").dataset.suggestion) $("card-numbers").open = false; // a new one: its words first
  $("card").dataset.suggestion = g.id;
  setText($("card-what"), `${LABEL(g.action)} · ${g.style}`);
  setText($("card-say"), g.utterance ? `“${g.utterance}”` : "(no speech)");
  // The learner's figures stay one tap away; the card says why in the instructor's words.
  setText($("card-why"), g.task ? "From the programme: it keeps its time, you choose its style." : g.words ?? "The robot learned this from your earlier choices.");
  $("card-numbers").classList.toggle("hidden", g.task || !g.why);
  // One tap shows all of it: the words in full (the card clamps them to two lines) and the figures.
  setText($("card-numbers-text"), g.task ? "" : [g.words, g.why].filter(Boolean).join("\n\n"));
  $("notnow").classList.toggle("hidden", g.task);
  $("answers").classList.toggle("task", g.task);
  $("restyle").classList.toggle("hidden", !g.task);
  if (g.task && store.space) {
    $("restyle").replaceChildren(...store.space.styles.filter((st) => st !== g.style).map((st) =>
      Object.assign(el("button", { text: `as ${st}` }), { onclick: () => answer("accept", st) })));
  }
  tick();
}

// Four times a second: the bar shows what is left of the timeout (the server's clock decides).
export function tick() {
  const s = shown();
  const g = s?.suggestion;
  if (!g) return;
  const left = secondsLeft(s);
  setText($("card-left"), `${Math.ceil(left)} s`);
  $("countdown").firstElementChild.style.width = `${(left / g.expires_in_s) * 100}%`;
}

let socket = null;
let flash = () => {};

export async function answer(reply, style) {
  const s = shown();
  if (!s?.suggestion) return;
  const body = { session_id: s.id, suggestion_id: s.suggestion.id, answer: reply };
  if (style) body.style = style;
  s.suggestion = null;
  touch(s.id, "card", "list");
  try { await socket.call("suggestion.answer", body); } catch (error) { flash(error.message); }
}

export function wireCard(theSocket, theFlash) {
  socket = theSocket;
  flash = theFlash;
  $("accept").onclick = () => answer("accept");
  $("refuse").onclick = () => answer("refuse");
  $("notnow").onclick = () => answer("not_now");
  setInterval(tick, 250);
}

onPaint(paint);
