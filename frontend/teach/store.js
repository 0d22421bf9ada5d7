// The tablet's one store: what it knows of each live session, which one is shown, and what
// changed since the last paint. Panels paint only the parts marked changed (issue 19): the
// tabs were rebuilt 12 times in 5 s and took keyboard focus with them (issue 23, item 18).

export const store = {
  sessions: new Map(), // session id -> what the tablet knows of it
  current: null, // the session shown in full
  overview: false, // all sessions side by side, or one in full
  space: null, // the action space (Table II), from /api/actions
  staff: null, // who is signed in, from /api/auth/me
  closed: new Set(), // ended sessions the instructor closed: their events are not wanted
};

// The parts a panel may paint: "list" (tabs, overview), "live", "card", "side", "acted",
// "watch", "all".
const dirty = new Set();
const painters = [];
let scheduled = false;

export function view(id) {
  if (!store.sessions.has(id)) {
    store.sessions.set(id, { id, scenario: null, info: null, summary: null, state: null,
      suggestion: null, decisions: [], acted: [], counts: {}, suggested: false, style: null, hr: [],
      mode: "supervised", ended: false, events: [] });
  }
  return store.sessions.get(id);
}

export const shown = () => store.sessions.get(store.current) ?? null;

// `painter(parts)` runs once per batch of changes with the set of parts that changed.
export function onPaint(painter) {
  painters.push(painter);
}

// Mark parts changed; of a session's parts only those of the session shown need painting.
export function touch(sessionId, ...parts) {
  const mine = sessionId == null || sessionId === store.current;
  for (const part of parts) if (mine || part === "list") dirty.add(part);
  if (scheduled || dirty.size === 0) return;
  scheduled = true;
  queueMicrotask(() => {
    scheduled = false;
    const parts = new Set(dirty);
    dirty.clear();
    if (parts.has("all")) for (const p of ["list", "live", "card", "side", "acted", "watch"]) parts.add(p);
    for (const painter of painters) painter(parts);
  });
}

export function select(id, { overview = false } = {}) {
  store.current = id;
  store.overview = overview;
  touch(null, "all");
}

// Seconds left before a session's pending suggestion times out (the server's clock decides;
// the 2 Hz state says where it is), or null if none waits.
export function secondsLeft(s) {
  const g = s?.suggestion;
  if (!g) return null;
  const elapsed = (performance.now() - g.shownAt) / 1000;
  const fromState = s.state ? g.expires_at_elapsed_s - s.state.elapsed_s : g.expires_in_s - elapsed;
  return Math.max(0, Math.min(fromState, g.expires_in_s));
}
