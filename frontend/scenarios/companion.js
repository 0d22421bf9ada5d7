// The activity companion (paper 002) as the tablet shows it: watched, not taught.
import { LABEL } from "/static/socket.js";

const pct = (p) => `${Math.round(p * 100)} %`;

export default {
  panel: "watch",
  noun: "activities",
  title: "activity companion",
  stop: { type: "companion.end" },
  describe(event) {
    switch (event.type) {
      case "activity_announced": return [`${event.by === "robot" ? "Robot" : "They"} chose ${event.label}${event.probability ? ` (p ${pct(event.probability)})` : ""}`];
      case "activity_finished": return [`${event.completed ? "Finished" : "Stopped"} ${LABEL(event.activity)} after ${Math.round(event.execution_s)} s`];
      case "q_updated": return event.reward == null ? [`No rating for ${LABEL(event.activity)}`] : [`Q(${LABEL(event.activity)}) ${event.q_before.toFixed(2)} → ${event.q_after.toFixed(2)} (reward ${event.reward})`, "support"];
      case "subtitle": return [`“${event.text}”`, "declined"];
      case "session_ended": return [`Session ended: ${event.reason}`];
      default: return null;
    }
  },
  now(event) {
    return event.type === "activity_started" ? event.label : null;
  },
  odds() {
    return null;
  },
};
