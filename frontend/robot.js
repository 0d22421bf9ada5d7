// The virtual robot: acts out the commands of one session (?session=N) or of all of them.
import { deviceAuth, askToPair, needsPairing } from "/static/pairing.js";
const COLOURS = { green: "#38d96b", yellow: "#ffd23f", blue: "#3b8cff", white: "#ffffff" };
const head = document.getElementById("head");
const line = document.getElementById("line");
const status = document.getElementById("status");
const session = new URLSearchParams(location.search).get("session");
let nextId = 1;

function act(command, argument) {
  if (command === "eye_colour") {
    document.documentElement.style.setProperty("--eye", COLOURS[argument] || argument);
  } else if (command === "lean") {
    head.classList.remove("forward", "back");
    if (argument !== "upright") head.classList.add(argument);
  } else if (command === "animate") {
    head.classList.remove("cheer");
    void head.offsetWidth; // restart the animation
    head.classList.add("cheer");
  } else if (command === "say") {
    line.textContent = argument;
    if ("speechSynthesis" in window) {
      const utterance = new SpeechSynthesisUtterance(argument);
      utterance.onstart = () => head.classList.add("speaking");
      utterance.onend = () => head.classList.remove("speaking");
      speechSynthesis.cancel();
      speechSynthesis.speak(utterance);
    }
  }
}

function connect() {
  const socket = new WebSocket(`${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/ws`);
  const send = (type, body = {}) => socket.send(JSON.stringify({ id: nextId++, type, ...body }));
  socket.onopen = () => {
    send("auth", deviceAuth("robot"));
    send("robot.subscribe", session ? { session_id: Number(session) } : {});
    status.textContent = session ? `session ${session}` : "all sessions";
  };
  socket.onmessage = (message) => {
    const data = JSON.parse(message.data);
    if (data.type === "robot") act(data.command, data.argument);
    else if (data.type === "error" && needsPairing(data.error)) askToPair("robot");
  };
  socket.onclose = () => {
    status.textContent = "offline, reconnecting…";
    setTimeout(connect, 2000);
  };
}
connect();
