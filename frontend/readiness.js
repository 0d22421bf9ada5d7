// Readiness for autonomous mode (issue 16): the rolling acceptance and the learner's projected
// autonomous rate against the instructor's own, from the 2 Hz state's `readiness`.
// DOM built with createElement and textContent only: nothing here is parsed as HTML.

const READY_ACCEPTANCE = 0.8; // the acceptance the project aims for before switching
const RATE_BAND = 0.25; // projected rate within ±25 % of the instructor's

function cell(text, className) {
  const span = document.createElement("span");
  span.textContent = text;
  if (className) span.className = className;
  return span;
}

function verdict(r) {
  if (r.answers < 5) return ["teach more: too few answers yet", "muted"];
  const rateOk = r.instructor_per_min > 0
    && Math.abs(r.projected_per_min / r.instructor_per_min - 1) <= RATE_BAND;
  if (r.acceptance >= READY_ACCEPTANCE && rateOk) return ["ready to try autonomous", "ready"];
  // Under 80 % may be timeouts as much as refusals (issue 33, item 7: "too many refused" with
  // none refused): say the figure, not a cause.
  if (r.acceptance < READY_ACCEPTANCE) return ["not yet: under 80 % accepted", "not-ready"];
  return ["not yet: it would act too often or too rarely", "not-ready"];
}

// Fill `root` with the figures; `readiness` may be null (older server, heuristic session).
export function drawReadiness(root, readiness, mode) {
  if (!root) return;
  if (!readiness || mode === "heuristic") { root.replaceChildren(); return; }
  const r = readiness;
  const pct = (v) => (v == null ? "–" : `${Math.round(v * 100)} %`);
  // In words, not "instructor, per min (0 min)": what is counted, and over how long.
  const minutes = Math.round(r.window_s / 60);
  const over = minutes < 1 ? "this first minute" : `the last ${minutes === 1 ? "minute" : `${minutes} minutes`}`;
  // One definition, said where the figure is: the server's (app/learning/readiness.py).
  const answered = r.answers === 0 ? "accepted: no answers yet"
    : `accepted, of its last ${r.answers === 1 ? "suggestion" : `${r.answers} suggestions`} you answered or let pass (one let pass counts half)`;
  const rows = [
    [answered, pct(r.acceptance)],
    [`your actions a minute (${over})`, r.instructor_per_min.toFixed(2)],
    ["the robot's on its own, a minute", r.projected_per_min.toFixed(2)],
  ];
  const [text, className] = verdict(r);
  const figures = rows.flatMap(([k, v]) => [cell(k, "muted"), cell(v)]);
  const line = cell(text, className);
  line.dataset.readiness = className;
  root.replaceChildren(...figures, line);
}
