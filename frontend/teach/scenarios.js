// Each scenario declares how the tablet shows it, in /static/scenarios/<name>.js: which panel
// (coach: taught live; watch: a feed), its noun for the tab, its feed lines, how to stop it.
// The tablet names no scenario itself; a C25K session (from sessions.list) is "c25k".
import { touch } from "/static/teach/store.js";

const NAME = /^[a-z0-9_]{1,32}$/;
const loaded = new Map(); // name -> the declaration, once its module has arrived
const asked = new Set();

export function declared(name) {
  return loaded.get(name) ?? null;
}

// Load a scenario's declaration once; the tablet repaints everything when it arrives.
export function need(name) {
  if (!NAME.test(name) || asked.has(name)) return;
  asked.add(name);
  import(`/static/scenarios/${name}.js`)
    .then((module) => { loaded.set(name, module.default); touch(null, "all"); })
    .catch(() => asked.delete(name)); // asked again on the next refresh
}

// The last thing a watched session's events say about `what` ("now", "odds"), or null.
export function latest(s, what) {
  const scenario = declared(s.scenario);
  let found = null;
  if (scenario) for (const event of s.events) found = scenario[what](event) ?? found;
  return found;
}
