import { LABEL } from "/static/socket.js";
// What the kiosk says when something goes wrong: plain words with the person's name, never an
// internal number or code (issue 23, item 11). The server's message stays in the console.
const SAY = {
  already_running: (name) => `${name}, you are already in a session. If that is not right, please ask the instructor.`,
  draining: () => "The system is restarting. Please try again in a minute.",
  schedule_complete: (name) => `${name}, you have done every session of the study. Well done!`,
  unknown_participant: () => "We could not find you. Please ask the instructor.",
  not_running: () => "That session has ended.",
};

export function plainWords(error, name) {
  console.warn("refused:", error?.code); // the code only: a message may name someone
  const say = SAY[error?.code];
  return say ? say(name ?? "Sorry") : "Sorry, something went wrong. Please ask the instructor for help.";
}

// A grid button names what the robot will do, not the row's action type again: the "time" row's
// buttons said "time" (issue 33, item 13). For the tablet's grid (frontend/teach/grid.js).
const DOES = { time: "time left", animation: "cheer", get_closer: "lean in", back_off: "lean back" };
export const actionWords = (action) => DOES[action] ?? LABEL(action);
