// The header: one tab per live session (kept, not rebuilt: focus survives the 2 Hz updates),
// the overview toggle, and who is signed in.
import { el, keyed, setText } from "/static/dom.js";
import { store, select, onPaint, secondsLeft } from "/static/teach/store.js";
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
      // The spaces between are for what is read aloud ("Kim puzzles"); the grid lays out none.
      const b = el("button", {}, el("span", { class: "tab-name" }), " ", el("span", { class: "tab-sub" }),
        " ", el("span", { class: "tab-wait hidden" }));
      b.onclick = () => select(s.id);
      return b;
    },
    (b, s) => {
      setText(b.querySelector(".tab-name"), name(s));
      b.title = name(s); // the tab may cut a long name short: here it is whole
      setText(b.querySelector(".tab-sub"), `${subtitle(s)}${s.ended ? " · ended" : ""}`);
      drawWait(b, s);
      const active = s.id === store.current && !store.overview;
      b.classList.toggle("active", active);
      if (active) b.setAttribute("aria-current", "page");
      else b.removeAttribute("aria-current");
    });
  const who = store.staff ? `${store.staff.display_name ?? store.staff.email} (${store.staff.role})` : "";
  setText($("whoami"), who);
  $("signout").title = who ? `Signed in as ${who}` : ""; // where the header has no room for it
}

// A tab whose session has a suggestion waiting says so, with its seconds left (issue 33, item 1:
// the tab of the runner not shown looked the same while 6 of 9 suggestions timed out).
function drawWait(b, s) {
  const left = secondsLeft(s);
  const wait = b.querySelector(".tab-wait");
  b.classList.toggle("waiting", left != null);
  wait.classList.toggle("hidden", left == null);
  b.querySelector(".tab-sub").classList.toggle("hidden", left != null); // one height, waiting or not
  if (left != null) setText(wait, `suggestion · ${Math.ceil(left)} s`);
}

export function tickTabs() {
  for (const b of $("tabs").children) {
    const s = store.sessions.get(Number(b.dataset.key));
    if (s) drawWait(b, s);
  }
}

onPaint(paint);
