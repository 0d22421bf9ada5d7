// The nonogram kiosk (paper 001): pick yourself, then solve the puzzles, with the robot's words.
// The board follows the server's move events: one source of truth for the user's and the robot's cells.
import { el } from "/static/dom.js";
import { deviceAuth, askToPair, needsPairing } from "/static/pairing.js";
import { Socket } from "/static/socket.js";
import { showPeople as listPeople, askToStart, tell } from "/static/people.js";
import { plainWords } from "/static/words.js";
import { offerHelp } from "/static/help.js";

const $ = (id) => document.getElementById(id);
const MARK = { 0: "clear", 1: "fill", 2: "empty" };
const PHASE = { pre: "On your own", interaction: "With the robot", post: "On your own" };
let sessionId = Number(sessionStorage.getItem("nonogram")) || null;
let tool = "fill";
let board = [];

const socket = new Socket(deviceAuth("kiosk"), {
  onEvent: receive,
  onStatus: async (status, error) => {
    if (status === "error" && needsPairing(error)) return askToPair("kiosk");
    $("offline").classList.toggle("hidden", status !== "offline");
    if (status !== "online") return;
    if (sessionId) await resume();
    else showPeople();
  },
});

// How to play, said before the first puzzle and kept beside the board (issue 23, item 14).
export const HOW_TO = [
  "Each number says how many squares in a row (or column) are filled, side by side, in that order.",
  "Tap a square to fill it. Choose “Mark empty” to mark a square you know stays empty. Undo takes back a tap.",
];

async function showPeople() {
  await listPeople(socket, $("people"), (person) => askToStart(person, {
    question: `Start the puzzles, ${person.display_name}?`,
    detail: HOW_TO,
    onStart: () => begin(person),
  }));
}

async function begin(person) {
  try {
    const view = await socket.call("nonogram.start", { participant_id: person.id });
    sessionId = view.session_id;
    sessionStorage.setItem("nonogram", sessionId);
    socket.subscribed.set(sessionId, view.last_seq);
    await socket.subscribe(sessionId);
    show(view);
    $("subtitle").textContent = `Hello ${person.display_name}! The first puzzle is yours alone.`;
  } catch (error) {
    tell(person, plainWords(error, person.display_name));
    showPeople();
  }
}

async function resume() {
  try {
    const view = await socket.call("nonogram.view", { session_id: sessionId });
    socket.subscribed.set(sessionId, view.last_seq);
    await socket.subscribe(sessionId);
    show(view);
  } catch {
    sessionStorage.removeItem("nonogram");
    sessionId = null;
    showPeople();
  }
}

function show(view) {
  if (view.finished) return finish("All puzzles done.");
  $("pick").classList.add("hidden");
  $("play").classList.remove("hidden");
  $("how-to-text").textContent = HOW_TO.join(" ");
  render(view);
}

function render(view) {
  const { puzzle } = view;
  board = view.board.map((row) => row.slice());
  const grid = $("grid");
  fit(puzzle);
  const parts = [document.createElement("div")];
  puzzle.columns.forEach((clue, c) => {
    const d = document.createElement("div");
    d.className = `clue col ${view.columns_state[c]}`;
    d.id = `col-${c}`;
    d.append(...(clue.length ? clue : [0]).map((n) => el("span", { text: n })));
    parts.push(d);
  });
  puzzle.rows.forEach((clue, r) => {
    const d = document.createElement("div");
    d.className = `clue ${view.rows_state[r]}`;
    d.id = `row-${r}`;
    d.append(...(clue.length ? clue : [0]).map((n) => el("span", { text: n })));
    parts.push(d);
    for (let c = 0; c < puzzle.width; c++) {
      const b = document.createElement("div");
      b.className = "cell";
      if (c % 5 === 4 && c < puzzle.width - 1) b.classList.add("b5");
      if (r % 5 === 4 && r < puzzle.height - 1) b.classList.add("r5");
      b.id = `cell-${r}-${c}`;
      b.dataset.row = r; b.dataset.column = c;
      b.setAttribute("role", "button"); // a tap target, and reachable by keyboard
      b.tabIndex = 0;
      b.onclick = () => tap(r, c);
      b.onkeydown = (e) => { if (e.key === "Enter" || e.key === " ") { e.preventDefault(); tap(r, c); } };
      parts.push(b);
    }
  });
  grid.replaceChildren(...parts);
  for (let r = 0; r < puzzle.height; r++) for (let c = 0; c < puzzle.width; c++) paint(r, c, board[r][c]);
  $("where").replaceChildren(`Puzzle ${view.index} of ${view.of}`, el("span", { class: "chip", text: PHASE[view.phase] }));
}

