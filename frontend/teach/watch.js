// A session of a watched scenario (the nonogram tutor, the companion): its feed, and Stop.
import { el, setText } from "/static/dom.js";
import { store, shown, touch, onPaint } from "/static/teach/store.js";
import { declared, latest } from "/static/teach/scenarios.js";
import { twoTap } from "/static/teach/side.js";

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
  $("watch-close").classList.toggle("hidden", !s.ended);
  if (!stopping()) setText($("watch-stop"), scenario.noun ? `Stop the ${scenario.noun}` : "Stop the session");
  const lines = s.events.map((e) => scenario.describe(e)).filter(Boolean).reverse().slice(0, 80);
  $("watch-feed").replaceChildren(...lines.map(([text, kind]) => el("li", { class: kind, text })));
}

let stopping = () => false;

// Stop asks for a second tap here too, as the coach's does (issue 33, item 6: the tutor and the
// companion stopped at one tap, and a stopped session cannot be undone).
export function wireWatch(socket, close) {
  stopping = twoTap($("watch-stop"), {
    ask: () => `Tap again: stop ${shown()?.summary?.display_name ?? "this"}'s ${declared(shown()?.scenario)?.noun ?? "session"}`,
    act: async () => {
      const s = shown();
      const stop = declared(s?.scenario)?.stop;
      if (!stop || s.ended) return;
      await socket.call(stop.type, { session_id: s.id, reason: "stopped by the instructor" }).catch(() => {});
    },
    idle: () => touch(null, "watch"),
  });
  $("watch-close").onclick = () => close(store.current);
}

onPaint(paint);
