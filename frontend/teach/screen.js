// What this tablet shows, told to the server (issue 33, item 1): a learner suggestion the
// instructor could not see never runs by timeout. The session on screen, and whether the page is
// visible at all, go with `tablet.showing` on each change and every 2 s (the server's lease is
// 5 s: app/moderation/screens.py). The overview shows no card to answer: nothing is on screen.
// And a suggestion for a runner not on screen beeps and buzzes, unless turned off.
import { store, shown, onPaint } from "/static/teach/store.js";
import { declared } from "/static/teach/scenarios.js";

const $ = (id) => document.getElementById(id);
const BEAT_MS = 2000;
const SOUND_KEY = "teach.sound";
// This page's id: random, never a person's (crypto.randomUUID needs https; this does not).
const viewer = [...crypto.getRandomValues(new Uint8Array(12))].map((b) => b.toString(16).padStart(2, "0")).join("");
let socket = null;
let told = null; // the session last said to be on screen

function onScreen() {
  const s = shown();
  if (!s || s.ended || store.overview || document.visibilityState !== "visible") return null;
  return declared(s.scenario)?.panel === "coach" ? s.id : null;
}

function tell(sessionId, visible) {
  if (!socket?.open || sessionId == null) return;
  socket.call("tablet.showing", { session_id: sessionId, viewer, visible }).catch(() => {});
}

function beat() {
  const now = onScreen();
  if (told !== null && told !== now) tell(told, false);
  told = now;
  tell(now, true);
}

// -- the sound and the buzz -----------------------------------------------------------------

let audio = null; // made on the first tap: browsers start no sound before one
const soundOn = () => localStorage.getItem(SOUND_KEY) !== "off";

function drawSound() {
  const on = soundOn();
  $("sound").textContent = on ? "Sound" : "Muted";
  $("sound").setAttribute("aria-pressed", String(on));
}

// Two short tones, 880 then 660 Hz, 0.12 s each: heard over a treadmill, over before it annoys.
function chime() {
  if (!soundOn()) return;
  navigator.vibrate?.([120, 60, 120]);
  if (!audio) return;
  for (const [i, hz] of [880, 660].entries()) {
    const tone = audio.createOscillator();
    const gain = audio.createGain();
    const at = audio.currentTime + i * 0.16;
    tone.frequency.value = hz;
    gain.gain.setValueAtTime(0.25, at);
    gain.gain.exponentialRampToValueAtTime(0.001, at + 0.12);
    tone.connect(gain).connect(audio.destination);
    tone.start(at);
    tone.stop(at + 0.13);
  }
}

// A new suggestion of a session: chime if the instructor cannot see it now.
export function arrived(s, suggestion) {
  const live = s.state && suggestion.expires_at_elapsed_s > s.state.elapsed_s; // not a replay
  if (live && onScreen() !== s.id) chime();
}

export function wireScreen(theSocket) {
  socket = theSocket;
  drawSound();
  $("sound").onclick = () => {
    localStorage.setItem(SOUND_KEY, soundOn() ? "off" : "on");
    drawSound();
  };
  document.addEventListener("pointerdown", () => { audio ??= new AudioContext(); }, { once: true });
  document.addEventListener("visibilitychange", beat);
  setInterval(beat, BEAT_MS);
}

onPaint((parts) => { if (parts.has("all") || parts.has("list")) if (onScreen() !== told) beat(); });