// Fit the grid and its clues into the left of the screen, cells at least 40 px for a finger;
// again when the screen turns or resizes (a board sized for 1280 px ran off a 390 px one).
let fitted = null;
function fit(puzzle) {
  fitted = puzzle;
  const grid = $("grid");
  const longest = Math.max(...puzzle.rows.map((c) => c.length), 1);
  const tallest = Math.max(...puzzle.columns.map((c) => c.length), 1);
  const across = puzzle.width + longest * 0.55, down = puzzle.height + tallest * 0.55;
  const cell = Math.max(40, Math.min((innerWidth * 0.58) / across, (innerHeight * 0.86) / down));
  grid.style.setProperty("--cell", `${cell}px`);
  grid.style.setProperty("--clue", `${Math.round(cell * 0.42)}px`);
  grid.style.gridTemplateColumns = `auto repeat(${puzzle.width}, ${cell}px)`;
}
addEventListener("resize", () => { if (fitted) fit(fitted); });

function paint(r, c, value, byRobot = false) {
  const b = $(`cell-${r}-${c}`);
  if (!b) return;
  b.classList.toggle("filled", value === 1);
  b.classList.toggle("empty", value === 2);
  b.classList.toggle("by-robot", byRobot && value === 1);
  b.setAttribute("aria-label", `row ${r + 1}, column ${c + 1}: ${MARK[value]}`);
}

async function tap(r, c) {
  const current = MARK[board[r][c]];
  const mark = current === tool ? "clear" : tool;
  try {
    await socket.call("nonogram.move", { session_id: sessionId, row: r, column: c, mark });
  } catch (error) {
    $("subtitle").classList.remove("robot");
    $("subtitle").textContent = error.message;
  }
}

function receive(event) {
  if (event.session_id !== sessionId) return;
  if (event.type === "puzzle_started") {
    render(event);
    if (event.phase === "interaction" && event.index === 2) say("Now we solve puzzles together. I am watching.");
    if (event.phase === "post") say("This last puzzle is yours alone again.");
  } else if (event.type === "move") {
    const value = { clear: 0, fill: 1, empty: 2 }[event.mark];
    board[event.row][event.column] = value;
    paint(event.row, event.column, value, event.by === "robot");
    $(`row-${event.row}`).className = `clue ${event.row_state}`;
    $(`col-${event.column}`).className = `clue col ${event.column_state}`;
  } else if (event.type === "subtitle") {
    say(event.text);
  } else if (event.type === "puzzle_solved") {
    const seconds = Math.round(event.seconds);
    say(`Solved in ${seconds} ${seconds === 1 ? "second" : "seconds"}!`, { holdMs: SOLVED_HOLD_MS });
  } else if (event.type === "tutor_finished") {
    finish("All puzzles done.");
  } else if (event.type === "session_ended" && !$("finished").classList.contains("hidden")) {
    // tutor_finished came first: every puzzle was done
  } else if (event.type === "session_ended") {
    finish(event.status === "completed" ? "All puzzles done."
      : event.reason?.startsWith("interrupted") ? "The puzzles stopped because the system had to restart."
      : "The instructor stopped the puzzles."); // not "All puzzles done" at puzzle 1 of 9 (item 14)
  }
}

// "Solved in 33 seconds!" was replaced in the same instant by the next puzzle's words (issue 33,
// item 14): it stays this long, and what the robot says meanwhile shows after it.
const SOLVED_HOLD_MS = 4000;
let heldUntil = 0;
let waiting = null;

function say(text, { holdMs = 0 } = {}) {
  const now = performance.now();
  if (now < heldUntil) {
    waiting = text; // only the newest: the ones before it would have been replaced at once
    return;
  }
  $("subtitle").classList.add("robot");
  $("subtitle").textContent = text;
  if (!holdMs) return;
  heldUntil = now + holdMs;
  setTimeout(() => {
    heldUntil = 0;
    if (waiting !== null) {
      const next = waiting;
      waiting = null;
      say(next);
    }
  }, holdMs);
}

function finish(what) {
  $("finished-what").textContent = what;
  $("pick").classList.add("hidden");
  $("play").classList.add("hidden");
  $("finished").classList.remove("hidden");
  sessionStorage.removeItem("nonogram");
  setTimeout(() => location.reload(), 20000);
}

function choose(name) {
  tool = name;
  $("tool-fill").setAttribute("aria-pressed", name === "fill");
  $("tool-empty").setAttribute("aria-pressed", name === "empty");
}
$("tool-fill").onclick = () => choose("fill");
$("tool-empty").onclick = () => choose("empty");
$("undo").onclick = () => socket.call("nonogram.undo", { session_id: sessionId }).catch((e) => say(e.message));
// "I need to stop" or "I need help", to the instructor, while there is a session (issue 33, item 16).
offerHelp(socket, () => ($("finished").classList.contains("hidden") && $("pick").classList.contains("hidden") ? sessionId : null));
