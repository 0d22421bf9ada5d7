// All sessions side by side: a card each, the one waiting for an answer outlined.
import { el, keyed, setText } from "/static/dom.js";
import { clock, LABEL } from "/static/socket.js";
import { store, select, onPaint } from "/static/teach/store.js";
import { declared, latest } from "/static/teach/scenarios.js";
import { listed, name, subtitle } from "/static/teach/tabs.js";

const $ = (id) => document.getElementById(id);

function card(s) {
  const b = el("button", {},
    el("b", { class: "overview-name" }), el("span", { class: "muted what" }),
    el("div", { class: "row now" }),
    el("div", { class: "row figures" }),
    el("div", { class: "muted waiting-for" }));
  b.dataset.session = s.id;
  b.onclick = () => select(s.id);
  return b;
}

function coachLines(s) {
  const st = s.state;
  const now = st ? [el("span", { class: `chip ${st.segment.kind}`, text: LABEL(st.segment.kind) }), " ",
    el("b", { text: clock(st.segment.remaining_s) })] : [el("span", { class: "muted", text: "starting…" })];
  const hr = st?.heart_rate_bpm == null ? "no heart rate yet" : `${Math.round(st.heart_rate_bpm)} bpm`;
  const speed = st?.speed_mph == null ? "no speed yet" : `${st.speed_mph.toFixed(1)} mph`;
  const waiting = s.suggestion ? `waiting: ${LABEL(s.suggestion.action)} · ${s.suggestion.style}` : "no suggestion";
  return { now, figures: [el("span", { text: hr }), el("span", { text: speed })], waiting };
}

function paint(parts) {
  const live = listed();
  $("overview").classList.toggle("hidden", live.length === 0 || !store.overview);
  if (!store.overview || !(parts.has("list") || parts.has("all"))) return;
  keyed($("overview"), live, (s) => s.id, card, (b, s) => {
    const scenario = declared(s.scenario);
    b.classList.toggle("waiting", !!s.suggestion);
    setText(b.querySelector(".overview-name"), name(s));
    const mode = scenario?.panel === "coach" ? ` · ${s.mode}` : "";
    setText(b.querySelector(".what"), `${subtitle(s)}${mode}`);
    if (scenario?.panel === "coach") {
      const lines = coachLines(s);
      b.querySelector(".now").replaceChildren(...lines.now);
      b.querySelector(".figures").replaceChildren(...lines.figures);
      setText(b.querySelector(".waiting-for"), lines.waiting);
    } else {
      b.querySelector(".now").replaceChildren(el("span", { text: s.ended ? "ended" : latest(s, "now") ?? "starting…" }));
      b.querySelector(".figures").replaceChildren(el("span", { class: "muted", text: scenario?.title ?? "" }));
      setText(b.querySelector(".waiting-for"), "watched: nothing to answer");
    }
  });
}

onPaint(paint);
