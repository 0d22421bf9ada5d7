// A participant's "I need to stop" or "I need help" from a kiosk (issue 33, item 16), on the
// tablet at once and above everything: a banner across the top, whichever session is shown, with
// who, which and when, "Show" (that session) and "Seen". The call is the session's `help_called`
// event, logged before it reached the tablet; a replay brings back a call not yet marked seen.
// Loaded by teach.html on its own (the panel code is frontend/teach.js and frontend/teach/).
import { el } from "/static/dom.js";
import { store, select, onPaint } from "/static/teach/store.js";

const SEEN_KEY = "insitu-help-seen"; // calls marked seen on this tablet, as "session:seq"
const WORDS = { stop: "needs to stop", help: "asks for help" };
const calls = new Map(); // "session:seq" -> { sessionId, seq, need, at }
const seen = new Set(JSON.parse(sessionStorage.getItem(SEEN_KEY) ?? "[]"));

document.head.append(el("link", { rel: "stylesheet", href: "/static/teach/help.css" }));
const banner = el("section", { id: "help-calls", class: "hidden", role: "alert", "aria-label": "calls from the kiosks" });
document.body.prepend(banner);

const nameOf = (id) => {
  const s = store.sessions.get(id);
  return s?.info?.display_name ?? s?.summary?.display_name ?? `Session ${id}`;
};
const when = (iso) => new Date(iso).toLocaleTimeString([], { hour: "2-digit", minute: "2-digit" });

function paint() {
  const open = [...calls.values()].filter((c) => !seen.has(c.key) && !store.sessions.get(c.sessionId)?.ended);
  banner.classList.toggle("hidden", open.length === 0);
  banner.replaceChildren(...open.map((c) => {
    const show = el("button", { type: "button", class: "show", text: "Show" });
    show.onclick = () => select(c.sessionId);
    const done = el("button", { type: "button", class: "seen", text: "Seen" });
    done.onclick = () => {
      seen.add(c.key);
      sessionStorage.setItem(SEEN_KEY, JSON.stringify([...seen].slice(-200)));
      paint();
    };
    return el("div", { class: `call ${c.need}`, data: { session: c.sessionId } },
      el("strong", { text: `${nameOf(c.sessionId)} ${WORDS[c.need] ?? "called"}` }),
      el("span", { class: "when", text: ` at ${when(c.at)}, from the kiosk` }), show, done);
  }));
}

function alertInstructor() {
  navigator.vibrate?.([300, 120, 300]);
  try { // a short double beep; a tablet that blocks sound still shows the banner
    const audio = new AudioContext();
    for (const start of [0, 0.3]) {
      const tone = audio.createOscillator();
      tone.frequency.value = 880;
      tone.connect(audio.destination);
      tone.start(audio.currentTime + start);
      tone.stop(audio.currentTime + start + 0.18);
    }
  } catch { /* no sound here */ }
}

addEventListener("insitu:event", ({ detail: { event, seq } }) => {
  if (event.type !== "help_called") return;
  const key = `${event.session_id}:${seq}`;
  if (calls.has(key)) return;
  calls.set(key, { key, sessionId: event.session_id, seq, need: event.need, at: event.at });
  if (!seen.has(key)) alertInstructor();
  paint();
});
onPaint((parts) => { if (parts.has("list") && calls.size) paint(); }); // names arrive, sessions end
