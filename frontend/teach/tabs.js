// The header: one tab per live session (kept, not rebuilt: focus survives the 2 Hz updates),
// the overview toggle, and who is signed in.
import { keyed, setText } from "/static/dom.js";
import { store, select, onPaint } from "/static/teach/store.js";
import { declared } from "/static/teach/scenarios.js";

const $ = (id) => document.getElementById(id);

// The sessions the tablet lists: live ones, and the one shown even after it ended.
export const listed = () => [...store.sessions.values()].filter((s) => !s.ended || s.id === store.current);

export function name(s) {
  return s.info?.display_name ?? s.summary?.display_name ?? "…";
}

export function subtitle(s) {
  const noun = declared(s.scenario)?.noun;
  if (noun) return noun;
  const week = s.info?.week ?? s.summary?.week;
  const run = s.info?.run ?? s.summary?.run;
  return week == null ? "" : `week ${week}, run ${run}`;
}

function paint(parts) {
  if (!parts.has("list")) return;
  const live = listed();
  $("empty").classList.toggle("hidden", live.length > 0);
  $("overview-toggle").classList.toggle("hidden", live.length < 2);
  $("overview-toggle").classList.toggle("active", store.overview);
  $("overview-toggle").setAttribute("aria-pressed", String(store.overview));
  keyed($("tabs"), live, (s) => s.id,
    (s) => {
      const b = document.createElement("button");
      b.onclick = () => select(s.id);
      return b;
    },
    (b, s) => {
      setText(b, `${name(s)} · ${subtitle(s)}${s.ended ? " · ended" : ""}`);
      const active = s.id === store.current && !store.overview;
      b.classList.toggle("active", active);
      if (active) b.setAttribute("aria-current", "page");
      else b.removeAttribute("aria-current");
    });
  const who = store.staff ? `${store.staff.display_name ?? store.staff.email} (${store.staff.role})` : "";
  setText($("whoami"), who);
  $("signout").title = who ? `Signed in as ${who}` : ""; // where the header has no room for it
}

onPaint(paint);
