// A session of a watched scenario (the nonogram tutor, the companion): its feed, and Stop.
import { el, setText } from "/static/dom.js";
import { store, shown, onPaint } from "/static/teach/store.js";
import { declared, latest } from "/static/teach/scenarios.js";

const $ = (id) => document.getElementById(id);

function paint(parts) {
  const s = shown();
  const scenario = declared(s?.scenario);
  const watching = !!s && scenario?.panel === "watch" && !store.overview;
  $("watch").classList.toggle("hidden", !watching);
  if (!watching || !parts.has("watch")) return;
  setText($("watch-who"), s.summary?.display_name ?? s.info?.display_name ?? "");
  setText($("watch-what"), scenario.title);
  setText($("watch-now"), s.ended ? `ended: ${s.endReason ?? ""}` : latest(s, "now") ?? "");
  setText($("watch-odds"), latest(s, "odds") ?? "");
  $("watch-stop").classList.toggle("hidden", s.ended);
  const lines = s.events.map((e) => scenario.describe(e)).filter(Boolean).reverse().slice(0, 80);
  $("watch-feed").replaceChildren(...lines.map(([text, kind]) => el("li", { class: kind, text })));
}

export function wireWatch(socket) {
  $("watch-stop").onclick = () => {
    const s = shown();
    const stop = declared(s?.scenario)?.stop;
    if (!stop || s.ended) return;
    socket.call(stop.type, { session_id: s.id, reason: "stopped by the instructor" }).catch(() => {});
  };
}

onPaint(paint);
