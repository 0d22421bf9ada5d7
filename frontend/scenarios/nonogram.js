// The nonogram tutor (paper 001) as the tablet shows it: watched, not taught.
import { LABEL } from "/static/socket.js";

const pct = (p) => `${Math.round(p * 100)} %`;
const CATEGORY_NAMES = ["information", "tangible", "esteem", "emotional"]; // the arms, in order
// Each category's chance of being this person's best (Thompson) or of being drawn (Exp3).
const bestOdds = (p) => (p ?? []).map((v, i) => `${CATEGORY_NAMES[i]} ${pct(v)}`).join(", ");

export default {
  panel: "watch",
  noun: "puzzles",
  title: "nonogram tutor",
  stop: { type: "nonogram.stop" },
  // One feed line for an event: [text, kind] or null when it says nothing to the instructor.
  describe(event) {
    switch (event.type) {
      case "puzzle_started": return [`Puzzle ${event.index} of ${event.of} (${event.phase}): ${event.puzzle.level}, ${event.puzzle.height}×${event.puzzle.width}`];
      case "puzzle_solved": return [`Solved puzzle ${event.index} in ${Math.round(event.seconds)} s: ${event.moves} moves, ${event.mistakes} mistakes, ${event.supports} supports`];
      case "difficulty": return [`In difficulty: ${LABEL(event.rule)}`];
      case "support_given": return [`Robot gives ${event.category} support (p ${pct(event.probability)}, ${event.condition})`, "support"];
      case "support_declined": return [`${event.category} drawn, not given: ${event.reason}`, "declined"];
      case "support_rewarded": return event.learned ? [`${event.policy === "thompson" ? "Thompson" : "Exp3"}: ${event.category} rewarded ${event.reward.toFixed(2)} · best now ${bestOdds(event.probabilities)}`] : null;
      case "subtitle": return [`“${event.text}”`, "declined"];
      case "session_ended": return [`Session ended: ${event.reason}`];
      default: return null;
    }
  },
  now(event) {
    return event.type === "puzzle_started" ? `Puzzle ${event.index} of ${event.of}` : null;
  },
  odds(event) {
    const p = event.probabilities;
    return Array.isArray(p) && p.length === CATEGORY_NAMES.length
      ? `Chance each support is the one that helps most: ${bestOdds(p)}` : null;
  },
};
