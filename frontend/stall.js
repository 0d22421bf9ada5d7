// A live session whose 2 Hz state stops arriving is said on the tablet (issue 22), whether the
// server's watchdog says so (an "alert" message) or the tablet simply hears nothing: a frozen
// screen that looks alive is the one thing the instructor must never be shown.
export const STALL_MS = 3000; // six missed ticks, as the server's watchdog counts them

export class StallWatch {
  constructor() {
    this.lastBeat = new Map(); // session id -> when its last state (or first sight) arrived
    this.alerts = new Map(); // session id -> the server's stall alert, until it recovers
  }

  seen(sessionId) {
    if (!this.lastBeat.has(sessionId)) this.lastBeat.set(sessionId, performance.now());
  }

  beat(sessionId) {
    this.lastBeat.set(sessionId, performance.now());
  }

  alert(message) {
    if (message.alert === "session_stalled") this.alerts.set(message.session_id, message);
    if (message.alert === "session_recovered") this.alerts.delete(message.session_id);
  }

  // Seconds without an update, when the session counts as stalled; else null.
  stalled(sessionId) {
    const quiet = performance.now() - (this.lastBeat.get(sessionId) ?? performance.now());
    const alert = this.alerts.get(sessionId);
    if (!alert && quiet < STALL_MS) return null;
    return Math.max(quiet / 1000, alert?.lag_s ?? 0);
  }
}

export function drawStall(element, seconds) {
  element.classList.toggle("hidden", seconds == null);
  if (seconds != null) {
    element.textContent = `This session has stalled: no update for ${Math.round(seconds)} s. ` +
      "The server is restarting it; what you see is not live.";
  }
}
